"""
A robot's joint space as data: how its joints follow from the oscillators, and their limits.

A robot map (``config/robots/<name>.yaml``) turns the network's angles θ3, θ9, θ12 into the
angles of a real robot's joints, which is what its controllers take. Plain numpy and yaml,
no ROS.

API (what the node and the simulation clients use)::

    robot = load_robot_map('walker')               # or a path to a .yaml file
    robot.joint_names                              # tuple, the map's order
    positions, velocities = robot.map(theta, dtheta)   # rad, rad/s in; rad, rad/s out
    positions, velocities, saturated = robot.map_checked(theta, dtheta)  # + which joints
    positions, velocities, saturated = robot.map_lists(theta, dtheta)    # lists, no numpy
    robot.evaluate(theta_samples, dtheta_samples)  # (samples, joints), before saturation
    robot.lower, robot.upper, robot.velocity_limit     # arrays [rad], [rad/s], map order
    robot.leg_model                                # kinematics.LegModel (thigh, shank, foot)
    robot.touchdown_lag                            # rad: its feet land this late (phase reset)
    robot.urdf                                     # Path of its URDF, or None
    robot.first_violation(theta_cycle, dtheta_cycle)   # None or a LimitViolation
    robot.check_gait(generator, omega, hip_amplitude)  # raises LimitError naming the joint

``theta`` and ``dtheta`` are in the network's order (``oscillators``, by default
``('theta3', 'theta9', 'theta12')``), in rad and rad/s: one sample of shape (3,) for the
``map`` methods, (samples, 3) for ``evaluate`` and ``first_violation``. A whole limit cycle
comes from ``PatternGenerator.target_cycle(omega, hip_amplitude, unit='rad')``.

Each joint is one of three kinds:

* **linear**: ``position = Σ c_i θ_i + offset`` over the oscillators it names, and
  ``velocity = Σ c_i θ̇_i`` (the same map). Its limits are a contract: a gait whose limit cycle
  would take it beyond them is refused (:meth:`RobotMap.check_gait`); a transient beyond them
  (after a perturbation) is saturated by :meth:`RobotMap.map`, which reports it.
* **fixed**: a constant angle, velocity 0.
* **foot**: keeps the foot at ``angle`` to the ground, computed from its leg's thigh and knee
  joints (linear or fixed ones, after their own saturation). With ``axes = (s_t, s_k, s_a)``
  the signs of the thigh, knee and ankle joints relative to one common sense of rotation (all
  +1 for dm_control's walker: hip + swings the thigh forward, knee − flexes, ankle + lifts the
  toe), the foot's pitch in the world is ``s_t·thigh + s_k·knee + s_a·ankle`` with the torso
  upright, so ``ankle = s_a·(angle − s_t·thigh − s_k·knee)`` and its velocity follows. The
  map knows no torso pitch: the rule assumes the torso upright. The result is clipped to the
  joint's range **by design** (a level foot may need more than the ankle can do at mid-swing);
  a clipped foot joint rests at its limit with velocity 0. Clipping a foot joint is not a
  violation; exceeding its velocity limit is.

The file (see ``config/robots/walker.yaml``)::

    unit: deg                 # unit of offsets, angles, limits; velocity limits in unit/s
    leg: {thigh: 0.45, shank: 0.50, foot: 0.21}   # metres, for the step length
    touchdown_lag: 19.0       # optional (default 0): hip phase from double support to touchdown
    urdf: ../urdf/walker.urdf # optional: the robot's URDF, relative to this file's directory
    joints:
      - {name: right_hip, oscillators: {theta9: 0.5}, offset: 10.0,
         limits: [-20.0, 100.0], velocity_limit: 573.0}
      - {name: right_ankle, foot: {thigh: right_hip, knee: right_knee, angle: 0.0},
         limits: [-45.0, 45.0], velocity_limit: 573.0}
      - {name: wrist, fixed: 0.0, limits: [-10.0, 10.0], velocity_limit: 100.0}

Every number is converted to rad once, in the loader; every value of a :class:`RobotMap` is
in rad, rad/s and m.
"""

