"""
Sensory feedback into the pattern generator: its timing and the step's placement follow the body.

The node (:mod:`cpg_gait.ros.feedback_port`) and the in-process walker
(:func:`cpg_gait.walker.body.run_walk`) feed the same :class:`SensoryFeedback` with the same
signals; nothing here imports ROS or MuJoCo. Each law is a term with a gain, off at 0:

**Touchdown gate** (``feedback_hold`` = w_h [rad], contacts). The swing leg's progress is
ψ = wrap(φ9 − lag − φ0) with φ0 = 0 while leg A swings and π while leg B does (their
touchdowns belong at φ9 = π + lag and lag). The network's time runs at ``gate`` × its rate
(:mod:`cpg_gait.core.phase_warp`), with the gate's target g((π − ψ)/w_h), g(x) = x(2 − x) on
[0, 1]: the motion slows smoothly and holds at the end of the swing, θ9 at its extreme, until the
swing foot touches down. The touchdown swaps the legs' roles; the gate then opens at
most 1/``HOLD_RELEASE`` per second (never a jump), and the touchdown's phase reset (spread,
:mod:`cpg_gait.core.phase_reset`) moves the phase to where that touchdown belongs. A hold longer
than one hip period is released with a warning (a foot that never lands must not freeze the
gait).

**Entrainment** (``feedback_entrainment`` = K_e [rad/s], ``joint_states``). The measured hip
angle θ9ᵐ comes from the two hip joints (their θ9 coefficients c: θ9ᵐ = (q₁ − q₂)/(c₁ − c₂),
in which the torso's pitch cancels), its phase φᵐ = atan2(−θ̇9ᵐ/ω, θ9ᵐ) with A_h's scale
removed, and the network's rate gets the excess K_e/ω · sin(φᵐ − φ9): the oscillators follow the
body's measured motion continuously, not only at touchdowns (a Kuramoto coupling to the body).

**Gravity** (``feedback_gravity`` = k_g ∈ [0, 1], ``imu``). The map's hip angles are taken as
thigh angles from the vertical: every hip reference gets + k_g · pitch, so that the thighs keep
their angle to gravity when the torso pitches (a torso pitched forward by p needs its hips
flexed by p more). The map's foot rule still sees the thighs' world angles.

**Placement** (``feedback_placement_offset`` = c_d [rad/m], ``feedback_placement_speed`` =
c_v [rad/(m/s)]; ``odom``, ``joint_states``, ``imu``). The swing thigh's target moves forward
by b(ψ) · (c_d · d + c_v · (v − v_ref)), with v the measured forward speed, v_ref the commanded
one (cmd_vel, or the gait's predicted speed), d the hip's horizontal distance ahead of the
stance ankle (from the stance leg's measured hip and knee, the pitch and the leg lengths) and b
a smoothstep over the first ``placement_fade`` of the swing (a swing starts where the last one
ended). The foot rule follows the moved thigh.

**Speed hold** (``feedback_speed_integral`` = k_i [rad/m]; ``odom``). While a speed is
commanded (cmd_vel), the placement's move gains b, db/dt = k_i · (v − v_ref), |b| ≤
``SPEED_HOLD_LIMIT``: the integral of the speed error, which the placement's proportional
term alone leaves (the body's speed answers a constant shift weakly and noisily, the mean of
many steps does). Without a command b fades with ``SPEED_HOLD_FADE``; standing, it is 0.

**Lift-off blend** (``liftoff_blend`` = fraction λ of a swing, ``joint_states``, ``imu``). A
new swing thigh starts where it is: at the swing's first tick the offset between its measured
world angle and the map's is taken, and shifts the reference by that offset × (1 −
smoothstep(ψ/(λπ))), gone by λ of the swing.

**Hand-over** (with the lift-off blend). The legs swap roles at a touchdown, and neither hip's
reference jumps there: the old swing hip's shift fades out over ``HANDOVER_S`` (a stance hip),
and the stance hip's reference joins its measured angle over ``PRE_LATCH`` of the other leg's
swing, so that its lift-off offset is what it already publishes. A client that holds the
torso through the stance hip (SIMBICON's τ_stance = τ_torso − τ_swing, the walker's) does not
track a loaded stance hip's reference, but it does track it in double support: the walk
feels the fade (the walker's hips moved at up to 49 rad/s without these, 8.6 with them,
docs/feedback.md).

**Engagement.** The shifts fade in over ``ENGAGE_S`` when the walk's own laws begin (the first
tick after the blend into a walk) and the last ones fade out over it when they end (a stand, all
gains set to 0): a smoothstep, so that what the laws have taken by then, e.g. the lift-off
blend's offset of the first swing, moves no joint in one tick.

An input older than ``feedback_timeout`` switches its terms off (the gate opens, the excess is
0, that term's shifts drop in the tick); a non-finite or out-of-range sample is refused and
never used.
"""

