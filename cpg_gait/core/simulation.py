"""
Offline runs of a pattern generator: sampled trajectories with timed events.

An event is a pair (time [s], action) where action is a callable taking the
:class:`~cpg_gait.core.pattern_generator.PatternGenerator`; :func:`perturbation` and
:func:`retarget` make the two kinds the simulator offers. :func:`simulate` integrates exactly to
each event time, applies it, and samples the state on a regular grid.
"""

from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """
    Sampled states of a run, in the generator's unit.

    ``t`` has shape (samples,), ``theta`` and ``dtheta`` (samples, n); ``names`` are the
    oscillators' names and ``unit`` the angle unit ('deg' or 'rad'). ``phase`` (samples,) is
    the gait phase φ9 ∈ [0, 2π) [rad] at each sample (what ``cpg_node`` sends on
    ``gait_phase``), or None.
    """

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    names: tuple
    unit: str
    phase: np.ndarray = None

    def in_unit(self, unit):
        """Return the same trajectory with angles converted to ``unit``."""
        from cpg_gait.core.network import unit_factor
        factor = unit_factor(self.unit, unit)
        return Trajectory(self.t, self.theta * factor, self.dtheta * factor, self.names, unit,
                          self.phase)


def perturbation(index, delta_theta, delta_theta_dot, unit='rad'):
    """Return an action adding Δθ and Δθ̇ (in ``unit``) to oscillator ``index``."""
    def action(gen):
        gen.perturb(index, delta_theta, delta_theta_dot, unit=unit)
    action.description = (f'perturb oscillator {index}: {delta_theta:+g} {unit}, '
                          f'{delta_theta_dot:+g} {unit}/s')
    return action


def retarget(omega=None, hip_amplitude=None, unit=None):
    """Return an action changing ω [rad/s] and/or A_h (in ``unit``) while running."""
    def action(gen):
        gen.set_target(omega=omega, hip_amplitude=hip_amplitude, unit=unit)
    action.target = {'omega': omega, 'hip_amplitude': hip_amplitude, 'unit': unit}
    return action


def simulate(gen, duration, sample=0.01, events=()):
    """
    Run ``gen`` for ``duration`` seconds from its current time and sample it.

    Samples are taken every ``sample`` seconds, from the start time inclusive; each event
    (time, action) is applied when the run reaches its time (relative to the start).
    Returns a :class:`Trajectory` (with the phase at each sample).
    """
    t0 = gen.t
    count = int(math.floor(duration / sample + 1e-9)) + 1
    times = t0 + sample * np.arange(count)
    pending = sorted(events, key=lambda e: e[0])
    k = 0
    n = gen.network.size
    out = np.empty((count, 2 * n))
    phase = np.empty(count)
    advance = gen.advance_to
    for i, t in enumerate(times.tolist()):
        while k < len(pending) and t0 + pending[k][0] <= t:
            advance(t0 + pending[k][0])
            pending[k][1](gen)
            k += 1
        advance(t)
        out[i] = gen.y
        phase[i] = gen.phase
    return Trajectory(times - t0, out[:, :n], out[:, n:], gen.network.names, gen.unit, phase)