from dataclasses import dataclass
import math
from pathlib import Path

from cpg_gait.core.files import shown
from cpg_gait.core.kinematics import LegModel, MAX_SEGMENT_M, MIN_SEGMENT_M
from cpg_gait.core.network import config_dir
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import parse_yaml
from cpg_gait.core.network import read_bounded
from cpg_gait.core.network import unit_factor
from cpg_gait.core.phase_reset import check_touchdown_lag
from cpg_gait.robot.posture import stand_posture
import numpy as np

#: The hip-knee network's oscillators, in its order (the default a map is checked against).
OSCILLATORS = ('theta3', 'theta9', 'theta12')
#: Largest robot map file [bytes]; a longer file is refused before it is parsed.
MAX_FILE_BYTES = 256 * 1024
#: Most joints a map may have.
MAX_JOINTS = 64
#: Margins of the gait check: the target solution must stay this far [rad] inside each
#: position limit and below (1 - VELOCITY_MARGIN) times each velocity limit. The real limit
#: cycle carries higher harmonics the target solution lacks; on the walker map it was
#: measured to pass the target's extremes by at most 0.2 deg and 1.6 % of the peak velocity
#: for 0.5 <= omega <= 20 rad/s (up to 3.5 deg at omega = 0.1, where saturation takes over).
POSITION_MARGIN = math.radians(0.5)
VELOCITY_MARGIN = 0.02
KINDS = ('oscillators', 'fixed', 'foot')


class LimitError(ConfigError):
    """A gait the robot map refuses: its limit cycle leaves a joint's limits."""


@dataclass(frozen=True)
class LimitViolation:
    """
    The first joint a motion takes beyond its limits.

    Attributes
    ----------
    joint : str
        The joint's name.
    kind : str
        ``'lower'``, ``'upper'`` (position) or ``'velocity'``.
    value : float
        The most extreme value the motion reaches [rad or rad/s].
    limit : float
        The limit [rad or rad/s].
    margin : float
        How far inside the limit the motion had to stay [rad, or a fraction of the velocity
        limit].

    """

    joint: str
    kind: str
    value: float
    limit: float
    margin: float = 0.0

    def __str__(self):
        """Return the violation in words, in rad and degrees."""
        if self.kind == 'velocity':
            text = (f'{self.joint} would reach {self.value:.4g} rad/s '
                    f'({math.degrees(self.value):.1f} deg/s); its velocity limit is '
                    f'{self.limit:.4g} rad/s')
            return text + (f' and the gait must stay {100 * self.margin:g} % below it'
                           if self.margin else '')
        text = (f'{self.joint} would reach {math.degrees(self.value):.2f} deg '
                f'({self.value:.4f} rad); its {self.kind} limit is '
                f'{math.degrees(self.limit):.2f} deg ({self.limit:.4f} rad)')
        return text + (f' and the gait must stay {math.degrees(self.margin):g} deg inside it'
                       if self.margin else '')