from dataclasses import dataclass
import math

from cpg_gait.core.network import unit_factor
from cpg_gait.robot.inputs import FEEDBACK_PARAMETERS, SPECS

TWO_PI = 2.0 * math.pi
#: Time constant [s] of the gate's opening after a touchdown.
HOLD_RELEASE = 0.03
#: Largest accepted magnitudes of the inputs (beyond: refused).
LIMITS = {'angle': math.pi, 'rate': 100.0, 'speed': 20.0}
#: Largest |b| [rad] of the speed hold: beyond it a backward placement tips the body over.
SPEED_HOLD_LIMIT = 0.12
#: Time constant [s] of the speed hold's fade once no speed is commanded.
SPEED_HOLD_FADE = 1.0
#: Longest time step [s] the speed hold integrates (a gap or a clock jump adds nothing).
SPEED_HOLD_STEP = 0.1
#: Time [s] over which the old swing hip's shift fades out after a touchdown (a smoothstep:
#: the walker's 17 deg at most 1.5 × 17° / 0.06 s = 7.4 rad/s). Longer fades cost the free
#: walker its push into the new stance (0.2 s: two falls in six starts), bench/tune_free.md.
HANDOVER_S = 0.06
#: Span of the swing's progress [fraction of π] over which the stance hip's reference joins
#: its measured angle (done before the earliest touchdown the walker's map allows, 0.44).
PRE_LATCH = (0.05, 0.4)
#: Time [s] over which the shifts fade in when the walk's laws begin and out when they end (a
#: smoothstep: the first swing's lift-off offset, 0.17 rad on the free walker over the DDS link,
#: was published in one 10 ms tick, 17 rad/s against the map's 10; over 0.2 s it adds 1.3).
ENGAGE_S = 0.2
#: Hip phase [rad] past a lift-off at which a walk from standing starts.
WALK_START = 0.1
#: Leg that swings in each half of the hip cycle, and the phase its swing starts at.
SWING_START = {'leg_a': 0.0, 'leg_b': math.pi}
OTHER = {'leg_a': 'leg_b', 'leg_b': 'leg_a'}

#: The terms (FeedbackGains fields, each off at 0) and the inputs each needs.
INPUT_TERMS = {'joints': ('entrainment', 'placement_offset', 'liftoff_blend'),
               'imu': ('gravity', 'placement_offset', 'liftoff_blend'),
               'odom': ('placement_speed', 'speed_integral'), 'contacts': ('hold',)}
TERMS = ('entrainment', 'hold', 'gravity', 'placement_offset', 'placement_speed',
         'speed_integral', 'liftoff_blend')

#: Each gain's default: its node parameter's (cpg_gait.robot.inputs.FEEDBACK_PARAMETERS).
_DEFAULT = {field: SPECS[name].default for name, field in FEEDBACK_PARAMETERS.items()}


class FeedbackRefused(ValueError):
    """A sensor sample that is not used, with the reason in words."""


@dataclass(frozen=True)
class FeedbackGains:
    """
    The gains of the feedback terms (0: off); see the module's text for each law.

    Each field is the node's parameter ``feedback_<field>``, whose spec (default, unit,
    range) is in :data:`cpg_gait.robot.inputs.PARAMETERS`.
    """

    entrainment: float = _DEFAULT['entrainment']                # K_e [rad/s]
    hold: float = _DEFAULT['hold']                              # w_h [rad]
    gravity: float = _DEFAULT['gravity']                        # k_g [1]
    placement_offset: float = _DEFAULT['placement_offset']      # c_d [rad/m]
    placement_speed: float = _DEFAULT['placement_speed']        # c_v [rad/(m/s)]
    speed_integral: float = _DEFAULT['speed_integral']          # k_i [rad/m]
    liftoff_blend: float = _DEFAULT['liftoff_blend']            # λ [1]
    placement_fade: float = _DEFAULT['placement_fade']          # fraction of a swing
    earliest_touchdown: float = _DEFAULT['earliest_touchdown']  # fraction of a swing
    timeout: float = _DEFAULT['timeout']                        # [s]

    @classmethod
    def from_parameters(cls, values):
        """Return the gains of the node's ``feedback_*`` parameters (a name: value mapping)."""
        return cls(**{field: float(values[name]) for name, field in FEEDBACK_PARAMETERS.items()
                      if name in values})

    @property
    def active(self):
        """Return True when at least one term is on."""
        return any(getattr(self, term) for term in TERMS)


