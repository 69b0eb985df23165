"""
The running pattern generator: a fixed-step integrator that advances the network to a time.

:class:`PatternGenerator` is the thin stateful class around the pure step of
:mod:`cpg_gait.dynamics` (as ``scipy.integrate`` pairs ``rk_step`` with ``RungeKutta``). It owns

* the state θ, θ̇ in the network's own unit and its time t [s];
* the current half of the hip cycle (row of Table 2), switched on the hip oscillator's *own*
  phase φ9 = atan2(−θ̇9/ω, θ9 − θ9o): the first half (0 < φ9 ≤ π) while the hip swings down
  (θ̇9 < 0), the second while it swings up. The switch is located inside the step by secant
  iteration on θ̇9 = 0, so it does not wait for the next step boundary and never drifts as a
  clock on ωt would (the real period is not exactly 2π/ω);
* collapse-free changes of ω and A_h: q and Ω are recomputed while (ω, A_h) ramp smoothly to
  the new target, and at each update the state is mapped so that every oscillator keeps its
  phase and its amplitude relative to the target: θ̇ scaled by ω'/ω (every frequency is a
  multiple of ω), the hip's θ9 − θ9o and θ̇9 by A_h'/A_h. Positions move continuously.

:func:`reference_trajectory` is the accurate reference: scipy's ``solve_ivp`` with the switch
as a terminal event.
"""

from dataclasses import dataclass
import math

import numpy as np

from .dynamics import Dynamics, UnitMismatch  # noqa: F401 - re-exported
from .harmonic_balance import oscillator_parameters
from .network import ConfigError, unit_factor
from .phase_reset import check_gain, check_max_step

STARTS = ('limit-cycle', 'rest', 'table2')


def half_of(displacement, velocity):
    """
    Return the half of the hip cycle (0 or 1) for the hip's θ9 − θ9o and θ̇9.

    Half 0 is Table 2's first row, 0 < φ9 ≤ π: the hip swinging down (θ̇9 < 0), and the
    instant of the hip maximum, which starts it. Half 1 is π < φ9 ≤ 2π.
    """
    if velocity < 0.0 or (velocity == 0.0 and displacement > 0.0):
        return 0
    return 1


def hip_phase(displacement, velocity, frequency):
    """Return the hip's own phase φ9 ∈ [0, 2π) from θ9 − θ9o, θ̇9 and its frequency."""
    return math.atan2(-velocity / frequency, displacement) % (2.0 * math.pi)


@dataclass
class _Transition:
    start: float
    duration: float
    omega: tuple
    hip_amplitude: tuple

    def at(self, t):
        """Return (ω, A_h, done) on the ramp at time t."""
        s = 1.0 if self.duration <= 0 else min(max((t - self.start) / self.duration, 0.0), 1.0)
        s = s * s * (3.0 - 2.0 * s)  # smoothstep: no kink where the ramp begins or ends
        a0, a1 = self.hip_amplitude
        return (self.omega[0] + s * (self.omega[1] - self.omega[0]),
                None if a0 is None else a0 + s * (a1 - a0), s >= 1.0)