class RobotMap:
    """
    The joints of one robot as functions of the oscillators (immutable once built).

    Build one with :func:`load_robot_map` or :func:`robot_map_from_dict`.

    Attributes
    ----------
    name : str
        Where the map came from (file path or name).
    oscillators : tuple of str
        The oscillator names, in the order ``theta`` arrives in.
    joint_names : tuple of str
        The robot's joints, in the map's order (the order of every output array).
    coefficients : numpy.ndarray
        Shape (joints, oscillators): row j is linear joint j's c_i (zero for other kinds).
    offset : numpy.ndarray
        Shape (joints,) [rad]: a linear joint's offset, a fixed joint's angle.
    lower, upper : numpy.ndarray
        Position limits [rad], shape (joints,).
    velocity_limit : numpy.ndarray
        Velocity limits [rad/s], shape (joints,), all > 0.
    kind : tuple of str
        Per joint ``'oscillators'`` (linear), ``'fixed'`` or ``'foot'``.
    leg_model : LegModel
        Thigh, shank and foot lengths [m], for the step length.
    touchdown_lag : float
        Hip phase [rad] by which this robot's feet land after the network's double support
        (leg B's at 0, leg A's at π): where phase resetting expects its touchdowns.
    urdf : pathlib.Path or None
        The robot's URDF (what ``walker_sim`` publishes on ``robot_description``), if the map
        names one.
    parameters : dict
        cpg_node parameters that suit this robot (its network, gait and feedback gains), in
        the node's units: the node's defaults when it loads the map (a ``-p`` wins).

    """

    def __init__(self, name, oscillators, joint_names, kind, coefficients, offset, lower,
                 upper, velocity_limit, foot, leg_model, touchdown_lag=0.0, urdf=None,
                 parameters=None):
        self.name = name
        self.oscillators = tuple(oscillators)
        self.joint_names = tuple(joint_names)
        self.kind = tuple(kind)
        self.coefficients = np.array(coefficients, float)
        self.offset = np.array(offset, float)
        self.lower = np.array(lower, float)
        self.upper = np.array(upper, float)
        self.velocity_limit = np.array(velocity_limit, float)
        self.leg_model = leg_model
        self.touchdown_lag = float(touchdown_lag)
        self.urdf = None if urdf is None else Path(urdf)
        self.parameters = dict(parameters or {})
        # foot joints: index, thigh index, knee index, angle [rad], (s_t, s_k, s_a)
        self._foot = np.array([f[0] for f in foot], int)
        self._foot_thigh = np.array([f[1] for f in foot], int)
        self._foot_knee = np.array([f[2] for f in foot], int)
        self._foot_angle = np.array([f[3] for f in foot], float)
        self._foot_axes = np.array([f[4] for f in foot], float).reshape(-1, 3)
        self._driven = np.array([k != 'foot' for k in self.kind])
        # the same map as plain floats, for map_lists (foot rows first act as fixed at 0)
        self._lists = (self.lower.tolist(), self.upper.tolist(), self.velocity_limit.tolist())
        self._rows = [
            (name, tuple((i, float(c)) for i, c in enumerate(row) if c != 0.0),
             float(offset), low, high, limit)
            for name, row, offset, low, high, limit in zip(
                self.joint_names, self.coefficients, self.offset, *self._lists)]
        self._feet_rows = [(j, t, k, float(a), *map(float, axes))
                           for j, t, k, a, axes in foot]
        self._thighs = sorted({int(f[1]) for f in foot})
        for array in (self.coefficients, self.offset, self.lower, self.upper,
                      self.velocity_limit):
            array.setflags(write=False)

    def __repr__(self):
        """Return the map's name and joints."""
        return f'RobotMap({self.name!r}, joints {list(self.joint_names)})'

    @property
    def size(self):
        """Return the number of joints."""
        return len(self.joint_names)

    def _feet(self, position, velocity):
        """Set the foot joints (in place) from their thighs and knees; clip them."""
        if not self._foot.size:
            return
        s_t, s_k, s_a = self._foot_axes.T
        pos = s_a * (self._foot_angle - s_t * position[..., self._foot_thigh]
                     - s_k * position[..., self._foot_knee])
        vel = -s_a * (s_t * velocity[..., self._foot_thigh]
                      + s_k * velocity[..., self._foot_knee])
        low, high = self.lower[self._foot], self.upper[self._foot]
        clipped = (pos < low) | (pos > high)
        position[..., self._foot] = np.clip(pos, low, high)
        velocity[..., self._foot] = np.where(clipped, 0.0, vel)

    def evaluate(self, theta, dtheta):
        """
        Return (positions, velocities) of every joint before any saturation.

        Linear joints may be beyond their limits here; foot joints are clipped (their rule).
        ``theta`` [rad] and ``dtheta`` [rad/s] have shape (oscillators,) or
        (samples, oscillators); the results (joints,) or (samples, joints).
        """
        theta = np.asarray(theta, float)
        dtheta = np.asarray(dtheta, float)
        position = theta @ self.coefficients.T + self.offset
        velocity = dtheta @ self.coefficients.T
        self._feet(position, velocity)
        return position, velocity

    def map_lists(self, theta, dtheta, shift=None, tilt=0.0, tilt_rate=0.0):
        """
        Return (positions, velocities, saturated) as lists: :meth:`map_checked` without numpy.

        ``theta`` [rad] and ``dtheta`` [rad/s] are sequences of floats in the network's
        order. Plain float arithmetic: at n = 3 numpy's per-call overhead would cost ten
        times more (the node calls this every tick, and for every trajectory point).

        Sensory feedback (:mod:`cpg_gait.robot.feedback`) enters as ``shift``, per joint [rad]
        added to the linear joints before the limits and the foot rule (the feet follow it),
        and ``tilt`` [rad] (its rate ``tilt_rate`` [rad/s]) added to the thighs of the foot
        rules (the hips) after it: the map's thigh angles are then from the vertical, the
        joints' from a torso pitched by ``tilt``. Every position stays within its limits.
        """
        position, velocity, saturated = [], [], []
        for k, (name, terms, offset, low, high, limit) in enumerate(self._rows):
            p, v = offset if shift is None else offset + shift[k], 0.0
            for i, c in terms:
                p += c * theta[i]
                v += c * dtheta[i]
            if not low <= p <= high:  # also NaN: never published beyond a limit
                if terms:
                    saturated.append(name)
                p, v = (low if not p >= low else high), 0.0
            elif not -limit <= v <= limit:
                saturated.append(name)
                v = limit if v > 0 else -limit
            position.append(p)
            velocity.append(v)
        for j, thigh, knee, angle, s_t, s_k, s_a in self._feet_rows:
            p = s_a * (angle - s_t * position[thigh] - s_k * position[knee])
            v = -s_a * (s_t * velocity[thigh] + s_k * velocity[knee])
            low, high, limit = self._lists[0][j], self._lists[1][j], self._lists[2][j]
            if not low <= p <= high:  # clipped by design: at rest at the limit
                p, v = (low if not p >= low else high), 0.0
            elif not -limit <= v <= limit:
                saturated.append(self.joint_names[j])
                v = limit if v > 0 else -limit
            position[j] = p
            velocity[j] = v
        if tilt or tilt_rate:
            for j in self._thighs:
                p, low, high = position[j] + tilt, self._lists[0][j], self._lists[1][j]
                v, limit = velocity[j] + tilt_rate, self._lists[2][j]
                if not low <= p <= high:
                    saturated.append(self.joint_names[j])
                    p, v = (low if not p >= low else high), 0.0
                elif not -limit <= v <= limit:
                    saturated.append(self.joint_names[j])
                    v = limit if v > 0 else -limit
                position[j], velocity[j] = p, v
        return position, velocity, tuple(saturated)

    def map_checked(self, theta, dtheta):
        """
        Return (positions, velocities, saturated): the robot's commands, never beyond limits.

        As :meth:`map`, and ``saturated`` the tuple of the names of the joints that had to be
        saturated (empty on the limit cycle of an accepted gait): a linear joint beyond its
        range is held at the limit with velocity 0, a velocity beyond its limit is clipped.
        Foot joints then follow the saturated thigh and knee. Single samples only.
        """
        position, velocity, saturated = self.map_lists(
            np.asarray(theta, float).tolist(), np.asarray(dtheta, float).tolist())
        return np.array(position), np.array(velocity), saturated

    def map(self, theta, dtheta):  # noqa: A003 - a method, always called as robot.map
        """
        Return (positions [rad], velocities [rad/s]) of the joints in map order.

        ``theta`` [rad] and ``dtheta`` [rad/s] are the oscillators' angles and velocities in
        the network's order (shape (oscillators,)). The result never leaves the joints'
        limits: see :meth:`map_checked`, which also says which joints were saturated.
        """
        position, velocity, _ = self.map_checked(theta, dtheta)
        return position, velocity

    def first_violation(self, theta, dtheta, position_margin=0.0, velocity_margin=0.0):
        """
        Return the first joint (map order) a sampled motion takes beyond its limits, or None.

        ``theta`` [rad] and ``dtheta`` [rad/s] have shape (samples, oscillators), e.g. one
        whole limit cycle (:meth:`~cpg_gait.core.pattern_generator.PatternGenerator.target_cycle`).
        A linear or fixed joint must stay ``position_margin`` [rad] inside its range; every
        joint's speed must stay within ``(1 - velocity_margin)`` times its limit. Positions
        of foot joints are clipped by their rule and never violate; their velocities can.
        """
        position, velocity = self.evaluate(np.atleast_2d(theta), np.atleast_2d(dtheta))
        low, high = position.min(axis=0), position.max(axis=0)
        fastest = np.abs(velocity).max(axis=0)
        margin = np.where(self._driven, position_margin, 0.0)
        for j, name in enumerate(self.joint_names):
            if low[j] < self.lower[j] + margin[j]:
                return LimitViolation(name, 'lower', float(low[j]), float(self.lower[j]),
                                      float(margin[j]))
            if high[j] > self.upper[j] - margin[j]:
                return LimitViolation(name, 'upper', float(high[j]), float(self.upper[j]),
                                      float(margin[j]))
            if fastest[j] > (1.0 - velocity_margin) * self.velocity_limit[j]:
                return LimitViolation(name, 'velocity', float(fastest[j]),
                                      float(self.velocity_limit[j]), float(velocity_margin))
        return None

    def check_gait(self, generator, omega=None, hip_amplitude=None):
        """
        Raise LimitError unless the gait's limit cycle keeps every joint within its limits.

        ``generator`` is the running :class:`~cpg_gait.core.pattern_generator.PatternGenerator`;
        the gait is (``omega`` [rad/s], ``hip_amplitude`` [rad]), None keeping its target.
        The cycle is the generator's target solution (its wanted motion, sampled densely),
        checked with the margins ``POSITION_MARGIN`` and ``VELOCITY_MARGIN`` that cover the
        real limit cycle's higher harmonics.
        """
        theta, dtheta = generator.target_cycle(omega, hip_amplitude, unit='rad')
        violation = self.first_violation(theta, dtheta, POSITION_MARGIN, VELOCITY_MARGIN)
        if violation is not None:
            raise LimitError(f'{violation} (robot map {self.name})')
        network = generator.network
        self.check_posture(stand_posture(network) * unit_factor(network.unit, 'rad'))

    def check_posture(self, theta, what='the standing posture'):
        """
        Raise LimitError unless the posture ``theta`` [rad, network order] is within limits.

        The walk/stand blend ends there: a posture beyond a joint's range would be published
        saturated for as long as the robot stands (a foot joint is clipped by its rule, and
        never refused). Every joint between it and the gait's cycle is a blend of the two, so
        a gait that passes :meth:`first_violation` and a posture that passes this one keep
        every position of the blend within limits.
        """
        theta = np.atleast_2d(np.asarray(theta, float))
        violation = self.first_violation(theta, np.zeros_like(theta))
        if violation is not None:
            raise LimitError(f'{what}: {violation} (robot map {self.name})')


