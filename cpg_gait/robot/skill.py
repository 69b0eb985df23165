"""
The gait as a walking skill: walk and stand, speed commands, gait phase, touchdown feedback.

:class:`GaitSkill` composes a :class:`~cpg_gait.core.pattern_generator.PatternGenerator` with the
walk/stand blend (:mod:`cpg_gait.robot.posture`), the speed policy (:mod:`cpg_gait.robot.speed`)
and phase resetting (:mod:`cpg_gait.core.phase_reset`); the node and ``cpg_sim simulate`` drive the
same object, so a replay is what the node does. It has the generator's running interface
(``t``, ``advance_to``, ``y``, ``perturb``, ``set_target``, ``resolve``), with ``y`` the
*output* — the gait blended with the posture — so :func:`cpg_gait.core.simulation.simulate` runs it
as it runs a generator.

Walking needs both a walk request (:meth:`walk`) and, once speed commands are in use, a speed
above zero that is not stale (:meth:`command_speed`, :meth:`speed_timeout`).
"""

from collections import OrderedDict
import math

from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import unit_factor
from cpg_gait.core.phase_reset import PhaseReset
from cpg_gait.robot.posture import blend_duration
from cpg_gait.robot.posture import stand_posture
from cpg_gait.robot.posture import WalkStand
from cpg_gait.robot.slew import SlewGuard
from cpg_gait.robot.speed import SpeedPolicy
import numpy as np


#: Speed-command gaits whose check and resolve are kept (see GaitSkill._checked_gait).
GAIT_CACHE_SIZE = 64


class SpeedRefused(ValueError):
    """A speed command that is not used (non-finite, negative, or refused by the core)."""


