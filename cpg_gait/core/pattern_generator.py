"""
The running pattern generator: a fixed-step integrator that advances the network to a time.

:class:`PatternGenerator` is the thin stateful class around the pure step of
:mod:`cpg_gait.core.dynamics` (as ``scipy.integrate`` pairs ``rk_step`` with ``RungeKutta``). It
owns
* the state θ, θ̇ in the network's own unit and its time t [s];
* the current half of the hip cycle (row of Table 2), switched on the hip oscillator's *own*
  phase φ9 = atan2(−θ̇9/ω, θ9 − θ9o): the first half (0 < φ9 ≤ π) while the hip swings down
  (θ̇9 < 0), the second while it swings up. The switch is located inside the step by secant
  iteration on θ̇9 = 0, so it does not wait for the next step boundary and never drifts as a
  clock on ωt would (the real period is not exactly 2π/ω);
* the gait (ω, A_h) resolved to oscillator parameters (:class:`Gait`), and collapse-free
  changes of it: q and Ω are recomputed while (ω, A_h) ramp to the new target, the state
  mapped at each update (:mod:`cpg_gait.core.transition`);
* the guard: a state that is not finite or swings far beyond the gait is put back on the
  limit cycle, and a kick the guard could not hold is refused up front.

:func:`reference_trajectory` is the accurate reference: scipy's ``solve_ivp`` with the switch
as a terminal event.
"""

import copy
from dataclasses import dataclass
import math

from cpg_gait.core.calibration_table import table_for
from cpg_gait.core.dynamics import check_integrable
from cpg_gait.core.dynamics import make_dynamics
from cpg_gait.core.dynamics import oscillator_rates
from cpg_gait.core.harmonic_balance import oscillator_parameters
from cpg_gait.core.network import ConfigError, unit_factor
from cpg_gait.core.phase_reset import check_gain, check_max_step
from cpg_gait.core.phase_warp import check_spread, PhaseWarp
from cpg_gait.core.transition import map_state, Ramp
import numpy as np

STARTS = ('limit-cycle', 'rest', 'table2')
#: A gap longer than this [s] between two ``advance_to`` targets is a stall (see max_gap).
DEFAULT_MAX_GAP = 5.0
#: The look-ahead of :meth:`PatternGenerator.predict` steps at this over the fastest
#: oscillator's rate (never finer than ``dt``): about 5 ms at ω = 1, where ``advance_to``
#: takes 1 ms steps, and within 1e-8 rad of it (test_pattern_generator).
PREDICT_RATE_STEP = 0.02
#: Through a ramp the look-ahead re-resolves the gait this often [s] (``advance_to``: every
#: RAMP_UPDATE): each resolve costs a calibration lookup, and a 0.1 s look-ahead at 50 Hz
#: re-resolving every 2 ms took more than a core for as long as a ramp lasted.
PREDICT_RAMP_UPDATE = 0.02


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


@dataclass(frozen=True, eq=False)
class Gait:
    """
    A resolved gait: (ω, A_h) and the oscillator parameters that give it, per half.

    Attributes
    ----------
    omega: hip frequency ω [rad/s].
    hip_amplitude: A_h in the network's unit (None for a network without a hip).
    parameters: one :class:`~cpg_gait.core.harmonic_balance.OscillatorParameters` per half.
    coefficients: the same packed for the dynamics' step, per half.

    """

    omega: float
    hip_amplitude: float
    parameters: tuple
    coefficients: tuple


