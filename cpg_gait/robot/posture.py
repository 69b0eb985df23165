"""
Walk and stand: a smooth blend between the oscillators' output and a standing posture.

The oscillators never stop (the hip amplitude A_h cannot be 0 in the harmonic balance, and a
network that keeps running restarts on its limit cycle at once). What stops is the output::

    output  = stand + s · (θ − stand)
    output' = s · θ̇ + ṡ · (θ − stand)

with the gait's weight s going from 1 (walking) to 0 (standing) or back along a cubic Hermite
curve over the blend duration: s and ṡ are continuous, so positions and velocities are, and
ṡ = 0 at both ends, so the standing posture is published with velocity 0. The blend lasts
:func:`blend_duration` (``transition_time`` but at least ``MIN_BLEND_RADIANS / ω``), short
enough for the stop to be done within ``transition_time`` plus one hip cycle and long enough
for no output to move faster than 1.5× its fastest while walking.

The posture is data: an optional ``stand`` value per oscillator in the network file; without
it, the hip oscillator stands at its offset and every other at its value at hip phase 0 (the
double support that ends the first half of Table 2: knees 3° and −3° in the preset).
"""

import numpy as np

#: Shortest blend in hip phase [rad]: ṡ peaks at 1.5 / duration, and |θ − stand| is at most
#: the joint's full swing, so 3.5 rad keeps ṡ·(θ − stand) + s·θ̇ within 1.5× the walking peak.
MIN_BLEND_RADIANS = 3.5


def stand_posture(network):
    """
    Return the standing angles (network unit, one per oscillator) of ``network``.

    The file's ``stand`` values when it has them; otherwise the hip at its offset and every
    other oscillator at its first-half value at hip phase 0, offset + A·cos(α).
    """
    if network.stand is not None:
        return np.array(network.stand, float)
    posture = network.offset[0] + network.amplitude[0] * np.cos(network.phase)
    if network.hip is not None:
        posture[network.hip] = network.offset[0, network.hip]
    return posture


def blend_duration(transition_time, omega):
    """Return the walk/stand blend duration [s]: transition_time, at least 3.5 rad of hip."""
    return max(float(transition_time), MIN_BLEND_RADIANS / float(omega))


def _hermite(u, s0, m0, s1):
    """Return the cubic Hermite from (s0, slope m0) to (s1, slope 0) at u ∈ [0, 1]."""
    uu = u * u
    return (2 * uu * u - 3 * uu + 1) * s0 + (uu * u - 2 * uu + u) * m0 \
        + (3 * uu - 2 * uu * u) * s1


def _within(s0, m0, s1, low=0.0, high=1.0):
    """Return True when the Hermite from (s0, m0) to (s1, 0) stays within [low, high]."""
    # its slope is (1 − u)·(6u(s1 − s0) + (1 − 3u)·m0): one extremum inside, at most
    denominator = 6.0 * (s1 - s0) - 3.0 * m0
    if denominator == 0.0:
        return low <= s0 <= high
    u = -m0 / denominator
    return not 0.0 < u < 1.0 or low <= _hermite(u, s0, m0, s1) <= high


def reversal_duration(s0, rate, s1, duration):
    """
    Return the blend duration [s] from (s, ṡ) = (``s0``, ``rate``) to ``s1``: at most ``duration``.

    The Hermite curve takes ṡ0 = ``rate`` as its start slope scaled by the duration: on a
    reversal (ṡ0 pointing away from s1) a long blend would carry s on beyond 0 or 1 first,
    where the output cannot go (s was clamped to the posture while ṡ was not: positions
    held with velocities of 1.3 rad/s). The duration is shortened to the longest whose curve
    goes on in the old direction by at most half of the room left there (and never beyond
    s1): s and ṡ stay continuous, and the output turns back without reaching the posture.
    A blend from rest (ṡ0 = 0) keeps ``duration``.
    """
    if s1 >= s0:
        bounds = (0.5 * s0, 1.0)
    else:
        bounds = (0.0, s0 + 0.5 * (1.0 - s0))
    if rate == 0.0 or _within(s0, rate * duration, s1, *bounds):
        return duration
    low, high = 0.0, duration
    for _ in range(60):  # the overshoot grows with the duration: bisect on it
        middle = 0.5 * (low + high)
        if _within(s0, rate * middle, s1, *bounds):
            low = middle
        else:
            high = middle
    return low if low > 0.0 else duration