class PatternGenerator:
    """
    Integrate a network in real time: ``advance_to(t)``, ``perturb``, retarget.

    Parameters
    ----------
    network: the :class:`~cpg_gait.network.Network`; its unit is the state's unit.
    omega: hip frequency ω [rad/s]; the network's default when None.
    hip_amplitude: A_h in the network's unit; the network's default when None.
    dt: largest integration step [s]; each ``advance_to`` lands exactly on its target
        with equal sub-steps no longer than this.
    start: ``'limit-cycle'``, ``'rest'`` or ``'table2'`` (see :meth:`reset`).
    transition_time: duration [s] of the smooth ramp of a change of ω or A_h.
    preserve_phase: map the state on each change (see module docstring); False is the
        naive change, kept to show what it does.
    max_substeps: at most this many steps per ``advance_to``; a longer gap (a stalled
        process) is skipped: the gait resumes where it was, time jumps.
    vectorised: force the numpy path of :class:`~cpg_gait.dynamics.Dynamics`.

    """

    RAMP_UPDATE = 2e-3  # s of simulated time between parameter updates during a ramp

    def __init__(self, network, omega=None, hip_amplitude=None, dt=1e-3, start='limit-cycle',
                 transition_time=1.0, preserve_phase=True, max_substeps=5000, vectorised=None):
        if not (math.isfinite(dt) and 0 < dt <= 0.1):
            raise ConfigError(f'dt must be in (0, 0.1] s, got {dt!r}')
        self.network = network
        self.unit = network.unit
        self.dt = float(dt)
        self.max_substeps = int(max_substeps)
        self.preserve_phase = bool(preserve_phase)
        self.transition_time = float(transition_time)
        self.dynamics = Dynamics(network, vectorised=vectorised)
        self._n = network.size
        self._hip = network.hip
        self._switching = network.halves == 2 and network.hip is not None
        self.omega = float(network.omega if omega is None else omega)
        self.hip_amplitude = float(network.hip_amplitude if hip_amplitude is None
                                   else hip_amplitude) if self._hip is not None else None
        self.target = (self.omega, self.hip_amplitude)
        self._transition = None
        self._coefficients, self.parameters = self._parameters_for(
            self.omega, self.hip_amplitude)
        self._bounds = self.bounds()
        self.t = 0.0
        self.skipped_time = 0.0
        self.recoveries = 0
        self.reset(start)

    # -- parameters ------------------------------------------------------------------------

    def _network_for(self, hip_amplitude):
        if self._hip is None:
            return self.network
        return self.network.with_hip_amplitude(hip_amplitude)

    def _parameters_for(self, omega, hip_amplitude):
        network = self._network_for(hip_amplitude)
        params = [oscillator_parameters(network, omega, half) for half in range(network.halves)]
        return [self.dynamics.coefficients(network, p) for p in params], params

    def check_target(self, omega=None, hip_amplitude=None, unit=None):
        """
        Raise ConfigError (with the reason) unless (ω, A_h) gives a valid limit cycle.

        ``hip_amplitude`` is in ``unit`` (default the network's); None keeps the target.
        """
        omega = self.target[0] if omega is None else omega
        if unit is not None and isinstance(hip_amplitude, (int, float)) \
                and not isinstance(hip_amplitude, bool):
            hip_amplitude = hip_amplitude * unit_factor(unit, self.unit)
        hip_amplitude = self.target[1] if hip_amplitude is None else hip_amplitude
        for name, value in (('omega', omega), ('hip_amplitude', hip_amplitude)):
            if value is None and name == 'hip_amplitude' and self._hip is None:
                continue
            if not isinstance(value, (int, float)) or isinstance(value, bool) \
                    or not math.isfinite(value) or value <= 0:
                raise ConfigError(f'{name} must be a finite number > 0, got {value!r}')
        self._parameters_for(float(omega), hip_amplitude)

    def set_target(self, omega=None, hip_amplitude=None, unit=None):
        """
        Change ω [rad/s] and/or A_h (in ``unit``, default the network's) while running.

        The change ramps over ``transition_time``; an invalid target raises ConfigError and
        leaves everything as it was.
        """
        if hip_amplitude is not None and unit is not None:
            hip_amplitude = hip_amplitude * unit_factor(unit, self.unit)
        if hip_amplitude is not None and self._hip is None:
            raise ConfigError('this network has no hip oscillator to take an amplitude')
        omega = self.target[0] if omega is None else omega
        hip_amplitude = self.target[1] if hip_amplitude is None else hip_amplitude
        self.check_target(omega, hip_amplitude)
        self.target = (float(omega), hip_amplitude)
        self._transition = _Transition(
            self.t, self.transition_time, (self.omega, float(omega)),
            (self.hip_amplitude, hip_amplitude))
        self._last_update = self.t
        if not self.preserve_phase or self.transition_time <= 0:
            self._apply_transition(self.t)

    def _apply_transition(self, t):
        """Move (ω, A_h) along the ramp to time t and map the state; end the ramp at its end."""
        tr = self._transition
        omega, amp, done = tr.at(t)
        if done or not self.preserve_phase:
            omega, amp = tr.omega[1], tr.hip_amplitude[1]
            self._transition = None
        if self.preserve_phase:
            y = np.array(self.y, float)
            n, hip = self._n, self._hip
            y[n:] *= omega / self.omega
            if hip is not None and amp != self.hip_amplitude:
                a_ratio = amp / self.hip_amplitude
                o = self.parameters[self.half].offset[hip]
                y[hip] = o + (y[hip] - o) * a_ratio
                y[n + hip] *= a_ratio
            self.y = self.dynamics.state(y[:n], y[n:])
        self.omega, self.hip_amplitude = omega, amp
        self._coefficients, self.parameters = self._parameters_for(omega, amp)
        self._bounds = self.bounds()
        self._last_update = t

    # -- state -----------------------------------------------------------------------------

    def limit_cycle_state(self, phase=0.0):
        """Return (θ, θ̇) on the target solution (eqs 17-19) at hip phase φ9 = ``phase``."""
        net = self.network
        half = 0 if (math.sin(phase) > 0 or math.isclose(phase % (2 * math.pi), 0.0,
                                                         abs_tol=1e-12)) else 1
        if not self._switching:
            half = 0
        params = self.parameters[half]
        m = net.multiple
        arg = m * phase + net.phase
        theta = params.offset + params.amplitude * np.cos(arg)
        dtheta = -m * self.omega * params.amplitude * np.sin(arg)
        return theta, dtheta

    def reset(self, start='limit-cycle', phase=0.0):
        """
        Put the state at a start: on the limit cycle at ``phase``, at rest, or Table 2's.

        ``'limit-cycle'``: on the target solution at hip phase ``phase`` (0: hip maximum),
        so the first cycle already is the gait. ``'rest'``: every angle and velocity zero.
        ``'table2'``: the angles of Table 2's first row read as initial values
        (θ3, θ9, θ12 = A3, A9, A12 = −29°, 50°, 10°), velocities zero.
        """
        if start == 'limit-cycle':
            theta, dtheta = self.limit_cycle_state(phase)
        elif start == 'rest':
            theta, dtheta = np.zeros(self._n), np.zeros(self._n)
        elif start == 'table2':
            theta, dtheta = np.array(self.parameters[0].amplitude), np.zeros(self._n)
        else:
            raise ConfigError(f'start must be one of {STARTS}, got {start!r}')
        self.set_state(theta, dtheta)

    def set_state(self, theta, dtheta, unit=None):
        """Set θ, θ̇ (in ``unit``, default the network's); the half follows the hip's phase."""
        factor = 1.0 if unit is None else unit_factor(unit, self.unit)
        theta = np.asarray(theta, float) * factor
        dtheta = np.asarray(dtheta, float) * factor
        if theta.shape != (self._n,) or dtheta.shape != (self._n,):
            raise ValueError(f'a state needs {self._n} angles and {self._n} velocities')
        self.y = self.dynamics.state(theta, dtheta)
        self._update_half()
        if self._state_ok():
            self._good = (self.y, self.half)

    def _update_half(self):
        if self._switching:
            hip = self._hip
            # the offset of θ9 is the same in both halves of the preset; use the current one
            offset = self.parameters[0].offset[hip]
            self.half = half_of(self.y[hip] - offset, self.y[self._n + hip])
        else:
            self.half = 0

    @property
    def positions(self):
        """Return θ (network unit) as a numpy array."""
        return np.asarray(self.y[:self._n], float)

    @property
    def velocities(self):
        """Return θ̇ (network unit per second) as a numpy array."""
        return np.asarray(self.y[self._n:], float)

    def state_in(self, unit):
        """Return (θ, θ̇) converted to ``unit`` ('deg' or 'rad')."""
        factor = unit_factor(self.unit, unit)
        y = np.asarray(self.y, float) * factor
        return y[:self._n], y[self._n:]

    @property
    def phase(self):
        """Return the hip's own phase φ9 ∈ [0, 2π) (ωt on the limit cycle)."""
        hip = self._hip if self._hip is not None else 0
        displacement = self.y[hip] - self.parameters[self.half].offset[hip]
        return hip_phase(displacement, self.y[self._n + hip],
                         self.network.multiple[hip] * self.omega)

    # -- perturbation ----------------------------------------------------------------------

    def perturb(self, key, dtheta=0.0, ddtheta=0.0, unit=None):
        """
        Add Δθ and Δθ̇ to one oscillator (by name or paper index), in ``unit``.

        ``unit`` defaults to the network's; pass ``'rad'`` for values in rad and rad/s.
        """
        if unit is not None and unit != self.unit:
            factor = unit_factor(unit, self.unit)
            dtheta, ddtheta = dtheta * factor, ddtheta * factor
        if not (math.isfinite(dtheta) and math.isfinite(ddtheta)):
            raise ValueError('a perturbation must be finite')
        i = self.network.index(key)
        y = list(self.y)
        y[i] += dtheta
        y[self._n + i] += ddtheta
        self.y = self.dynamics.state(y[:self._n], y[self._n:])
        self._update_half()

    # -- phase shift -----------------------------------------------------------------------

    SHIFT_STEPS_PER_CYCLE = 256  # RK4 steps per hip cycle along the orbit: 128 per knee cycle

    def shift_phase(self, delta):
        """
        Move the whole network by ``delta`` rad of hip phase along its own flow; return it.

        The state is integrated (forward for ``delta > 0``, backward otherwise, |delta| ≤ π)
        with the current coefficients, switching halves at θ̇9 = 0 as the run does, for the
        time that changes the hip's phase by ``delta``: a time shift of about delta/ω, so the
        hip moves by delta and the 2ω knees by 2·delta, and the coupling's relative phases
        and the amplitudes stay those of the trajectory. ``t`` does not change. Returns the
        applied shift [rad] (0.0 when the shifted state would leave the bounds).
        """
        delta = float(delta)
        if not math.isfinite(delta) or abs(delta) > math.pi:
            raise ValueError(f'a phase shift must be finite and within ±π rad, got {delta!r}')
        if delta == 0.0 or self._hip is None:
            return 0.0
        frequency = self.network.multiple[self._hip] * self.omega
        start = self.phase
        y, half, remaining = self.y, self.half, delta
        for _ in range(4):  # the phase's speed varies along the orbit: correct the residual
            y, half = self._flow(y, half, remaining / frequency)
            moved = _wrap(self._phase_of(y, half) - start)
            remaining = delta - moved
            if abs(remaining) < 1e-9:
                break
        previous = self.y, self.half
        self.y, self.half = y, half
        if not self._state_ok():
            self.y, self.half = previous
            return 0.0
        self._good = (self.y, self.half)
        return delta

    def reset_phase(self, target_phase, gain=1.0, max_step=1.0):
        """
        Move the phase toward ``target_phase`` by ``gain`` × the wrapped error; return the shift.

        The error target − φ9 is wrapped to [−π, π); the shift is gain × error clipped to
        ±``max_step`` rad and applied by :meth:`shift_phase` (phase resetting at a touchdown:
        leg B's at 0, leg A's at π).
        """
        gain, max_step = check_gain(gain), check_max_step(max_step)
        if isinstance(target_phase, bool) or not isinstance(target_phase, (int, float)) \
                or not math.isfinite(target_phase):
            raise ValueError(f'target_phase must be a finite number, got {target_phase!r}')
        step = gain * _wrap(target_phase - self.phase)
        step = min(max(step, -max_step), max_step)
        return self.shift_phase(step)

    def _phase_of(self, y, half):
        hip = self._hip
        return hip_phase(y[hip] - self.parameters[half].offset[hip], y[self._n + hip],
                         self.network.multiple[hip] * self.omega)

    def _flow(self, y, half, duration):
        """Integrate (y, half) for ``duration`` s (negative: backward), current coefficients."""
        period = 2.0 * math.pi / (self.network.multiple[self._hip] * self.omega)
        steps = max(1, math.ceil(abs(duration) / period * self.SHIFT_STEPS_PER_CYCLE))
        h = duration / steps
        step = self.dynamics.step
        iv = self._n + self._hip
        for _ in range(steps):
            y_new = step(y, h, self._coefficients[half])
            v = y_new[iv]
            if self._switching and ((v > 0.0) if half == 0 else (v < 0.0)):
                y_new, half = self._through_switch(y, half, h)
            y = y_new
        return y, half

    def _through_switch(self, y, half, h):
        """Step ``h`` (either sign) from y, switching the half where θ̇9 = 0; return (y, half)."""
        step = self.dynamics.step
        iv = self._n + self._hip
        coefficients = self._coefficients[half]
        lo, hi, v_lo, v_hi = 0.0, 1.0, y[iv], step(y, h, coefficients)[iv]
        u = v_lo / (v_lo - v_hi)
        for _ in range(4):  # regula falsi on the fraction u of the step
            y_s = step(y, u * h, coefficients)
            v_s = y_s[iv]
            if abs(v_s) <= 1e-12 * (abs(y[iv]) + 1.0):
                break
            if (v_s < 0.0) == (v_lo < 0.0):
                lo, v_lo = u, v_s
            else:
                hi, v_hi = u, v_s
            u = lo + (hi - lo) * v_lo / (v_lo - v_hi)
        else:
            y_s = step(y, u * h, coefficients)
        half = 1 - half
        rest = (1.0 - u) * h
        return (step(y_s, rest, self._coefficients[half]) if rest != 0.0 else y_s), half

    # -- integration -----------------------------------------------------------------------

    def advance_to(self, t_target):
        """
        Integrate to time ``t_target`` [s] in equal sub-steps of at most ``dt``.

        Returns the number of steps taken. A gap needing more than ``max_substeps`` steps is
        integrated for ``max_substeps · dt`` and the rest skipped (added to
        ``skipped_time``). A non-finite or out-of-bounds state is replaced by the limit
        cycle at the last good hip phase (counted in ``recoveries``).
        """
        t_target = float(t_target)  # a numpy scalar would make every step numpy arithmetic
        gap = t_target - self.t
        if not gap > 0.0:
            return 0
        steps = max(1, math.ceil(gap / self.dt - 1e-9))
        if steps > self.max_substeps:
            self.skipped_time += gap - self.max_substeps * self.dt
            self.t = t_target - self.max_substeps * self.dt
            steps = self.max_substeps
        h = (t_target - self.t) / steps
        step = self.dynamics.step
        t0 = self.t
        y = self.y
        for k in range(steps):
            if self._transition is not None:
                t_now = t0 + k * h
                if t_now - self._last_update >= self.RAMP_UPDATE or \
                        t_now >= self._transition.start + self._transition.duration:
                    self.y = y
                    self._apply_transition(t_now)
                    y = self.y
            coefficients = self._coefficients[self.half]
            y_new = step(y, h, coefficients)
            if self._switching:
                v = y_new[self._n + self._hip]
                if (v > 0.0) if self.half == 0 else (v < 0.0):
                    y_new = self._step_through_switch(y, h)
            y = y_new
        self.y = y
        self.t = t_target
        if self._state_ok():
            self._good = (y, self.half)
        else:
            self._recover()
        return steps

    def _step_through_switch(self, y, h):
        """Step to where θ̇9 = 0 inside this step, switch the half, step the rest."""
        step = self.dynamics.step
        iv = self._n + self._hip
        coefficients = self._coefficients[self.half]
        v0 = y[iv]
        lo, hi, v_lo, v_hi = 0.0, h, v0, step(y, h, coefficients)[iv]
        s = h * v_lo / (v_lo - v_hi)
        for _ in range(4):  # regula falsi on the hip velocity; converges in 2-3 iterations
            y_s = step(y, s, coefficients)
            v_s = y_s[iv]
            if abs(v_s) <= 1e-12 * (abs(v0) + 1.0) or hi - lo <= 1e-12:
                break
            if (v_s < 0.0) == (v_lo < 0.0):
                lo, v_lo = s, v_s
            else:
                hi, v_hi = s, v_s
            s = lo + (hi - lo) * v_lo / (v_lo - v_hi)
        else:
            y_s = step(y, s, coefficients)
        self.half = 1 - self.half
        rest = h - s
        return step(y_s, rest, self._coefficients[self.half]) if rest > 0 else y_s

    def bounds(self):
        """
        Return (angle, velocity) half-widths [network unit, unit/s] a state must stay in.

        Each angle must stay within ``center ± 3·span`` and each velocity within
        ``± 3·span·m·ω``, where center is the mean of the oscillator's offsets and span the
        largest |θo − center| + |A| over the halves: three times the widest target motion.
        """
        params = self.parameters
        offsets = np.array([p.offset for p in params])
        amps = np.abs(np.array([p.amplitude for p in params]))
        center = offsets.mean(axis=0)
        span = (np.abs(offsets - center) + amps).max(axis=0)
        velocity = 3.0 * span * self.network.multiple * self.omega
        return center.tolist(), (3.0 * span).tolist(), velocity.tolist()

    def _state_ok(self):
        # NaN fails every comparison, so 'not (|x| <= limit)' also catches non-finite values
        center, angle_limit, velocity_limit = self._bounds
        n = self._n
        if self.dynamics.vectorised:
            y = np.asarray(self.y, float)
            return bool(np.all(np.abs(y[:n] - center) <= angle_limit)
                        and np.all(np.abs(y[n:]) <= velocity_limit))
        y = self.y
        for i in range(n):
            if not (abs(y[i] - center[i]) <= angle_limit[i]
                    and abs(y[n + i]) <= velocity_limit[i]):
                return False
        return True

    def _recover(self):
        """Replace a bad state by the limit cycle at the hip phase of the last good one."""
        self.recoveries += 1
        self.y, self.half = self._good
        theta, dtheta = self.limit_cycle_state(self.phase)
        self.set_state(theta, dtheta)