def _finite(value, what, limit):
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise FeedbackRefused(f'{what} must be a finite number, got {value!r}')
    if abs(value) > limit:
        raise FeedbackRefused(f'{what} {value:.6g} is beyond ±{limit:g}')
    return float(value)


def smoothstep(x):
    """Return 3x² − 2x³ on [0, 1], 0 below, 1 above."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def swing_progress(phase, swing, lag):
    """Return ψ [rad] of the ``swing`` leg at hip phase φ9: 0 at lift-off, π at touchdown."""
    return (phase - lag - SWING_START[swing] + 0.9 * math.pi) % TWO_PI - 0.9 * math.pi


def hold_target(progress, width):
    """Return the gate's target in [0, 1]: 1 in the swing, closing over ``width`` before π."""
    x = (math.pi - progress) / width
    if x >= 1.0:
        return 1.0
    return 0.0 if x <= 0.0 else x * (2.0 - x)


def measured_phase(theta9, dtheta9, omega):
    """Return φ9 of a measured hip angle and rate (θ9 = A cos φ9, θ̇9 = −Aω sin φ9)."""
    return math.atan2(-dtheta9 / omega, theta9) % TWO_PI


def entrainment_excess(gain, omega, measured, phase):
    """Return the rate excess K_e/ω · sin(φᵐ − φ9) (dimensionless)."""
    return gain / omega * math.sin(measured - phase)


def stance_offset(thigh_world, knee, thigh_length, shank_length):
    """Return d [m]: the hip's horizontal distance ahead of the stance ankle."""
    return (thigh_length * math.sin(thigh_world)
            + shank_length * math.sin(thigh_world + knee))