class WalkStand:
    """
    The gait's weight s in the output, and the blend of the output toward the posture.

    Parameters
    ----------
    stand: standing angles (network unit), e.g. :func:`stand_posture`.
    walking: start walking (s = 1) or standing (s = 0).

    """

    def __init__(self, stand, walking=True):
        self.stand = [float(v) for v in stand]
        self.zero = [0.0] * len(self.stand)
        self.walking = bool(walking)
        self._s = 1.0 if walking else 0.0
        self._rate = 0.0
        self._ramp = None  # (start, duration, s0, D·ṡ0, s1)

    @property
    def in_transition(self):
        """Return True while the output blends between the gait and the posture."""
        return self._ramp is not None

    @property
    def standing(self):
        """Return True when the output is the posture (stopped, no transition)."""
        return self._ramp is None and self._s == 0.0

    @property
    def weight(self):
        """Return the gait's weight s in the output (1 walking, 0 standing)."""
        return self._s

    def set_walking(self, walking, t, duration):
        """
        Start walking (True) or standing (False) at time ``t`` [s], blending over ``duration``.

        Returns what happened in words: 'already walking', 'already standing', 'starting to
        walk', 'stopping', or a reversal of a transition under way.
        """
        walking = bool(walking)
        self.update(t)
        if walking == self.walking:
            if self._ramp is None:
                return 'already walking' if walking else 'already standing'
            return 'already starting to walk' if walking else 'already stopping'
        reversed_ = self._ramp is not None
        self.walking = walking
        duration = float(duration)
        target = 1.0 if walking else 0.0
        if duration <= 0.0:
            self._s, self._rate, self._ramp = target, 0.0, None
        else:
            duration = reversal_duration(self._s, self._rate, target, duration)
            self._ramp = (t, duration, self._s, self._rate * duration, target)
        if walking:
            return 'reversed: walking again' if reversed_ else 'starting to walk'
        return 'reversed: stopping' if reversed_ else 'stopping'

    def weight_at(self, t):
        """Return (s, ṡ [1/s]) at time ``t`` [s] on the current blend (changes nothing)."""
        ramp = self._ramp
        if ramp is None:
            return self._s, 0.0
        start, duration, s0, m0, s1 = ramp
        u = (t - start) / duration
        if u >= 1.0:
            return s1, 0.0
        u = max(u, 0.0)
        uu = u * u
        # cubic Hermite from (s0, ṡ0) to (s1, 0): continuous s and ṡ even on a reversal
        s = (2 * uu * u - 3 * uu + 1) * s0 + (uu * u - 2 * uu + u) * m0 \
            + (3 * uu - 2 * uu * u) * s1
        rate = ((6 * uu - 6 * u) * (s0 - s1) + (3 * uu - 4 * u + 1) * m0) / duration
        if not 0.0 <= s <= 1.0:  # a rounding error's worth (reversal_duration keeps it in)
            return min(max(s, 0.0), 1.0), 0.0
        return s, rate

    def update(self, t):
        """Move s along the blend to time ``t`` [s]; end the blend at its end."""
        ramp = self._ramp
        if ramp is None:
            return
        self._s, self._rate = self.weight_at(t)
        if t >= ramp[0] + ramp[1]:
            self._ramp = None

    def output(self, t, positions, velocities):
        """
        Return (positions, velocities) to publish at time ``t`` for the network's state.

        Walking: the state itself (the same objects). Standing: the posture and zeros.
        """
        if self._ramp is None:
            if self._s == 1.0:
                return positions, velocities
            if self._s == 0.0:
                return list(self.stand), list(self.zero)
        self.update(t)
        s, rate, stand = self._s, self._rate, self.stand
        out_p = [p + s * (x - p) for x, p in zip(positions, stand)]
        out_v = [s * v + rate * (x - p) for x, v, p in zip(positions, velocities, stand)]
        return out_p, out_v