# -- loading -----------------------------------------------------------------------------------

def _number(value, what):
    """Return ``value`` as a finite float, or raise ConfigError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{what} must be a number, got {shown(value)}')
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f'{what} must be finite, got {shown(value)}')
    return value


def _pair(value, what):
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f'{what} must be a list [lower, upper], got {shown(value)}')
    low, high = (_number(v, what) for v in value)
    if not low < high:
        raise ConfigError(f'{what} must have lower < upper, got {shown(value)}')
    return low, high


def robot_map_from_dict(data, oscillators=OSCILLATORS, name='<dict>', base=None):
    """
    Build a :class:`RobotMap` from the parsed YAML mapping (see the module docstring).

    ``oscillators`` are the network's oscillator names in its order; a joint naming any other
    oscillator is refused. A relative ``urdf`` is taken relative to ``base`` (the map file's
    directory; default the working directory). Raises ConfigError naming the bad value.
    """
    if not isinstance(data, dict):
        raise ConfigError('a robot map must be a mapping')
    unknown = set(data) - {'unit', 'leg', 'joints', 'description', 'touchdown_lag', 'urdf',
                           'parameters'}
    if unknown:
        raise ConfigError(f'unknown key(s) {sorted(map(str, unknown))} (expected unit, leg, '
                          'joints, description, touchdown_lag, urdf, parameters)')
    parameters = _parameters(data.get('parameters', {}), base)
    urdf = data.get('urdf')
    if urdf is not None:
        if not isinstance(urdf, str) or not urdf.strip():
            raise ConfigError(f'urdf must be a file path, got {urdf!r}')
        urdf = Path(base or '.') / urdf
    if 'unit' not in data:
        raise ConfigError("a robot map needs 'unit' (deg or rad) for its angles")
    if not isinstance(data['unit'], str):
        raise ConfigError(f"unit must be 'deg' or 'rad', got {shown(data['unit'])}")
    if not isinstance(data.get('description', ''), str):
        raise ConfigError(f"description must be text, got {shown(data['description'])}")
    factor = unit_factor(data['unit'], 'rad')
    leg_model = _leg_model(data.get('leg'))
    try:  # the one check, PhaseReset's, in its unit
        lag = check_touchdown_lag(
            _number(data.get('touchdown_lag', 0.0), 'touchdown_lag') * factor)
    except ValueError as err:
        raise ConfigError(f'touchdown_lag {shown(data["touchdown_lag"])} {data["unit"]}: {err}') \
            from None
    joints = data.get('joints')
    names = _joint_names(joints)
    kind, coefficients, offset, lower, upper, velocity_limit, foot = [], [], [], [], [], [], []
    for j, joint in enumerate(joints):
        joint_kind, low, high, vmax = _joint_header(joint, names[j])
        row, value = np.zeros(len(oscillators)), 0.0
        if joint_kind == 'oscillators':
            row, value = _oscillators_joint(joint, names[j], oscillators)
        elif joint_kind == 'fixed':
            value = _fixed_joint(joint, names[j], low, high)
        else:
            foot.append((j, *_foot_rule(joint, names[j], joints, names, factor)))
        kind.append(joint_kind)
        coefficients.append(row)
        offset.append(value * factor)
        lower.append(low * factor)
        upper.append(high * factor)
        velocity_limit.append(vmax * factor)
    return RobotMap(name, oscillators, names, kind, coefficients, offset, lower, upper,
                    velocity_limit, foot, leg_model, lag, urdf, parameters)


#: Node parameters a robot map cannot set: the map itself, and what only the deployment knows.
NOT_MAP_PARAMETERS = ('robot_file', 'forward_commands_topic', 'trajectory_topic',
                      'joint_names')


def _parameters(block, base):
    """
    Return the map's ``parameters``: cpg_node parameters that suit its robot, checked.

    Each is a node parameter (:data:`cpg_gait.robot.inputs.PARAMETERS`) in its own unit, checked
    as a ``-p`` would be (an integer is taken for a double); ``network_file`` is relative to
    the map's directory. The node takes them as defaults: a ``-p`` given explicitly wins.
    """
    from cpg_gait.robot.inputs import check_parameter, InputError, SPECS
    if not isinstance(block, dict):
        raise ConfigError(f'parameters must map cpg_node parameter names to values, got '
                          f'{shown(block)}')
    values = {}
    for name, value in block.items():
        if name not in SPECS or name in NOT_MAP_PARAMETERS:
            raise ConfigError(f'parameters: {shown(name)} is not a cpg_node parameter a '
                              'robot map sets')
        if SPECS[name].kind == 'double' and isinstance(value, int) \
                and not isinstance(value, bool):
            value = float(value)
        try:
            check_parameter(name, value)
        except InputError as err:
            raise ConfigError(f'parameters: {err}') from None
        if name == 'network_file' and value:
            value = str((Path(base or '.') / value).resolve())
        values[name] = value
    return values


def _leg_model(leg):
    """Return the LegModel of the map's ``leg`` mapping (thigh, shank, optional foot [m])."""
    if not isinstance(leg, dict) or not {'thigh', 'shank'} <= set(leg):
        raise ConfigError("a robot map needs 'leg' with 'thigh' and 'shank' lengths [m]")
    extra = set(leg) - {'thigh', 'shank', 'foot'}
    if extra:
        raise ConfigError(f'unknown key(s) in leg: {sorted(map(str, extra))} (expected thigh, '
                          'shank, foot)')
    lengths = {k: _number(v, f'leg.{k}') for k, v in leg.items()}
    for k, v in lengths.items():
        low = 0.0 if k == 'foot' else MIN_SEGMENT_M
        if not low <= v <= MAX_SEGMENT_M or (k != 'foot' and v <= 0):
            raise ConfigError(f'leg.{k} must be within [{low:g}, {MAX_SEGMENT_M:g}] m, '
                              f'got {shown(v)}')
    try:
        return LegModel(femur=lengths['thigh'], tibia=lengths['shank'],
                        foot=lengths.get('foot', 0.0))
    except ValueError as err:
        raise ConfigError(f'leg: {err}') from None