def _wrap(angle):
    """Return ``angle`` wrapped to [−π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def reference_trajectory(network, y0, t_span, omega=None, hip_amplitude=None, t_eval=None,
                         rtol=1e-10, atol=1e-10, method='DOP853'):
    """
    Integrate with scipy's ``solve_ivp``, switching halves at the hip's θ̇9 = 0 events.

    ``network`` and its unit, ``omega`` and ``hip_amplitude`` are as for
    :class:`PatternGenerator`; ``y0`` is the initial (θ, θ̇) as a flat array of 2n numbers,
    ``t_span`` the interval (t0, t1) [s], ``t_eval`` the times at which to return the state,
    and ``rtol``, ``atol``, ``method`` go to ``solve_ivp``. Returns (t, y) with y of shape
    (len(t), 2n).
    """
    from scipy.integrate import solve_ivp  # the reference only: keeps the node's start light
    gen = PatternGenerator(network, omega=omega, hip_amplitude=hip_amplitude,
                           vectorised=True, start='rest')
    n, hip = network.size, network.hip
    gen.set_state(np.asarray(y0[:n]), np.asarray(y0[n:]))
    half = gen.half
    switching = gen._switching
    t0, t1 = t_span
    t_eval = np.asarray(t_eval if t_eval is not None else [t1], float)
    out_t, out_y = [], []
    y = np.asarray(y0, float)
    while t0 < t1:
        coefficients = gen._coefficients[half]

        def fun(_t, s, c=coefficients):
            return gen.dynamics.derivative(s, c)

        events = None
        if switching:
            def event(_t, s):
                return s[n + hip]
            event.terminal = True
            event.direction = 1.0 if half == 0 else -1.0
            events = [event]
        mask = (t_eval >= t0) & (t_eval <= t1)
        sol = solve_ivp(fun, (t0, t1), y, method=method, rtol=rtol, atol=atol,
                        t_eval=t_eval[mask], events=events)
        if not sol.success:
            raise RuntimeError(f'solve_ivp failed: {sol.message}')
        if switching and sol.t_events[0].size:
            t_switch = float(sol.t_events[0][0])
            keep = sol.t <= t_switch
            out_t.append(sol.t[keep])
            out_y.append(sol.y[:, keep].T)
            y = sol.y_events[0][0]
            if t_switch <= t0:  # event at the very start: just flip and go on
                t_switch = t0
            t0 = t_switch
            t_eval = t_eval[t_eval > t_switch]
            half = 1 - half
        else:
            out_t.append(sol.t)
            out_y.append(sol.y.T)
            break
    return np.concatenate(out_t), np.concatenate(out_y)
