"""
Phase resetting from foot contacts: touchdown edges move the network's phase.

A touchdown of leg B belongs at hip phase 0 (the hip maximum, leg B ahead: double support), one
of leg A at π (the hip minimum), each plus the robot's own ``touchdown_lag``: a body whose feet
land after the network's double support (a leaning thigh pair, a force threshold on the
contact) would otherwise have every touchdown pull the phase back. :class:`PhaseReset` turns
contact signals into calls of
:meth:`~cpg_gait.core.pattern_generator.PatternGenerator.reset_phase`: a false → true edge of a
leg's contact is a touchdown; an edge closer than a quarter hip cycle to the last used one
(either leg) is contact bounce and ignored; each used touchdown moves the whole network by
``gain`` × the wrapped phase error, at most ``max_step`` rad, spread over (at most) the next
half hip cycle (:mod:`cpg_gait.core.phase_warp`) so that no joint jumps or outruns its walking
speed.
"""

import math

from cpg_gait.core.phase_warp import check_spread

# hip phase φ9 [rad] at which each leg's touchdown is expected
TOUCHDOWN_PHASE = {'leg_a': math.pi, 'leg_b': 0.0}


def touchdown_phase(leg):
    """Return the hip phase [rad] at which ``leg`` ('leg_a' or 'leg_b') touches down."""
    try:
        return TOUCHDOWN_PHASE[leg]
    except KeyError:
        raise ValueError(f'unknown leg {leg!r} (expected one of {sorted(TOUCHDOWN_PHASE)})') \
            from None


def check_gain(gain):
    """Return ``gain`` as a float; ValueError unless it is a number in [0, 1]."""
    if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not 0.0 <= gain <= 1.0:
        raise ValueError(f'phase_reset_gain must be a number in [0, 1], got {gain!r}')
    return float(gain)


def check_touchdown_lag(lag):
    """Return ``lag`` [rad] as a float; ValueError unless it is a number in [−π/2, π/2]."""
    if isinstance(lag, bool) or not isinstance(lag, (int, float)) \
            or not -0.5 * math.pi <= lag <= 0.5 * math.pi:
        raise ValueError('a touchdown lag must be a number within a quarter hip cycle, '
                         f'[-π/2, π/2] rad, got {lag!r}')
    return float(lag)


def check_max_step(max_step):
    """Return ``max_step`` [rad] as a float; ValueError unless it is in (0, π]."""
    if isinstance(max_step, bool) or not isinstance(max_step, (int, float)) \
            or not 0.0 < max_step <= math.pi:
        raise ValueError(f'max_phase_reset must be a number in (0, π] rad, got {max_step!r}')
    return float(max_step)


class PhaseReset:
    """
    Touchdown feedback for one pattern generator: edges in, phase shifts out.

    Parameters
    ----------
    gain: fraction of the wrapped phase error corrected per touchdown, in [0, 1]
        (0: off; touchdowns are then neither used nor counted).
    max_step: largest shift per touchdown [rad], in (0, π].
    touchdown_lag: hip phase [rad] by which the robot's touchdowns follow
        :data:`TOUCHDOWN_PHASE`, in [−π/2, π/2] (a robot map's ``touchdown_lag``; 0: at the
        network's double support).
    spread: spread each shift over time (True, what a robot needs: over half a hip cycle;
        a number s in (0, 1]: over at least s of it, as fast as
        :func:`~cpg_gait.core.phase_warp.warp_duration` allows) or apply it at once (False:
        the bare law, for analysis). A robot map's ``phase_reset_spread``.

    Attributes ``used`` and ``ignored`` count touchdowns applied and dropped as bounce;
    ``last_shift`` is the last applied shift [rad].

    """

    def __init__(self, gain=0.0, max_step=1.0, touchdown_lag=0.0, spread=True):
        self.gain = check_gain(gain)
        self.spread = spread if isinstance(spread, bool) else check_spread(spread)
        self.max_step = check_max_step(max_step)
        self.touchdown_lag = check_touchdown_lag(touchdown_lag)
        self.used = 0
        self.ignored = 0
        self.last_shift = 0.0
        self._loaded = dict.fromkeys(TOUCHDOWN_PHASE, None)
        self._last_time = None

    def contact(self, generator, leg, loaded, t=None, act=True):
        """
        Feed a leg's contact state (True while loaded); act on a false → true edge.

        The first sample of a leg only records its state. ``t`` [s] is the time of the
        sample (default ``generator.t``); ``act=False`` only records it (e.g. while
        standing). Returns the applied shift [rad] of a used touchdown, else None.
        """
        if act and self.edge(leg, loaded):
            return self.touchdown(generator, leg, t)
        return None

    def edge(self, leg, loaded):
        """Record a contact state of ``leg``; return True on a touchdown: a false → true step."""
        touchdown_phase(leg)
        previous, self._loaded[leg] = self._loaded[leg], bool(loaded)
        return previous is False and bool(loaded)

    def touchdown(self, generator, leg, t=None):
        """
        Apply one touchdown of ``leg`` at time ``t`` (default ``generator.t``).

        Returns the applied (or, spread, the scheduled) shift [rad], or None when the gain is
        0 or the edge is within a quarter hip cycle of the last used one.
        """
        target = touchdown_phase(leg) + self.touchdown_lag
        if self.gain == 0.0:
            return None
        t = generator.t if t is None else float(t)
        quarter = 0.5 * math.pi / generator.omega
        if self._last_time is not None and abs(t - self._last_time) < quarter:
            self.ignored += 1
            return None
        self._last_time = t
        self.used += 1
        self.last_shift = generator.reset_phase(target, self.gain, self.max_step, self.spread)
        return self.last_shift