class PatternGenerator:
    """
    Integrate a network in real time: ``advance_to(t)``, ``perturb``, ``set_target``.

    Parameters
    ----------
    network: the :class:`~cpg_gait.core.network.Network`; its unit is the state's unit.
    omega: hip frequency ω [rad/s]; the network's default when None.
    hip_amplitude: A_h in ``unit``; the network's default when None.
    unit: the unit of ``hip_amplitude``; the network's when None.
    dt: largest integration step [s]; each ``advance_to`` lands exactly on its target
        with equal sub-steps no longer than this.
    start: ``'limit-cycle'``, ``'rest'`` or ``'table2'`` (see :meth:`reset`).
    transition_time: duration [s] of the smooth ramp of a change of ω or A_h.
    preserve_phase: map the state on each change (see :mod:`cpg_gait.core.transition`); False is
        the naive change, kept to show what it does.
    max_gap: a gap [s] between two ``advance_to`` targets longer than this is a stall: only
        its last ``max_gap`` seconds are integrated, the rest is skipped (``skipped_time``).
    vectorised: force the numpy path of the dynamics
        (:func:`~cpg_gait.core.dynamics.make_dynamics`).
    correction: where q and Ω are corrected after harmonic balance: ``'auto'`` the
        network's calibration table if it has one (:mod:`cpg_gait.core.calibration`), None the
        paper's harmonic balance alone, or an object with ``correct(params, ω, A_h)``.

    """

    RAMP_UPDATE = 2e-3  # s of simulated time between parameter updates during a ramp

    def __init__(self, network, omega=None, hip_amplitude=None, unit=None, dt=1e-3,
                 start='limit-cycle', transition_time=1.0, preserve_phase=True,
                 max_gap=DEFAULT_MAX_GAP, vectorised=None, correction='auto'):
        if not (math.isfinite(dt) and 0 < dt <= 0.1):
            raise ConfigError(f'dt must be in (0, 0.1] s, got {dt!r}')
        self.network = network
        self.unit = network.unit
        self.dt = float(dt)
        self.max_gap = float(max_gap)
        self.preserve_phase = bool(preserve_phase)
        self.transition_time = float(transition_time)
        self.dynamics = make_dynamics(network, vectorised=vectorised)
        self._n = network.size
        self._hip = network.hip
        #: True when the Table 2 half switches on the hip's phase.
        self.switching = network.halves == 2 and network.hip is not None
        self._kick_limits = (0.0, 0.0)
        self._ramp = None
        #: Phase shifts spread over time (:meth:`reset_phase` with ``spread``).
        self.warp = PhaseWarp()
        self.correction = table_for(network) if correction == 'auto' else correction
        self.target = None
        self._predict_cache = None  # (gait, target, dt, look-ahead step) of the last predict
        self.gait = self.target = self.resolve(omega, hip_amplitude, unit)
        self._update_bounds()
        self.t = 0.0
        self.skipped_time = 0.0
        self.recoveries = 0
        self.half = 0
        self.reset(start)

    # -- gaits -----------------------------------------------------------------------------

    @property
    def omega(self):
        """Return the hip frequency ω [rad/s] now (on a ramp: the ramp's current value)."""
        return self.gait.omega

    @property
    def hip_amplitude(self):
        """Return A_h now, in the network's unit."""
        return self.gait.hip_amplitude

    @property
    def parameters(self):
        """Return the oscillator parameters now, one set per half."""
        return self.gait.parameters

    @property
    def coefficients(self):
        """Return the dynamics' packed coefficients now, one set per half."""
        return self.gait.coefficients

    def resolve(self, omega=None, hip_amplitude=None, unit=None):
        """
        Return the :class:`Gait` of (ω [rad/s], A_h in ``unit``), or raise ConfigError.

        None keeps the target's value (the network's defaults before there is one); ``unit``
        defaults to the network's.
        """
        if hip_amplitude is not None and self._hip is None:
            raise ConfigError('this network has no hip oscillator to take an amplitude')
        for name, value in (('omega', omega), ('hip_amplitude', hip_amplitude)):
            if value is not None and (not isinstance(value, (int, float))
                                      or isinstance(value, bool)
                                      or not math.isfinite(value) or value <= 0):
                raise ConfigError(f'{name} must be a finite number > 0, got {value!r}')
        target = self.target
        if omega is None:
            omega = self.network.omega if target is None else target.omega
        if hip_amplitude is None and self._hip is not None:
            hip_amplitude = self.network.hip_amplitude if target is None else target.hip_amplitude
        elif hip_amplitude is not None and unit is not None:
            hip_amplitude = float(hip_amplitude) * unit_factor(unit, self.unit)
        omega = float(omega)
        if self._hip is not None and hasattr(self.correction, 'check'):
            self.correction.check(omega, hip_amplitude)
        gait = self._gait(omega, hip_amplitude)
        check_integrable(self.network, gait.parameters, self.dt)
        return gait

    def _gait(self, omega, hip_amplitude):
        """Return the Gait of (ω, A_h in the network's unit): harmonic balance per half."""
        net = self.network
        parameters = [
            oscillator_parameters(net, omega, half,
                                  amplitude=net.amplitudes(half, hip_amplitude)
                                  if self._hip is not None else None)
            for half in range(net.halves)]
        if self.correction is not None:
            parameters = self.correction.correct(parameters, omega, hip_amplitude)
        coefficients = tuple(self.dynamics.coefficients(net, p) for p in parameters)
        return Gait(omega, hip_amplitude, tuple(parameters), coefficients)

    def set_target(self, omega=None, hip_amplitude=None, unit=None):
        """
        Change ω [rad/s] and/or A_h (in ``unit``, default the network's) while running.

        The change ramps over ``transition_time``; an invalid target raises ConfigError and
        leaves everything as it was.
        """
        self.retarget(self.resolve(omega, hip_amplitude, unit))

    def retarget(self, gait):
        """Start the ramp from the current gait to a resolved :class:`Gait`."""
        self.target = gait
        self._ramp = Ramp.continued(self._ramp, self.t, self.transition_time,
                                    (self.omega, gait.omega),
                                    (self.hip_amplitude, gait.hip_amplitude))
        self._last_update = self.t
        if not self.preserve_phase or self.transition_time <= 0:
            self._follow_ramp(self.t)

    @property
    def in_transition(self):
        """Return True while a change of gait is ramping."""
        return self._ramp is not None

    def _follow_ramp(self, t):
        """Move (ω, A_h) along the ramp to time t and map the state; end the ramp at its end."""
        omega, amp, done = self._ramp.at(t)
        if done or not self.preserve_phase:
            gait = self.target
            self._ramp = None
        else:
            gait = self._gait(omega, amp)
        if self.preserve_phase:
            hip = self._hip
            ratio = (1.0 if hip is None or gait.hip_amplitude == self.hip_amplitude
                     else gait.hip_amplitude / self.hip_amplitude)
            y = self.y
            theta, dtheta = map_state(
                y[:self._n], y[self._n:], gait.omega / self.omega, hip,
                self.parameters[self.half].offset[hip] if hip is not None else 0.0, ratio)
            self.y = self.dynamics.state(theta, dtheta)
        self.gait = gait
        self._update_bounds()
        self._last_update = t

    # -- state -----------------------------------------------------------------------------

    def limit_cycle_state(self, phase=0.0):
        """Return (θ, θ̇) on the target solution (eqs 17-19) at hip phase φ9 = ``phase``."""
        theta, dtheta = target_solution(self.network, self.omega, self.hip_amplitude, phase)
        return theta[0], dtheta[0]

    def target_cycle(self, omega=None, hip_amplitude=None, unit=None, samples=2048):
        """
        Return (θ, θ̇) of one whole cycle of the target solution, shape (samples, n) each.

        The gait is (``omega`` [rad/s], ``hip_amplitude`` in ``unit``, default the network's);
        None takes the current target. The angles come in ``unit`` too (rad/s for the
        velocities when ``unit`` is ``'rad'``). The samples are equally spaced in the hip
        phase and include both of its extremes (φ9 = 0 and π).
        """
        factor = 1.0 if unit is None else unit_factor(unit, self.unit)
        omega = self.target.omega if omega is None else float(omega)
        hip_amplitude = (self.target.hip_amplitude if hip_amplitude is None
                         else hip_amplitude * factor)
        phases = np.arange(samples) * (2.0 * math.pi / samples)
        theta, dtheta = target_solution(self.network, omega, hip_amplitude, phases)
        return theta / factor, dtheta / factor

    def predict(self, offsets, unit=None):
        """
        Return (θ, θ̇) of the gait's own future at ``t + offsets[k]``, shape (k, n) each.

        A copy of the state (not of the object graph: the network, the dynamics and the
        coefficients are shared and never changed in place) is integrated ahead as
        :meth:`advance_to` integrates this generator, through ramps and half switches, but
        with steps of up to ``PREDICT_RATE_STEP`` over the fastest oscillator's rate (within
        1e-8 rad of 1 ms ticks) and, through a ramp, a new gait every
        ``PREDICT_RAMP_UPDATE`` (so within about 4e-3 rad over 0.1 s, 6e-3 rad over 0.5 s,
        of what the ramp gives in ticks); this generator is left unchanged. ``offsets`` [s]
        must not decrease. Angles come in ``unit`` (default the network's).
        """
        ahead = copy.copy(self)
        ahead.dt = self._predict_step()
        ahead.RAMP_UPDATE = max(self.RAMP_UPDATE, PREDICT_RAMP_UPDATE)
        factor = 1.0 if unit is None else unit_factor(self.unit, unit)
        n = self._n
        out = np.empty((len(offsets), 2 * n))
        t0 = self.t
        for k, offset in enumerate(offsets):
            ahead.advance_to(t0 + offset)
            out[k] = ahead.y
        out *= factor
        return out[:, :n], out[:, n:]

    def _predict_step(self):
        # cached per (gait, target): a ramp resolves a new gait every RAMP_UPDATE
        gait, target, dt = self.gait, self.target, self.dt
        cached = self._predict_cache
        if cached is None or cached[0] is not gait or cached[1] is not target \
                or cached[2] != dt:
            rate = max(float(np.max(oscillator_rates(self.network, g.parameters)))
                       for g in (gait, target))
            cached = self._predict_cache = (gait, target, dt,
                                            max(dt, PREDICT_RATE_STEP / rate))
        return cached[3]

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
        self.warp.clear()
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
        if self.switching:
            hip = self._hip
            # θ9o is the same in both halves (a network whose hip offset differed per half
            # would switch at θ̇9 = 0 all the same: only the velocity's sign decides)
            offset = self.parameters[self.half].offset[hip]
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

    def set_kick_limits(self, delta_theta, delta_theta_dot, unit=None):
        """
        Declare the largest kick |Δθ|, |Δθ̇| (in ``unit``) that :meth:`perturb` must hold.

        The guard (:meth:`bounds`) widens by what such a kick can add to an oscillator's
        swing, so that a kick within these limits is never undone by it.
        """
        factor = 1.0 if unit is None else unit_factor(unit, self.unit)
        limits = (abs(float(delta_theta)) * factor, abs(float(delta_theta_dot)) * factor)
        if not all(math.isfinite(v) for v in limits):
            raise ValueError('kick limits must be finite')
        self._kick_limits = limits
        self._update_bounds()

    def perturb(self, index, delta_theta=0.0, delta_theta_dot=0.0, unit=None):
        """
        Add Δθ and Δθ̇ (in ``unit``, default the network's) to oscillator ``index``.

        Raises ValueError, changing nothing, for a non-finite kick or one that would swing
        the oscillator beyond what the guard holds (see :meth:`bounds`) or beyond ±π rad.
        """
        if unit is not None and unit != self.unit:
            factor = unit_factor(unit, self.unit)
            delta_theta, delta_theta_dot = delta_theta * factor, delta_theta_dot * factor
        if not (math.isfinite(delta_theta) and math.isfinite(delta_theta_dot)):
            raise ValueError('a perturbation must be finite')
        y = list(self.y)
        y[index] += delta_theta
        y[self._n + index] += delta_theta_dot
        center, hold, _ = self._bounds
        swing = self._swing(y, index)
        half_turn = math.pi * unit_factor('rad', self.unit)
        name = self.network.names[index]
        if not swing <= hold[index]:
            raise ValueError(
                f'{name} would swing {swing:.4g} {self.unit} about its centre, beyond the '
                f'{hold[index]:.4g} {self.unit} the guard holds (still swinging from an '
                'earlier kick, or a kick beyond the declared limits)')
        # Far outside its limit cycle a Rayleigh oscillator is stiff: its damping
        # δ(1 − q θ̇²)θ̇ has the slope −3δqθ̇², and RK4 at step dt stays stable (and accurate)
        # while 3δqθ̇²·dt ≤ 1 (q of the half it is in).
        stiffness = 3.0 * self.network.delta[index] * self.parameters[self.half].q[index]
        if not stiffness * y[self._n + index] ** 2 * self.dt <= 1.0:
            raise ValueError(f'{name} would move too fast for the integration step '
                             f'({y[self._n + index]:.4g} {self.unit}/s)')
        if not abs(center[index]) + swing <= half_turn:
            raise ValueError(f'{name} would swing beyond ±π rad')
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
        # a numpy scalar here would turn the state, and every later step, into numpy arithmetic
        frequency = float(self.network.multiple[self._hip]) * self.omega
        goal = self.phase + delta
        y, half, remaining = self.y, self.half, delta
        for _ in range(4):  # the phase's speed varies along the orbit: correct the residual
            flowed = self._flow(y, half, remaining / frequency)
            if flowed is None:  # the flow left the guard (or became non-finite): no shift
                return 0.0
            y, half = flowed
            # the residual is wrapped about the goal, not about the start: a shift near ±π
            # that overshoots by a hair is then a hair to go back, not a whole turn
            remaining = -_wrap(self._phase_of(y, half) - goal)
            if not math.isfinite(remaining):
                return 0.0
            if abs(remaining) < 1e-9:
                break
        previous = self.y, self.half
        self.y, self.half = y, half
        if not self._state_ok():
            self.y, self.half = previous
            return 0.0
        self._good = (self.y, self.half)
        return delta

    def reset_phase(self, target_phase, gain=1.0, max_step=1.0, spread=False):
        """
        Move the phase toward ``target_phase`` by ``gain`` × the wrapped error; return the shift.

        The error target − φ9 is wrapped to [−π, π); the shift is gain × error clipped to
        ±``max_step`` rad (phase resetting at a touchdown: leg B's at 0, leg A's at π). With
        ``spread`` False it is applied at once by :meth:`shift_phase`; with ``spread`` True (or
        a number s in (0, 1]) it is spread by :attr:`warp` over at most the next half hip
        cycle, at least s of it (True: s = 1; :mod:`cpg_gait.core.phase_warp`: no joint faster
        than 1.45× its own speed), the error counting the shift still under way, and clipped
        to what one warp can make.
        """
        gain, max_step = check_gain(gain), check_max_step(max_step)
        if isinstance(target_phase, bool) or not isinstance(target_phase, (int, float)) \
                or not math.isfinite(target_phase):
            raise ValueError(f'target_phase must be a finite number, got {target_phase!r}')
        fraction = None if spread is False else 1.0 if spread is True else check_spread(spread)
        ahead = self.warp.remaining(self.t) if fraction is not None else 0.0
        step = gain * _wrap(target_phase - self.phase - ahead)
        step = min(max(step, -max_step), max_step)
        if fraction is None:
            return self.shift_phase(step)
        if self._hip is None:
            return 0.0
        return self.warp.add(self.t, step, float(self.network.multiple[self._hip]) * self.omega,
                             fraction)

    def _phase_of(self, y, half):
        hip = self._hip
        return hip_phase(y[hip] - self.parameters[half].offset[hip], y[self._n + hip],
                         self.network.multiple[hip] * self.omega)

    def _flow(self, y, half, duration):
        """
        Integrate (y, half) for ``duration`` s (negative: backward), current coefficients.

        Returns None, instead of a state, when ``duration`` is not finite or longer than one
        hip period, or when the flow leaves the guard's bounds (backward in time a Rayleigh
        oscillator's limit cycle repels: off it, the state runs away).
        """
        period = 2.0 * math.pi / (float(self.network.multiple[self._hip]) * self.omega)
        if not (math.isfinite(duration) and abs(duration) <= period):
            return None
        steps = max(1, math.ceil(abs(duration) / period * self.SHIFT_STEPS_PER_CYCLE))
        h = float(duration) / steps
        step = self.dynamics.step
        iv = self._n + self._hip
        guard = self._bounds[2]
        for _ in range(steps):
            y_new = step(y, h, self.gait.coefficients[half])
            v = y_new[iv]
            if self.switching and ((v > 0.0) if half == 0 else (v < 0.0)):
                y_new, half = self._through_switch(y, half, h)
            y = y_new
            for i in range(self._n):
                if not self._swing(y, i) <= guard[i]:  # NaN fails this too
                    return None
        return y, half

    def _through_switch(self, y, half, h):
        """Step ``h`` (either sign) from y, switching the half where θ̇9 = 0; return (y, half)."""
        step = self.dynamics.step
        iv = self._n + self._hip
        coefficients = self.gait.coefficients[half]
        lo, hi, v_lo, v_hi = 0.0, 1.0, y[iv], step(y, h, coefficients)[iv]
        u = _secant(lo, hi, v_lo, v_hi)
        for _ in range(4):  # regula falsi on the fraction u; converges in 2-3 iterations
            y_s = step(y, u * h, coefficients)
            v_s = y_s[iv]
            if abs(v_s) <= 1e-12 * (abs(y[iv]) + 1.0):
                break
            if (v_s < 0.0) == (v_lo < 0.0):
                lo, v_lo = u, v_s
            else:
                hi, v_hi = u, v_s
            u = _secant(lo, hi, v_lo, v_hi)
        else:
            y_s = step(y, u * h, coefficients)
        half = 1 - half
        rest = (1.0 - u) * h
        return (step(y_s, rest, self.gait.coefficients[half]) if rest != 0.0 else y_s), half

    # -- integration -----------------------------------------------------------------------

    def advance_to(self, t_target, law=None):
        """
        Integrate to time ``t_target`` [s] in equal sub-steps of at most ``dt``.

        Returns the number of steps taken. A gap longer than ``max_gap`` is a stall: its
        last ``max_gap`` seconds are integrated and the rest skipped (added to
        ``skipped_time``). Every state it leaves, after a zero-length advance too, has passed
        the guard: a non-finite or out-of-bounds state is replaced by the limit cycle at the
        last good hip phase (counted in ``recoveries``).

        ``law(t, h)``, if given, is called before each sub-step of ``h`` seconds from ``t``,
        with :attr:`y` and :attr:`half` at the sub-step's start: a rate law that follows the
        state (the sensory feedback's gate and entrainment set :attr:`warp`), so that the
        network's rate never depends on how far one call integrates (a clock's irregular
        ticks).
        """
        t_target = float(t_target)  # a numpy scalar would make every step numpy arithmetic
        gap = t_target - self.t
        steps = 0
        if gap > 0.0:
            if gap > self.max_gap:
                self.skipped_time += gap - self.max_gap
                self.t = t_target - self.max_gap
            steps = self._integrate(t_target, law)
        if self._state_ok():
            self._good = (self.y, self.half)
        else:
            self._recover()
        return steps

    def _integrate(self, t_target, law=None):
        steps = max(1, math.ceil((t_target - self.t) / self.dt - 1e-9))
        h = (t_target - self.t) / steps
        step = self.dynamics.step
        t0 = self.t
        y = self.y
        iv = self._n + self._hip if self.switching else None
        warp = self.warp if self.warp or law is not None else None
        hk = h
        for k in range(steps):
            if self._ramp is not None:
                t_now = t0 + k * h
                if t_now - self._last_update >= self.RAMP_UPDATE or t_now >= self._ramp.end:
                    self.y = y
                    self._follow_ramp(t_now)
                    y = self.y
            if law is not None:
                self.y = y
                law(t0 + k * h, h)
            if warp is not None:  # the network's own time runs at the warp's rate
                hk = h * warp.rate(t0 + (k + 0.5) * h)
            y_new = step(y, hk, self.gait.coefficients[self.half])
            if iv is not None:
                v = y_new[iv]
                if (v > 0.0) if self.half == 0 else (v < 0.0):
                    y_new, self.half = self._through_switch(y, self.half, hk)
            y = y_new
        self.y = y
        self.t = t_target
        if warp is not None:
            warp.expire(t_target)
        return steps

    # -- guard -----------------------------------------------------------------------------

    def bounds(self):
        """
        Return (center, hold, guard) per oscillator, in the network's unit.

        An oscillator's swing is its distance from ``center`` in the phase plane,
        hypot(θ − center, θ̇ / w) with w = m·ω its frequency; center is the mean of its
        offsets and span the largest |θo − center| + |A| over the halves (the widest target
        motion). A kick may leave a swing up to ``hold`` = 1.5·span + the largest declared
        kick's swing (:meth:`set_kick_limits`); the guard replaces a state whose swing exceeds
        ``guard`` = 3·span + twice that, or that is not finite.
        """
        params = self.parameters
        offsets = np.array([p.offset for p in params])
        amps = np.abs(np.array([p.amplitude for p in params]))
        center = offsets.mean(axis=0)
        span = (np.abs(offsets - center) + amps).max(axis=0)
        frequency = self.network.multiple * self.omega
        kick = self._kick_limits[0] + self._kick_limits[1] / frequency
        return (center.tolist(), (1.5 * span + kick).tolist(),
                (3.0 * span + 2.0 * kick).tolist())

    def swings(self):
        """Return each oscillator's swing now (see :meth:`bounds`), in the network's unit."""
        return [self._swing(self.y, i) for i in range(self._n)]

    def _update_bounds(self):
        self._bounds = self.bounds()
        self._frequency = (self.network.multiple * self.omega).tolist()

    def _swing(self, y, i):
        return math.hypot(y[i] - self._bounds[0][i], y[self._n + i] / self._frequency[i])

    def _state_ok(self):
        # NaN fails every comparison, so 'not (swing <= limit)' also catches non-finite values
        guard = self._bounds[2]
        y = self.y
        for i in range(self._n):
            if not self._swing(y, i) <= guard[i]:
                return False
        return True

    def _recover(self):
        """Replace a bad state by the limit cycle at the hip phase of the last good one."""
        self.recoveries += 1
        self.warp.clear()
        self.y, self.half = self._good
        theta, dtheta = self.limit_cycle_state(self.phase)
        self.set_state(theta, dtheta)