class GaitSkill:
    """
    A pattern generator with walk/stand, speed commands and touchdown phase resetting.

    Parameters
    ----------
    generator: the :class:`~cpg_gait.core.pattern_generator.PatternGenerator` (running).
    walking: start walking (True) or standing.
    speed_policy: a :class:`~cpg_gait.robot.speed.SpeedPolicy` (default: the paper's legs).
    phase_reset: a :class:`~cpg_gait.core.phase_reset.PhaseReset` (default: gain 0, off).
    gait_check: optional ``check(generator, omega, hip_amplitude_rad)`` raising ConfigError
        for a gait the robot cannot do (e.g. ``RobotMap.check_gait``, its joint limits); a
        speed command whose gait it refuses is refused.
    feedback: optional :class:`~cpg_gait.robot.feedback.SensoryFeedback`: sets the
        generator's rate before each advance, takes the touchdowns first (a touchdown that
        ends no swing resets nothing) and corrects the joint references (:meth:`map`).

    """

    def __init__(self, generator, walking=True, speed_policy=None, phase_reset=None,
                 gait_check=None, feedback=None):
        self.gen = generator
        self.network = generator.network
        self.unit = generator.unit
        stand = stand_posture(self.network)
        center, _, guard = generator.bounds()
        for name, value, c, w in zip(self.network.names, stand, center, guard):
            if not abs(value - c) <= w:
                raise ConfigError(f'stand angle of {name} ({value:g} {self.unit}) is outside '
                                  f'the bounds {c - w:g} .. {c + w:g} {self.unit}')
        self.posture = WalkStand(stand, walking)
        self.speed_policy = speed_policy or SpeedPolicy()
        self.phase_reset = phase_reset or PhaseReset()
        self.gait_check = gait_check
        self.feedback = feedback
        if feedback is not None:
            feedback.start(generator.phase)
        self.requested = bool(walking)
        self.speed_stands = False  # the last speed command was 0, or speed commands timed out
        self.speed_command = None  # the last speed used [m/s]
        self._gaits = OrderedDict()  # (ω, A_h [rad], dt) -> checked Gait or ConfigError
        self._slew = None  # (robot, SlewGuard) of the commands (joint_commands)
        self._corrections = None  # (robot, shifts, tilt, tilt rate) of the last tick's map

    # -- the generator's running interface ---------------------------------------------------

    @property
    def t(self):
        """Return the time [s] of the generator."""
        return self.gen.t

    def advance_to(self, t):
        """
        Integrate the generator to ``t`` [s] (its rate set by the feedback); return steps.

        Walking, the feedback's rate laws (gate, entrainment) are taken at every step of the
        generator, not once for the whole advance, so that how the ticks cut the time changes
        nothing: on a simulated clock over DDS they come 1-31 ms apart, and a gate held over a
        tick closed late in the swing's phase (docs/feedback.md, when the laws are taken).
        """
        gen = self.gen
        if self.feedback is not None and t > gen.t:
            if self.walking and not self.in_transition:
                return gen.advance_to(t, self._rate_law)
            self.feedback.idle(gen)   # standing or blending: no gate (no touchdowns), no pull
        return gen.advance_to(t)

    def _rate_law(self, t, h):
        self.feedback.update(t, self.gen, h)

    @property
    def y(self):
        """Return the output state (positions then velocities, network unit) as a tuple."""
        positions, velocities = self.output()
        return tuple(positions) + tuple(velocities)

    def perturb(self, *args, **kwargs):
        """Perturb the generator (see ``PatternGenerator.perturb``)."""
        self.gen.perturb(*args, **kwargs)

    def set_target(self, *args, **kwargs):
        """Retarget the generator (see ``PatternGenerator.set_target``)."""
        self.gen.set_target(*args, **kwargs)

    def resolve(self, *args, **kwargs):
        """Resolve a target with the generator (see ``PatternGenerator.resolve``)."""
        return self.gen.resolve(*args, **kwargs)

    # -- output ----------------------------------------------------------------------------

    def output(self):
        """
        Return (positions, velocities) to publish now, network unit, as lists.

        The velocities are the state's times the rate its own time runs at (a held network
        has none): the derivative of the positions published.
        """
        gen = self.gen
        y = gen.y
        n = self.network.size
        rate = gen.warp.rate(gen.t) if gen.warp else 1.0
        velocities = list(y[n:]) if rate == 1.0 else [rate * v for v in y[n:]]
        return self.posture.output(gen.t, list(y[:n]), velocities)

    def joint_references(self, robot, theta, dtheta):
        """
        Return the robot's (positions, velocities, saturated) of this tick's output in rad.

        ``robot.map_lists`` with the feedback's corrections, placement measured against the
        commanded speed (none: against standing still, the bare speed term). The feedback's
        laws take this tick (a swing's lift-off offset, the engagement): a trajectory's
        future points use :meth:`planned_references`.
        """
        shift, tilt, tilt_rate = self._tick_corrections(robot, theta, dtheta)
        self._corrections = (robot, shift, tilt, tilt_rate)
        return robot.map_lists(theta, dtheta, shift, tilt, tilt_rate)

    def planned_references(self, robot, theta, dtheta):
        """
        Return (positions, velocities, saturated) of a future point of the output, in rad.

        The map with the feedback's corrections of the last tick (:meth:`joint_references`),
        held over the plan: a trajectory's points. The feedback's laws are left as they are,
        so that a point of the future never takes what belongs to a tick (a swing's lift-off
        offset from the point's positions).
        """
        if self._corrections is None or self._corrections[0] is not robot:
            return robot.map_lists(theta, dtheta)
        return robot.map_lists(theta, dtheta, *self._corrections[1:])

    def _tick_corrections(self, robot, theta, dtheta):
        """Return this tick's (shifts or None, tilt, tilt rate) from the feedback's laws."""
        feedback = self.feedback
        if feedback is None:
            return None, 0.0, 0.0
        t = self.gen.t
        if not feedback.gains.active:   # the last shifts fade out (the gains were set to 0)
            return feedback.disengage(t), 0.0, 0.0
        if not self.walking or self.in_transition:   # standing too needs gravity's frame
            feedback.stand_still()
            tilt, tilt_rate = feedback.tilt(t)
            return feedback.disengage(t), tilt, tilt_rate
        reference = self.speed_command if self.speed_command is not None else 0.0
        # the plain map only at a swing's first tick (the lift-off blend's reference), not
        # in every tick
        shift, tilt, tilt_rate = feedback.shifts(
            t, reference, lambda: robot.map_lists(theta, dtheta)[0], held=reference > 0.0)
        return feedback.engage(t, shift), tilt, tilt_rate

    def joint_commands(self, robot, theta, dtheta):
        """
        Return this tick's (positions, velocities, saturated) for the robot, in rad.

        :meth:`joint_references` held to the velocity contract between commands
        (:class:`~cpg_gait.robot.slew.SlewGuard`, on the generator's time): what the node
        publishes on ``joint_commands`` and the in-process walker receives. ``saturated``
        names the joints the map saturated and those the guard held. Call it once per
        command; a trajectory's future points use :meth:`planned_references`.
        """
        position, velocity, saturated = self.joint_references(robot, theta, dtheta)
        if self._slew is None or self._slew[0] is not robot:
            self._slew = (robot, SlewGuard(robot.joint_names, robot.velocity_limit))
        held = self._slew[1].apply(self.gen.t, position, velocity)
        if held:
            saturated = saturated + tuple(n for n in held if n not in saturated)
        return position, velocity, saturated

    def output_in(self, unit):
        """Return (positions, velocities) to publish now, converted to ``unit``."""
        positions, velocities = self.output()
        factor = unit_factor(self.unit, unit)
        return [p * factor for p in positions], [v * factor for v in velocities]

    def predict(self, offsets, unit=None):
        """
        Return (θ, θ̇) of the output's future at ``t + offsets[k]``, shape (k, n) each.

        The generator's own future (``PatternGenerator.predict``) blended as the output will
        be: the posture while standing, the blend while stopping or starting. Angles come in
        ``unit`` (default the network's).
        """
        theta, dtheta = self.gen.predict(offsets, unit=unit)
        return self.blend_future(theta, dtheta, self.gen.t, offsets, unit)

    def blend_future(self, theta, dtheta, t0, offsets, unit=None):
        """
        Blend the generator's future (θ, θ̇ at ``t0 + offsets``) as the output will be.

        The second half of :meth:`predict`, apart so that the generator's look-ahead (the
        costly half) can run on a copy of it, away from the lock that the ticks take.
        """
        posture = self.posture
        if not posture.in_transition and posture.weight == 1.0:
            return theta, dtheta
        factor = 1.0 if unit is None else unit_factor(self.unit, unit)
        stand = np.asarray(posture.stand) * factor
        for k, offset in enumerate(offsets):
            s, rate = posture.weight_at(t0 + offset)
            away = theta[k] - stand
            theta[k], dtheta[k] = stand + s * away, s * dtheta[k] + rate * away
        return theta, dtheta

    @property
    def phase(self):
        """Return the gait phase φ9 ∈ [0, 2π) [rad]: the hip oscillator's own phase."""
        return self.gen.phase

    @property
    def walking(self):
        """Return True when the output is (or is blending into) the gait."""
        return self.posture.walking

    @property
    def in_transition(self):
        """Return True while the output blends between the gait and the posture."""
        return self.posture.in_transition

    # -- walk and stand --------------------------------------------------------------------

    def walk(self, walking):
        """Request walking (True) or standing (False); return what happened in words."""
        self.requested = bool(walking)
        words = self._apply()
        if self.requested and self.speed_stands:
            return words + ' (walk requested: standing until a speed > 0 is commanded)'
        return words

    def _apply(self):
        walking = self.requested and not self.speed_stands
        duration = blend_duration(self.gen.transition_time, self.gen.omega)
        feedback = self.feedback
        if walking and not self.walking and not self.in_transition and feedback is not None \
                and feedback.gains.hold:
            # A walk that follows its body starts as one: at a lift-off. Hidden behind the
            # standing posture, the restart moves no joint; the first step no longer depends
            # on how long the robot stood.
            self.gen.reset('limit-cycle', phase=feedback.walk_start_phase())
            feedback.start(self.gen.phase)
        return self.posture.set_walking(walking, self.gen.t, duration)

    # -- speed -----------------------------------------------------------------------------

    def command_speed(self, v):
        """
        Walk at ``v`` [m/s] (0 stands); return (v_used, words).

        ``v_used`` differs from ``v`` when ``v`` was clamped to the reachable range. Raises
        :class:`SpeedRefused` (and changes nothing) for a non-finite or negative speed or a
        gait the generator refuses.
        """
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SpeedRefused(f'speed must be a finite number, got {v!r}')
        if v < 0:
            raise SpeedRefused(f'speed must be >= 0 m/s (the gait walks forward only), '
                               f'got {v!r}')
        if v == 0:
            self.speed_stands = True
            self.speed_command = 0.0
            return 0.0, self._apply()
        omega, hip_amplitude, used = self.speed_policy.split(float(v))
        target = self.gen.target
        if omega is None:   # held by foot placement: the gait stays
            omega, amplitude = target.omega, target.hip_amplitude
            hip_amplitude = amplitude * unit_factor(self.unit, 'rad')
        amplitude = hip_amplitude * unit_factor('rad', self.unit)
        if not (math.isclose(omega, target.omega, rel_tol=1e-9)
                and math.isclose(amplitude, target.hip_amplitude, rel_tol=1e-9)):
            gait = self._checked_gait(omega, hip_amplitude, amplitude)
            if isinstance(gait, ConfigError):
                raise SpeedRefused(f'speed {v!r} m/s: {gait}')
            self.gen.retarget(gait)
        self.speed_stands = False
        self.speed_command = used
        return used, self._apply()

    def _checked_gait(self, omega, hip_amplitude, amplitude):
        """
        Return the resolved Gait of (ω, A_h) that the gait check passed, or its ConfigError.

        The check and the resolve cost about 4 ms on the walker map; a cmd_vel that
        alternates between a few speeds pays them once per speed (the last
        ``GAIT_CACHE_SIZE`` gaits, refusals included, are kept).
        """
        key = (omega, hip_amplitude, self.gen.dt)
        cache = self._gaits
        if key in cache:
            cache.move_to_end(key)
            return cache[key]
        try:
            if self.gait_check is not None:
                self.gait_check(self.gen, omega, hip_amplitude)
            result = self.gen.resolve(omega=omega, hip_amplitude=amplitude)
        except ConfigError as err:
            result = err
        cache[key] = result
        if len(cache) > GAIT_CACHE_SIZE:
            cache.popitem(last=False)
        return result

    def speed_timeout(self):
        """Stand because speed commands stopped; return what happened in words."""
        self.speed_stands = True
        return self._apply()

    def speed_commands_off(self):
        """Stop using speed commands: walking follows the walk request alone."""
        self.speed_stands = False
        self.speed_command = None
        return self._apply()

    # -- touchdowns ------------------------------------------------------------------------

    def contact(self, leg, loaded, t=None):
        """Feed a leg's contact state; return the phase shift of a used touchdown or None."""
        act = self.walking and not self.in_transition
        edge = self.phase_reset.edge(leg, loaded)
        feedback = self.feedback
        if feedback is not None:
            feedback.contact(self.gen.t if t is None else t)
        if act and loaded and feedback is not None and feedback.gains.hold \
                and leg == feedback.swing:
            # a held swing ends while its foot is on the ground, not only at the edge: a foot
            # that landed before the swing's earliest touchdown ends it once that is reached
            return self.touchdown(leg, t)
        if not (edge and act):
            return None
        return self.touchdown(leg, t)

    def touchdown(self, leg, t=None):
        """Apply a touchdown of ``leg`` ('leg_a', 'leg_b') while walking; shift or None."""
        if not self.walking or self.in_transition:
            return None
        feedback = self.feedback
        if feedback is not None and not feedback.touchdown(leg, self.gen.phase) \
                and feedback.gains.hold:
            return None   # held gaits end a swing at its own leg's touchdown only
        return self.phase_reset.touchdown(self.gen, leg, t)