def _joint_names(joints):
    """Return the joints' names, checking the list, each entry's form and uniqueness."""
    if not isinstance(joints, list) or not joints:
        raise ConfigError("a robot map needs a non-empty list 'joints'")
    if len(joints) > MAX_JOINTS:
        raise ConfigError(f'{len(joints)} joints: at most {MAX_JOINTS}')
    names = []
    for k, joint in enumerate(joints):
        if not isinstance(joint, dict):
            raise ConfigError(f'joint #{k} must be a mapping, got {shown(joint)}')
        joint_name = joint.get('name')
        if not isinstance(joint_name, str) or not joint_name.strip():
            raise ConfigError(f'joint #{k} needs a non-empty string name, got {shown(joint_name)}')
        if joint_name in names:
            raise ConfigError(f'joint {shown(joint_name)} is named twice')
        names.append(joint_name)
    return names


def _joint_header(joint, name):
    """Return (kind, lower, upper, velocity limit) of a joint, in the map's unit."""
    allowed = {'name', 'limits', 'velocity_limit', 'offset', *KINDS}
    if set(joint) - allowed:
        raise ConfigError(f'joint {shown(name)}: unknown key(s) '
                          f'{sorted(map(str, set(joint) - allowed))}')
    kinds = [k for k in KINDS if k in joint]
    if len(kinds) != 1:
        raise ConfigError(f'joint {shown(name)} needs exactly one of {list(KINDS)}, got '
                          f'{kinds or "none"}')
    if 'limits' not in joint or 'velocity_limit' not in joint:
        raise ConfigError(f'joint {shown(name)} needs limits [lower, upper] and velocity_limit')
    low, high = _pair(joint['limits'], f'joint {shown(name)} limits')
    vmax = _number(joint['velocity_limit'], f'joint {shown(name)} velocity_limit')
    if vmax <= 0:
        raise ConfigError(f'joint {shown(name)} velocity_limit must be > 0, got {shown(vmax)}')
    if 'offset' in joint and kinds[0] != 'oscillators':
        raise ConfigError(f'joint {shown(name)}: offset belongs to an oscillators joint')
    return kinds[0], low, high, vmax