class SensoryFeedback:
    """
    The feedback terms for one pattern generator and one robot map.

    Parameters
    ----------
    robot: the :class:`~cpg_gait.robot.robot_map.RobotMap` (its hips: the two joints with θ9
        coefficients of opposite sign; its knees: the joints of the same legs with θ3 or θ12;
        its leg lengths; its touchdown lag).
    gains: a :class:`FeedbackGains`.

    Feed samples with :meth:`joints`, :meth:`imu`, :meth:`odom` and :meth:`touchdown`;
    :meth:`update` sets the generator's rate, at each of its steps (the skill passes it to
    :meth:`~cpg_gait.core.pattern_generator.PatternGenerator.advance_to` as its rate law);
    :meth:`shifts`, once per tick, returns the joint reference corrections for
    :meth:`~cpg_gait.robot.robot_map.RobotMap.map_lists`.

    """

    def __init__(self, robot, gains=None):
        self.robot = robot
        self.gains = gains or FeedbackGains()
        self.lag = robot.touchdown_lag
        self._hips = self._hip_pair(robot)
        self._knees = self._knee_of(robot)
        self.swing = 'leg_a'
        self.gate = 1.0
        self.held_since = None
        self.released = 0        # holds released by the timeout
        self.refused = 0
        self._joints = None      # (t, {name: (position, velocity)})
        self._imu = None         # (t, pitch, pitch rate)
        self._odom = None        # (t, forward speed)
        self._contacts = None    # (t,) of the last contact state of either leg
        self.progress = 0.0
        self.measured = None     # φᵐ of the last update, or None
        self.excess = 0.0
        self._latch = None       # the lift-off blend's offset [rad], None before it is taken
        self._swing_shift = None   # (joint, shift [rad]) of the swing hip at the last tick
        self._handover = None      # [joint, shift, start time or None] fading out
        self.speed_hold = 0.0    # b [rad] of the speed hold
        self._held_at = None     # time [s] of its last update
        self._engaged = 0.0      # the engagement's ramp u ∈ [0, 1] (weight smoothstep(u))
        self._engaged_at = None  # time [s] of its last step
        self._last_shift = None  # the shifts last engaged, which fade out

    # -- the map's legs ----------------------------------------------------------------------

    @staticmethod
    def _hip_pair(robot):
        """Return {leg: (joint index, θ9 coefficient)} of the two hips, leg B's with c > 0."""
        if 'theta9' not in robot.oscillators:
            return {}
        column = robot.coefficients[:, robot.oscillators.index('theta9')]
        hips = {}
        for j, c in enumerate(column.tolist()):
            if robot.kind[j] == 'oscillators' and c != 0.0:
                leg = 'leg_b' if c > 0 else 'leg_a'
                hips.setdefault(leg, (j, c))
        return hips if len(hips) == 2 else {}

    @staticmethod
    def _knee_of(robot):
        """Return {leg: knee joint index}: the joints driven by θ3 (leg A) and θ12 (leg B)."""
        knees = {}
        for leg, name in (('leg_a', 'theta3'), ('leg_b', 'theta12')):
            if name in robot.oscillators:
                column = robot.coefficients[:, robot.oscillators.index(name)]
                driven = [j for j, c in enumerate(column.tolist()) if c != 0.0]
                if driven:
                    knees[leg] = driven[0]
        return knees

    # -- inputs --------------------------------------------------------------------------------

    def joints(self, t, names, positions, velocities):
        """Take the measured names, positions [rad] and velocities [rad/s]; refuse bad ones."""
        if not (len(names) == len(positions) == len(velocities)):
            raise FeedbackRefused('joint_states needs as many positions and velocities as '
                                  f'names, got {len(names)}/{len(positions)}/{len(velocities)}')
        wanted = set(self.robot.joint_names)
        sample = {}
        for name, p, v in zip(names, positions, velocities):
            if name in wanted:
                sample[name] = (_finite(p, f'{name} position', LIMITS['angle'] * 2),
                                _finite(v, f'{name} velocity', LIMITS['rate']))
        missing = [self.robot.joint_names[j] for j, _ in self._hips.values()
                   if self.robot.joint_names[j] not in sample]
        if missing:
            raise FeedbackRefused(f'joint_states lacks the hips {missing}')
        self._joints = (float(t), sample)

    def imu(self, t, pitch, pitch_rate):
        """Take the torso's pitch [rad, + forward] and pitch rate [rad/s]; refuse bad ones."""
        self._imu = (float(t), _finite(pitch, 'pitch', LIMITS['angle']),
                     _finite(pitch_rate, 'pitch rate', LIMITS['rate']))

    def odom(self, t, speed):
        """Take the measured forward speed [m/s]; refuse a bad one."""
        self._odom = (float(t), _finite(speed, 'forward speed', LIMITS['speed']))

    def contact(self, t):
        """Take the time of a contact state (either leg's): the gate needs them fresh."""
        self._contacts = (float(t),)

    def sample_time(self, kind):
        """Return the time [s] of the last ``kind`` sample (as in :meth:`fresh`), or None."""
        sample = {'joints': self._joints, 'imu': self._imu, 'odom': self._odom,
                  'contacts': self._contacts}[kind]
        return None if sample is None else sample[0]

    def fresh(self, kind, t):
        """Return True when the last ``kind`` sample (joints, imu, odom, contacts) is fresh."""
        sample = {'joints': self._joints, 'imu': self._imu, 'odom': self._odom,
                  'contacts': self._contacts}[kind]
        return sample is not None and abs(t - sample[0]) <= self.gains.timeout

    def stale(self, t):
        """Return the inputs that an active term needs and that are missing or stale."""
        return [kind for kind, terms in INPUT_TERMS.items()
                if any(getattr(self.gains, term) for term in terms) and not self.fresh(kind, t)]

    # -- contacts ------------------------------------------------------------------------------

    def touchdown(self, leg, phase):
        """
        Take a touchdown of ``leg`` at hip phase ``phase``; return True when it ends a swing.

        Only the swing leg's touchdown after ``earliest_touchdown`` of its swing counts (a
        scuff at lift-off does not); it swaps the roles and lets the gate open.
        """
        if leg != self.swing:
            return False
        if swing_progress(phase, leg, self.lag) < self.gains.earliest_touchdown * math.pi:
            return False
        self.swing = OTHER[leg]
        # the new swing's progress now, not the old one's until the next update
        self.progress = swing_progress(phase, self.swing, self.lag)
        self.held_since = None
        self._latch = None
        if self._swing_shift is not None:
            self._handover = [*self._swing_shift, None]
        return True

    def start(self, phase):
        """Set the swing leg from the hip phase (at a start, or when walking resumes)."""
        self.swing = self._swing_of(phase)
        self.gate, self.held_since, self._latch = 1.0, None, None
        self._swing_shift = self._handover = None

    def walk_start_phase(self):
        """Return the hip phase a walk from standing starts at: leg B's lift-off, + WALK_START."""
        return (SWING_START['leg_b'] + self.lag + WALK_START) % TWO_PI

    def _swing_of(self, phase):
        return 'leg_a' if swing_progress(phase, 'leg_a', self.lag) < math.pi else 'leg_b'

    # -- the rate, at each step of the generator ---------------------------------------------

    def idle(self, generator):
        """Leave the generator's rate alone (standing, blending): the swing follows the phase."""
        self.start(generator.phase)
        generator.warp.gate, generator.warp.bias = 1.0, 0.0
        self.excess = 0.0

    def update(self, t, generator, dt):
        """Set the generator's gate and entrainment excess for the next ``dt`` seconds."""
        g = self.gains
        warp = generator.warp
        phase = generator.phase
        self.progress = swing_progress(phase, self.swing, self.lag)
        target = 1.0
        if g.hold and self.fresh('contacts', t):   # no contacts: a gate would only stall
            target = hold_target(self.progress, g.hold)
            if target < 0.5:
                if self.held_since is None:
                    self.held_since = t
                elif t - self.held_since > TWO_PI / generator.omega:
                    target = 1.0   # a foot that never lands: walk on
                    self.released += 1
                    self.start(phase + math.pi)
        # down at once (the target is smooth in phase), up at most 1/HOLD_RELEASE per second
        self.gate = target if target <= self.gate else min(target, self.gate + dt / HOLD_RELEASE)
        warp.gate = self.gate
        self.excess = 0.0
        self.measured = None
        if g.entrainment and self.fresh('joints', t):
            measured = self.measured_hip()
            to_rad = unit_factor(generator.unit, 'rad')
            scale = generator.hip_amplitude * to_rad
            if measured is not None and scale > 0.0:
                hip = generator.network.hip
                center = generator.parameters[generator.half].offset[hip] * to_rad
                self.measured = measured_phase((measured[0] - center) / scale,
                                               measured[1] / scale, generator.omega)
                self.excess = entrainment_excess(g.entrainment, generator.omega,
                                                 self.measured, phase)
        warp.bias = self.excess

    def measured_hip(self):
        """Return the measured (θ9 [rad], θ̇9 [rad/s]) from the two hips, or None."""
        if not self._hips or self._joints is None:
            return None
        sample = self._joints[1]
        (ja, ca), (jb, cb) = self._hips['leg_a'], self._hips['leg_b']
        names = self.robot.joint_names
        qa, va = sample[names[ja]]
        qb, vb = sample[names[jb]]
        return (qb - qa) / (cb - ca), (vb - va) / (cb - ca)

    def stance_distance(self):
        """Return d [m] of the stance leg from measured joints and pitch, or None."""
        stance = OTHER[self.swing]
        if stance not in self._hips or stance not in self._knees or self._joints is None \
                or self._imu is None:
            return None
        names = self.robot.joint_names
        sample = self._joints[1]
        hip = sample[names[self._hips[stance][0]]][0]
        knee = sample[names[self._knees[stance]]][0]
        leg = self.robot.leg_model
        return stance_offset(hip - self._imu[1], knee, leg.femur, leg.tibia)

    def tilt(self, t):
        """Return the gravity term's (tilt [rad], tilt rate [rad/s]) of the hips at ``t``."""
        if self.gains.gravity and self.fresh('imu', t):
            return self.gains.gravity * self._imu[1], self.gains.gravity * self._imu[2]
        return 0.0, 0.0

    def hold_speed(self, t, speed_reference, held):
        """
        Update the speed hold's b [rad] to ``t``; return it.

        ``held``: a speed is commanded, ``speed_reference`` [m/s]; else b fades (see the
        module's text). Standing callers :meth:`stand_still` instead.
        """
        dt = 0.0 if self._held_at is None else min(max(t - self._held_at, 0.0), SPEED_HOLD_STEP)
        self._held_at = t
        if held and self.gains.speed_integral and self.fresh('odom', t):
            error = self._odom[1] - speed_reference
            b = self.speed_hold + self.gains.speed_integral * error * dt
            self.speed_hold = min(max(b, -SPEED_HOLD_LIMIT), SPEED_HOLD_LIMIT)
        elif not held:
            self.speed_hold *= math.exp(-dt / SPEED_HOLD_FADE)
        return self.speed_hold

    def engage(self, t, shift):
        """Return the laws' ``shift`` at time ``t`` weighted by the engagement, which rises."""
        weight = self._engage(t, 1.0)
        self._last_shift = shift
        return shift if weight == 1.0 else [weight * s for s in shift]

    def disengage(self, t):
        """Return the last engaged shifts at ``t`` as the engagement falls (None once gone)."""
        weight = self._engage(t, -1.0)
        if weight == 0.0:
            self._last_shift = None
        if self._last_shift is None:
            return None
        return [weight * s for s in self._last_shift]

    def _engage(self, t, direction):
        """Move the engagement's ramp toward ``direction`` since its last step; its weight."""
        last, self._engaged_at = self._engaged_at, t
        if last is not None and t > last:  # the same tick again, or a clock gone back: held
            u = self._engaged + direction * (t - last) / ENGAGE_S
            self._engaged = min(max(u, 0.0), 1.0)
        return smoothstep(self._engaged)

    def stand_still(self):
        """Forget the speed hold (standing: the next walk starts without it)."""
        self.speed_hold, self._held_at = 0.0, None

    def shifts(self, t, speed_reference, plain, held=False):
        """
        Return (per-joint shifts [rad], tilt [rad], tilt rate [rad/s]) for the map.

        ``speed_reference`` [m/s] is v_ref of the placement term (None: its speed part off);
        ``held``: that speed is commanded (the speed hold integrates);
        ``plain`` returns the map's positions without feedback (the lift-off blend's
        reference), called once a swing.
        The shifts act before the foot rule, the tilt on the hips after it.
        """
        g = self.gains
        shift = [0.0] * self.robot.size
        imu = self.fresh('imu', t)
        tilt, tilt_rate = self.tilt(t)
        hold = self.hold_speed(t, speed_reference, held)
        if self.swing not in self._hips:
            return shift, tilt, tilt_rate
        hip = self._hips[self.swing][0]
        progress = max(self.progress, 0.0)
        if g.placement_offset or g.placement_speed or hold:
            move = hold
            if g.placement_offset and imu and self.fresh('joints', t):
                d = self.stance_distance()
                move += g.placement_offset * d if d is not None else 0.0
            if g.placement_speed and speed_reference is not None and self.fresh('odom', t):
                move += g.placement_speed * (self._odom[1] - speed_reference)
            shift[hip] += smoothstep(progress / (math.pi * g.placement_fade)) * move
        blend = g.liftoff_blend and imu and self.fresh('joints', t)
        positions = None   # the plain map's, at most once a tick
        if blend:
            if self._latch is None:
                positions = plain()
                self._latch = self._world_angle(hip) - positions[hip]
            shift[hip] += self._latch * (1.0 - smoothstep(progress
                                                          / (math.pi * g.liftoff_blend)))
        self._swing_shift = (hip, shift[hip])
        self._hand_over(t, shift, progress, blend, positions, plain)
        return shift, tilt, tilt_rate

    def _world_angle(self, joint):
        """Return the measured angle [rad] of hip ``joint`` from the vertical."""
        return self._joints[1][self.robot.joint_names[joint]][0] - self._imu[1]

    def _hand_over(self, t, shift, progress, blend, positions, plain):
        """Add the stance hip's shift: the old swing's fading out, the pre-latch fading in."""
        stance = self._hips[OTHER[self.swing]][0]
        fading = 0.0
        if self._handover is not None:
            joint, value, start = self._handover
            if start is None:
                start = self._handover[2] = t
            x = (t - start) / HANDOVER_S if HANDOVER_S > 0.0 else math.inf
            if x >= 1.0 or joint != stance:
                self._handover = None
            else:
                fading = value * (1.0 - smoothstep(x))
        weight = 0.0
        if blend:
            low, high = PRE_LATCH
            weight = smoothstep((progress / math.pi - low) / (high - low))
        if weight > 0.0:
            positions = positions or plain()
            target = self._world_angle(stance) - positions[stance]
            shift[stance] += (1.0 - weight) * fading + weight * target
        else:
            shift[stance] += fading