def target_solution(network, omega, hip_amplitude, phases):
    """
    Return (θ, θ̇) of the wanted motion (eqs 17-19) at hip phases φ9, shape (len, n) each.

    θh = θho + Ah cos(mh φ9 + αh) with the amplitude and offset of the half that φ9 is in
    (:func:`half_of` the hip's cosine motion: the first for 0 ≤ φ9 < π and at the hip's
    maximum; Table 2), the hip amplitude set to ``hip_amplitude`` (in the network's unit,
    ignored without a hip) and θ̇ at ω = ``omega`` [rad/s]. This is the limit cycle the
    pattern generator is tuned for.
    """
    phases = np.atleast_1d(np.asarray(phases, float))
    hip = network.hip
    switching = network.halves == 2 and hip is not None
    if switching:  # half_of(cos φ, −sin φ), vectorised
        velocity, displacement = -np.sin(phases), np.cos(phases)
        half = np.where((velocity < 0.0) | ((velocity == 0.0) & (displacement > 0.0)), 0, 1)
    else:
        half = np.zeros(phases.shape, int)
    rows = np.array([network.amplitudes(h, hip_amplitude if hip is not None else None)
                     for h in range(network.halves)])
    m = network.multiple
    arg = phases[:, None] * m + network.phase
    amplitude = rows[half]
    theta = network.offset[half] + amplitude * np.cos(arg)
    dtheta = -m * omega * amplitude * np.sin(arg)
    return theta, dtheta


def _secant(lo, hi, v_lo, v_hi):
    """Return the regula falsi point in [lo, hi] of v_lo, v_hi (the midpoint if it has none)."""
    denominator = v_lo - v_hi
    u = lo + (hi - lo) * v_lo / denominator if denominator != 0.0 else math.nan
    return u if lo <= u <= hi else 0.5 * (lo + hi)  # NaN fails the test too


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
    switching = gen.switching
    t0, t1 = t_span
    t_eval = np.asarray(t_eval if t_eval is not None else [t1], float)
    out_t, out_y = [], []
    y = np.asarray(y0, float)
    while t0 < t1:
        coefficients = gen.coefficients[half]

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