def _oscillators_joint(joint, name, oscillators):
    """Return (coefficient row, offset) of a joint that follows the oscillators linearly."""
    terms = joint['oscillators']
    if not isinstance(terms, dict) or not terms:
        raise ConfigError(f'joint {shown(name)} oscillators must map oscillator names to '
                          f'coefficients, got {shown(terms)}')
    row = np.zeros(len(oscillators))
    for osc, c in terms.items():
        if osc not in oscillators:
            raise ConfigError(f'joint {shown(name)}: unknown oscillator {shown(osc)} (the '
                              f'network has {list(oscillators)})')
        row[oscillators.index(osc)] = _number(c, f'joint {shown(name)} coefficient of {osc}')
    return row, _number(joint.get('offset', 0.0), f'joint {shown(name)} offset')


def _fixed_joint(joint, name, low, high):
    """Return the angle of a fixed joint, which must lie within its limits."""
    value = _number(joint['fixed'], f'joint {shown(name)} fixed')
    if not low <= value <= high:
        raise ConfigError(f'joint {shown(name)}: fixed angle {shown(value)} is outside its '
                          f'limits {[low, high]!r}')
    return value


def _foot_rule(joint, name, joints, names, factor):
    """Return (thigh index, knee index, angle [rad], axes) of a foot-keeping joint."""
    rule = joint['foot']
    keys = {'thigh', 'knee', 'angle', 'axes'}
    if not isinstance(rule, dict) or not {'thigh', 'knee'} <= set(rule) or set(rule) - keys:
        raise ConfigError(f'joint {shown(name)} foot must be a mapping with thigh, knee '
                          f'and optional angle, axes; got {shown(rule)}')
    refs = []
    for role in ('thigh', 'knee'):
        ref = rule[role]
        if ref not in names:
            raise ConfigError(f'joint {shown(name)}: foot {role} {shown(ref)} is not a joint '
                              f'of this map')
        if 'foot' in joints[names.index(ref)]:
            raise ConfigError(f'joint {shown(name)}: foot {role} {shown(ref)} must be an '
                              'oscillators or fixed joint, not another foot')
        refs.append(names.index(ref))
    angle = _number(rule.get('angle', 0.0), f'joint {shown(name)} foot angle') * factor
    axes = rule.get('axes', [1, 1, 1])
    if not isinstance(axes, list) or len(axes) != 3 or any(
            a not in (1, -1) or isinstance(a, bool) for a in axes):
        raise ConfigError(f'joint {shown(name)} foot axes must be three signs (1 or -1) '
                          f'for thigh, knee, ankle; got {shown(axes)}')
    return refs[0], refs[1], angle, tuple(float(a) for a in axes)


