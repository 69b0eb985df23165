"""
A phase shift spread over time: the network runs a little faster or slower until it is done.

A phase reset that moved the state at once would jump every joint (0.6 rad of hip phase moves
a 2ω knee by 1.2 rad of its own phase within one tick). Instead the shift δ [rad of hip phase]
is taken as a warp of the network's own time: for a while the state is integrated at a rate
r = 1 + u(t) of the clock, and

    u(t) = δ / (F·T) · (1 − cos(2π (t − t0) / T)),   0 ≤ t − t0 ≤ T,

with F the hip's frequency: ∫u dt = δ/F, so the hip's phase has moved by δ when the warp ends,
and u starts and ends at zero, so the references' velocities do not jump either. Every joint's
speed is r times the one its motion has at that point of the orbit, never more than r times its
largest walking speed. The excess is capped to [−1, MAX_EXCESS] (a retard can at most hold the
motion still, an advance may run it at most 1 + MAX_EXCESS times its own speed), which bounds
one warp to δ ∈ [−π/2, π/2 · MAX_EXCESS].

T is at most half a hip cycle (π/F), so that a reset reaches its target within half a cycle.
The ``spread`` s ∈ (0, 1] sets how much shorter it may be: T = min(π/F, max(s·π/F, T_band)),
with T_band = 2|δ| / (F·peak) the shortest warp whose peak excess stays in the band (peak
MAX_EXCESS for an advance, −MIN_EXCESS for a retard). s = 1 spreads every shift over the whole
half cycle; a small s corrects as fast as the band allows, the nearest a warp comes to a reset
at once (a body on a boom walks on what that gives it: docs/walker.md).
Warps that overlap add up, and their sum is clipped to the same band at every instant.

Sensory feedback acts on the same rate (:mod:`cpg_gait.robot.feedback`): ``bias`` is an excess
from entrainment to the body's measured motion, added before the clip, and ``gate`` ∈ [0, 1]
multiplies the whole rate, so that the network's time can be held (gate 0) at the end of a swing
until the foot touches down:

    r(t) = gate · clip(1 + Σu + bias, 1 + MIN_EXCESS, 1 + MAX_EXCESS).
"""

import math

#: Largest excess rate of a warp: joints move at most (1 + MAX_EXCESS)× their own speed, inside
#: the walk/stand rule of 1.5× a joint's largest walking speed with room for the orbit's
#: variation within one integration step.
MAX_EXCESS = 0.45
MIN_EXCESS = -1.0


def warp_limits():
    """Return the (smallest, largest) phase shift [rad] one warp of half a hip cycle can make."""
    return 0.5 * math.pi * MIN_EXCESS, 0.5 * math.pi * MAX_EXCESS


def check_spread(spread):
    """Return ``spread`` as a float; ValueError unless it is a number in (0, 1]."""
    if isinstance(spread, bool) or not isinstance(spread, (int, float)) \
            or not 0.0 < spread <= 1.0:
        raise ValueError(f'phase_reset_spread must be a number in (0, 1], got {spread!r}')
    return float(spread)


def warp_duration(delta, frequency, spread=1.0):
    """
    Return the duration T [s] of a warp of ``delta`` [rad] at hip frequency ``frequency``.

    The longer of ``spread`` × half a hip cycle and the shortest warp the band allows, never
    more than half a hip cycle.
    """
    half = math.pi / frequency
    peak = MAX_EXCESS if delta > 0.0 else -MIN_EXCESS
    return min(half, max(spread * half, 2.0 * abs(delta) / (frequency * peak)))


def excess_rate(t, start, duration, delta, frequency):
    """Return u(t) of one warp (0 outside [start, start + duration])."""
    s = t - start
    if not 0.0 <= s <= duration:
        return 0.0
    return delta / (frequency * duration) * (1.0 - math.cos(2.0 * math.pi * s / duration))


def moved(t, start, duration, delta):
    """Return the part of ``delta`` [rad] a warp has made by time ``t``."""
    s = min(max(t - start, 0.0), duration)
    x = s / duration
    return delta * (x - math.sin(2.0 * math.pi * x) / (2.0 * math.pi))


class PhaseWarp:
    """
    The warps under way for one pattern generator: shifts in, a time rate out.

    ``add`` schedules a shift over (at most) half a hip cycle from ``t``; ``rate(t)`` is the clock
    factor at t (1 when idle); ``remaining(t)`` is what is still to come [rad], which a new
    reset must count as done already.
    """

    def __init__(self):
        self._warps = []  # (start [s], duration [s], delta [rad], frequency [rad/s])
        #: Excess rate from feedback (entrainment), added to the warps' before the clip.
        self.bias = 0.0
        #: Factor on the whole rate in [0, 1]: 0 holds the network's time (a touchdown gate).
        self.gate = 1.0

    def __bool__(self):
        return bool(self._warps) or self.bias != 0.0 or self.gate != 1.0

    def add(self, t, delta, frequency, spread=1.0):
        """
        Schedule ``delta`` [rad of hip phase] from ``t`` [s], clipped to :func:`warp_limits`.

        It lasts :func:`warp_duration` (``spread``: its shortest, a fraction of half a hip
        cycle).
        """
        if not (math.isfinite(delta) and math.isfinite(frequency) and frequency > 0.0):
            raise ValueError(f'a warp needs a finite shift and frequency, got {delta!r}, '
                             f'{frequency!r}')
        spread = check_spread(spread)
        low, high = warp_limits()
        delta = min(max(float(delta), low), high)
        if delta != 0.0:
            duration = warp_duration(delta, frequency, spread)
            self._warps.append((float(t), duration, delta, float(frequency)))
        return delta

    def rate(self, t):
        """Return the clock factor r(t) = gate · (1 + clip(Σu + bias, MIN, MAX))."""
        u = self.bias
        for start, duration, delta, frequency in self._warps:
            u += excess_rate(t, start, duration, delta, frequency)
        return self.gate * (1.0 + min(max(u, MIN_EXCESS), MAX_EXCESS))

    def remaining(self, t):
        """Return the shift [rad] the warps under way have still to make after ``t``."""
        return sum(delta - moved(t, start, duration, delta)
                   for start, duration, delta, _ in self._warps)

    def expire(self, t):
        """Drop the warps that have ended by ``t``."""
        self._warps = [w for w in self._warps if t < w[0] + w[1]]

    def clear(self):
        """Drop every warp and the feedback on the rate (the state was set anew)."""
        self._warps = []
        self.bias = 0.0
        self.gate = 1.0