def robot_map_path(name_or_path):
    """
    Return the file of a robot map.

    A bare name (no ``/``, not ending in ``.yaml``) is the package's
    ``config/robots/<name>.yaml``; anything else is a path.
    """
    if not isinstance(name_or_path, (str, Path)) or not str(name_or_path).strip():
        raise ConfigError(f'a robot map is a name or a path, got {shown(name_or_path)}')
    text = str(name_or_path)
    if '/' not in text and not text.endswith('.yaml'):
        return config_dir() / 'robots' / f'{text}.yaml'
    return Path(text)


def available_robot_maps():
    """Return the names of the package's robot maps (``config/robots/*.yaml``)."""
    return sorted(p.stem for p in (config_dir() / 'robots').glob('*.yaml'))


def load_robot_map(name_or_path, oscillators=OSCILLATORS):
    """
    Read a robot map: a bare name (``'walker'``) or a path to a YAML file.

    ``oscillators`` are the network's oscillator names in order. Raises ConfigError naming
    the file and the bad value (unreadable, larger than ``MAX_FILE_BYTES``, not YAML,
    unknown oscillators or joints, non-finite numbers, inconsistent limits).
    """
    path = robot_map_path(name_or_path)
    bare = str(name_or_path) != str(path)
    try:
        text = read_bounded(path, MAX_FILE_BYTES, 'robot map')
    except ConfigError:
        if bare and not path.exists():
            raise ConfigError(f'no robot map {shown(str(name_or_path))} in {path.parent} '
                              f'(available: {available_robot_maps()})') from None
        raise
    data = parse_yaml(text, 'robot map', path)
    try:
        return robot_map_from_dict(data, tuple(oscillators), name=str(path), base=path.parent)
    except ConfigError as err:
        raise ConfigError(f'robot map {str(path)!r}: {err}') from None
