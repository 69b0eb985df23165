"""
Validation of what reaches the node from outside: parameters and perturbation messages.

Pure functions without any ROS import, so they can be unit tested and fuzzed. The node's
ports (:mod:`cpg_gait.ros.parameters`, :mod:`cpg_gait.ros.perturbation_port`) build the
parameter descriptors from :data:`PARAMETERS` and call :func:`check_parameter` and
:func:`parse_perturbation`; each raises :class:`InputError`
whose message is the reason in words, ready for a ``SetParametersResult`` or a log line.

Units at this boundary are those of REP 103: angles in rad, angular velocities in rad/s,
frequencies in rad/s, rates in Hz, times in s. The network itself is integrated in its own
unit (degrees for the paper's preset); converting is the node's job, not this module's.
"""

from dataclasses import dataclass
import math
import numbers

#: Number of oscillators (and joint names) of the hip-knee network: θ3, θ9, θ12.
JOINT_COUNT = 3
#: Longest joint name [characters]: names are published in every message and logged.
MAX_NAME_LENGTH = 128
#: Longest string parameter [characters] (a file path: Linux's PATH_MAX).
MAX_STRING_LENGTH = 4096
#: Largest serialized perturbation message [bytes] that is deserialised at all. A JointState
#: of 3 names of MAX_NAME_LENGTH characters, 3 positions, velocities and efforts and a frame_id
#: of 1000 characters serializes to 1524 bytes; anything larger cannot be a valid kick and is
#: refused from its length, before it costs a deserialisation (a 100 000-name message did).
MAX_PERTURBATION_BYTES = 4096
#: Characters of a refused value quoted in a reason (the rest is cut: reasons are logged).
QUOTE_LENGTH = 60


class InputError(ValueError):
    """A parameter value or a message that is refused, with the reason in words."""


@dataclass(frozen=True)
class ParameterSpec:
    """
    What one node parameter is: type, default, unit, allowed range and description.

    Attributes
    ----------
    name : str
        Parameter name.
    kind : str
        ``'double'``, ``'integer'``, ``'bool'``, ``'string'`` or ``'string_array'``.
    default : object
        Default value (a float for ``'double'``, an int for ``'integer'``, a list for
        ``'string_array'``).
    unit : str
        Unit of the value ('' when it has none).
    description : str
        One sentence for the ``ParameterDescriptor``.
    low, high : float or None
        Inclusive bounds of a ``'double'`` or an ``'integer'``.
    positive : bool
        The value must be > 0 (reported as 'zero' or 'negative' before the range).
    read_only : bool
        Can only be given at start-up (``-p`` or ``--params-file``).

    """

    name: str
    kind: str
    default: object
    unit: str
    description: str
    low: float = None
    high: float = None
    positive: bool = False
    read_only: bool = False


#: Every parameter of ``cpg_node``, in declaration order.
PARAMETERS = (
    ParameterSpec(
        'omega', 'double', 1.0, 'rad/s',
        'Hip angular frequency omega [rad/s]; the knees run at 2 omega. The hip period is '
        'about 2 pi / omega s. A change ramps over transition_time. The range is where the '
        'limit cycle is calibrated to its targets (cpg_gait.core.calibration).',
        low=0.5, high=20.0, positive=True),
    ParameterSpec(
        'hip_amplitude', 'double', 0.8727, 'rad',
        'Hip amplitude A_h [rad]: the peak of theta9, the angle between the thighs '
        '(0.8727 rad = 50 deg), 7 to 80 deg. A change ramps over transition_time.',
        low=math.radians(7.0), high=math.radians(80.0), positive=True),
    ParameterSpec(
        'publish_rate', 'double', 100.0, 'Hz',
        'Rate [Hz] of joint_references messages; a change takes effect at once.',
        low=1.0, high=2000.0, positive=True),
    ParameterSpec(
        'joint_names', 'string_array', ['knee_a', 'hip', 'knee_b'], '',
        'JointState names, exactly 3 unique non-empty strings, in the order theta3 (knee of '
        'leg A), theta9 (angle between the thighs), theta12 (knee of leg B).'),
    ParameterSpec(
        'network_file', 'string', '', '',
        "Oscillator network YAML file; '' = the package's config/hip_knee.yaml. Its numbers "
        'are integrated in their own unit (degrees), converted to rad at the ROS boundary.',
        read_only=True),
    ParameterSpec(
        'integration_step', 'double', 1e-3, 's',
        'Largest fixed integration step [s] of the pattern generator.',
        low=1e-4, high=1e-2, positive=True, read_only=True),
    ParameterSpec(
        'transition_time', 'double', 1.0, 's',
        'Duration [s] of the smooth ramp of a change of omega or hip_amplitude (0 = at once).',
        low=0.0, high=10.0),
    ParameterSpec(
        'perturbation_enabled', 'bool', True, '',
        'Apply messages received on the perturbation topic (false: refuse them).'),
    ParameterSpec(
        'max_perturbation_position', 'double', 0.35, 'rad',
        'Largest |position| [rad] of a perturbation message; a message with a larger value '
        'is refused whole, not clamped.',
        low=0.0, high=1.0),
    ParameterSpec(
        'max_perturbation_velocity', 'double', 2.0, 'rad/s',
        'Largest |velocity| [rad/s] of a perturbation message; a message with a larger value '
        'is refused whole, not clamped.',
        low=0.0, high=10.0),
    ParameterSpec(
        'robot_file', 'string', '', '',
        "Robot map YAML: the robot's joints from the oscillators, with their limits; a bare "
        "name (no '/', no .yaml) is the package's config/robots/<name>.yaml. '' = no map, "
        'joint_references only; with a map, joint_commands too.',
        read_only=True),
    ParameterSpec(
        'forward_commands_topic', 'string', '', '',
        'Topic of std_msgs/Float64MultiArray joint positions in the map order, e.g. '
        "/<forward_command_controller>/commands; '' = off. Needs robot_file.",
        read_only=True),
    ParameterSpec(
        'trajectory_topic', 'string', '', '',
        'Topic of trajectory_msgs/JointTrajectory look-aheads of the gait, e.g. '
        "/<joint_trajectory_controller>/joint_trajectory; '' = off. Needs robot_file.",
        read_only=True),
    ParameterSpec(
        'trajectory_points', 'integer', 10, '',
        'Points per JointTrajectory, time_from_start evenly from 0 to trajectory_horizon.',
        low=2, high=1000, read_only=True),
    ParameterSpec(
        'trajectory_horizon', 'double', 0.1, 's',
        'Time [s] of the last JointTrajectory point after the stamp; the gait is integrated '
        'this far ahead for each message (about 7 us of CPU per ms of horizon).',
        low=0.001, high=2.0, positive=True, read_only=True),
    ParameterSpec(
        'trajectory_rate', 'double', 50.0, 'Hz',
        'Rate [Hz] of JointTrajectory messages, each sent in a publish tick (so at most '
        'publish_rate).',
        low=0.1, high=2000.0, positive=True, read_only=True),
    ParameterSpec(
        'start_walking', 'bool', True, '',
        'Walk from the start (false: publish the standing posture until ~/walk true).',
        read_only=True),
    ParameterSpec(
        'cmd_vel_enabled', 'bool', False, '',
        'Take the walking speed from cmd_vel (geometry_msgs/Twist linear.x [m/s]); false: '
        'omega and hip_amplitude set the gait.'),
    ParameterSpec(
        'cmd_vel_timeout', 'double', 0.5, 's',
        'With cmd_vel_enabled, stand when no cmd_vel arrived for this long [s].',
        low=0.01, high=60.0, positive=True),
    ParameterSpec(
        'walk_ratio', 'double', 1.43, '1',
        'Dimensionless walk ratio (L/l)/(c sqrt(l/g)) of the speed policy: step length L per '
        'cadence c at leg length l (human 1.43: 0.0065 m per step/min at l = 0.9 m).',
        low=0.2, high=5.0, positive=True),
    ParameterSpec(
        'placement_speed_max', 'double', 0.0, 'm/s',
        'Speed held by foot placement: > 0 keeps omega and hip_amplitude when cmd_vel '
        "commands a speed, which becomes v_ref of the feedback's placement terms (clamped to "
        'this [m/s]); 0 = the speed policy sets omega and hip_amplitude (walk_ratio).',
        low=0.0, high=5.0),
    ParameterSpec(
        'phase_reset_gain', 'double', 0.0, '1',
        'Fraction of the phase error a touchdown (touchdown/leg_a, touchdown/leg_b) corrects '
        '(0 = no phase resetting, 1 = all of it).',
        low=0.0, high=1.0),
    ParameterSpec(
        'max_phase_reset', 'double', 1.0, 'rad',
        'Largest phase shift [rad] of one touchdown.',
        low=0.01, high=3.14159),
    ParameterSpec(
        'phase_reset_spread', 'double', 1.0, '1',
        "Shortest spread of a touchdown's phase shift, as a share of half a hip cycle: 1 = "
        'over the whole half cycle; less = as fast as the joints may (1.45x their walking '
        'speed), never over more than half a cycle.',
        low=0.05, high=1.0),
    # The sensory feedback (cpg_gait.robot.feedback: each law in its module text and in
    # docs/feedback.md); each term is off at 0, its inputs subscribed whenever a map is loaded.
    ParameterSpec(
        'feedback_entrainment', 'double', 0.0, 'rad/s',
        'Entrainment gain K_e [rad/s] (joint_states): the hip oscillator runs faster or slower '
        'by K_e/omega sin(measured hip phase - its own); 0 = off.',
        low=0.0, high=10.0),
    ParameterSpec(
        'feedback_hold', 'double', 0.0, 'rad',
        'Touchdown gate width w_h [rad of hip phase] (touchdown/*): a swing slows over w_h '
        'before its end and holds until its foot lands; 0 = off (free-running timing).',
        low=0.0, high=1.5),
    ParameterSpec(
        'feedback_gravity', 'double', 0.0, '1',
        'Gravity frame k_g (imu): the hips get + k_g x torso pitch, so that the thighs keep '
        'their angle to the vertical; 0 = off (hips relative to the torso), 1 = fully.',
        low=0.0, high=1.0),
    ParameterSpec(
        'feedback_placement_offset', 'double', 0.0, 'rad/m',
        'Foot placement gain c_d [rad/m] (joint_states, imu): the swing thigh moves by c_d '
        "times the hip's horizontal distance ahead of the stance ankle; 0 = off.",
        low=-3.0, high=3.0),
    ParameterSpec(
        'feedback_placement_speed', 'double', 0.0, 'rad/(m/s)',
        'Foot placement gain c_v [rad/(m/s)] (odom): the swing thigh moves by c_v (v - v_ref), '
        "v the measured forward speed, v_ref cmd_vel's (0 without one); 0 = off.",
        low=-2.0, high=2.0),
    ParameterSpec(
        'feedback_speed_integral', 'double', 0.0, 'rad/m',
        'Speed-holding gain k_i [rad/m] (odom): while cmd_vel commands a speed, the swing '
        'thigh moves by b, db/dt = k_i (v - v_ref), |b| <= 0.12 rad; 0 = off.',
        low=0.0, high=2.0),
    ParameterSpec(
        'feedback_liftoff_blend', 'double', 0.0, '1',
        'Lift-off blend (joint_states, imu): a new swing thigh starts from its measured '
        'angle and joins the reference over this fraction of the swing; 0 = off.',
        low=0.0, high=1.0),
    ParameterSpec(
        'feedback_placement_fade', 'double', 0.5, '1',
        'Fraction of a swing over which the placement shift fades in.',
        low=0.01, high=1.0, positive=True),
    ParameterSpec(
        'feedback_earliest_touchdown', 'double', 0.4, '1',
        "With feedback_hold: fraction of a swing before which its foot's contact does not "
        'end it (a scuff at lift-off).',
        low=0.0, high=0.95),
    ParameterSpec(
        'feedback_timeout', 'double', 0.1, 's',
        'An input (joint_states, imu, odom) older than this [s] switches its terms off, with '
        'a WARN and a diagnostics WARN.',
        low=0.001, high=10.0, positive=True),
)

#: The feedback parameters: ``FeedbackGains`` field by parameter name (the node builds the
#: gains from them).
FEEDBACK_PARAMETERS = {spec.name: spec.name[len('feedback_'):] for spec in PARAMETERS
                       if spec.name.startswith('feedback_')}

#: The specs by name.
SPECS = {spec.name: spec for spec in PARAMETERS}

_KIND_WORDS = {
    'double': 'a floating-point number',
    'integer': 'an integer',
    'bool': 'a boolean',
    'string': 'a string',
    'string_array': 'an array of strings',
}


def quoted(value, limit=QUOTE_LENGTH):
    """
    Return ``repr(value)``, cut to about ``limit`` characters with the full length said.

    Refused values are quoted in reasons that go to the log and back to the caller: a 1 MB
    string must not come back whole.
    """
    text = repr(value)
    if len(text) <= limit:
        return text
    size = f'{len(value)} characters' if isinstance(value, str) else f'{len(text)} characters'
    return f'{text[:limit]}... ({size})'


def _type_name(value):
    return 'bool' if isinstance(value, bool) else type(value).__name__


def _is_real(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _describe_non_finite(value):
    if math.isnan(value):
        return 'NaN'
    return '+inf' if value > 0 else '-inf'


def check_double(name, value, low, high, positive=False, unit=''):
    """
    Raise InputError unless ``value`` is a finite float in ``[low, high]``.

    An int is refused (as ROS does for a double parameter: write ``2.0``, not ``2``).
    ``positive`` reports zero and negative values as such before the range.
    """
    suffix = f' {unit}' if unit else ''
    if not isinstance(value, float):
        if _is_real(value):
            raise InputError(f'{name} must be a floating-point number (write {value}.0), '
                             f'got the {_type_name(value)} {quoted(value)}')
        raise InputError(f'{name} must be a floating-point number, got the '
                         f'{_type_name(value)} {quoted(value)}')
    if not math.isfinite(value):
        raise InputError(f'{name} must be a finite number, got {_describe_non_finite(value)}')
    if positive and value == 0.0:
        raise InputError(f'{name} must be > 0{suffix}, got zero')
    if positive and value < 0.0:
        raise InputError(f'{name} must be > 0{suffix}, got the negative value {value!r}')
    if not low <= value <= high:
        raise InputError(f'{name} = {value!r}{suffix} is out of range '
                         f'[{low!r}, {high!r}]{suffix}')


def check_integer(name, value, low, high):
    """Raise InputError unless ``value`` is an int (not a bool, not a float) in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f'{name} must be an integer, got the {_type_name(value)} {value!r}')
    if not low <= value <= high:
        raise InputError(f'{name} = {value!r} is out of range [{low!r}, {high!r}]')


def check_joint_names(value, name='joint_names'):
    """
    Raise InputError unless ``value`` is exactly 3 unique, non-empty, printable names.

    Each name has at most :data:`MAX_NAME_LENGTH` characters, all printable
    (``str.isprintable``: no control characters, no zero-width or other invisible
    format characters such as U+200B), and is not blank.
    """
    if value is None:
        raise InputError(f'{name} must be an array of {JOINT_COUNT} strings, got no value '
                         '(an empty array has no type in ROS)')
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise InputError(f'{name} must be an array of {JOINT_COUNT} strings, got the '
                         f'{_type_name(value)} {quoted(value)}')
    if len(value) != JOINT_COUNT:
        raise InputError(f'{name} must hold exactly {JOINT_COUNT} names (theta3, theta9, '
                         f'theta12), got {len(value)}: {quoted(list(value))}')
    for item in value:
        if not isinstance(item, str):
            raise InputError(f'{name} must hold strings, got the {_type_name(item)} '
                             f'{quoted(item)}')
        if len(item) > MAX_NAME_LENGTH:
            raise InputError(f'{name} must hold names of at most {MAX_NAME_LENGTH} '
                             f'characters, got {quoted(item)}')
        if not item.strip():
            raise InputError(f'{name} must not hold an empty name, got {quoted(list(value))}')
        if not item.isprintable():
            bad = next(c for c in item if not c.isprintable())
            raise InputError(f'{name} must hold printable names, got {quoted(item)} with '
                             f'U+{ord(bad):04X}')
    if len(set(value)) != len(value):
        raise InputError(f'{name} must be unique, got the duplicates {quoted(list(value))}')


def check_parameter(name, value):
    """
    Raise InputError (with the reason) unless ``value`` is acceptable for parameter ``name``.

    These are the checks that are not the core's: type, NaN and infinities, zero, sign,
    range and the shape of ``joint_names``. Whether a (omega, hip_amplitude) target gives a
    limit cycle is the core's question (``PatternGenerator.resolve``).
    """
    spec = SPECS.get(name)
    if spec is None:
        raise InputError(f'unknown parameter {quoted(name)}')
    if spec.kind == 'double':
        check_double(name, value, spec.low, spec.high, spec.positive, spec.unit)
    elif spec.kind == 'integer':
        check_integer(name, value, spec.low, spec.high)
    elif spec.kind == 'string_array':
        check_joint_names(value, name)
    elif spec.kind == 'bool':
        if not isinstance(value, bool):
            raise InputError(f'{name} must be a boolean, got the {_type_name(value)} '
                             f'{quoted(value)}')
    elif spec.kind == 'string':
        if not isinstance(value, str):
            raise InputError(f'{name} must be a string, got the {_type_name(value)} '
                             f'{quoted(value)}')
        if len(value) > MAX_STRING_LENGTH or '\0' in value:
            raise InputError(f'{name} must be at most {MAX_STRING_LENGTH} characters without '
                             f'NUL, got {quoted(value)}')
    else:  # pragma: no cover - a spec table error
        raise InputError(f'{name}: unknown kind {spec.kind!r}')


def _values(label, values, count):
    """Return ``values`` as a list of floats, ``count`` zeros when empty."""
    try:
        values = list(values)
    except TypeError:
        raise InputError(f'{label} must be an array of numbers, got {values!r}') from None
    if not values:
        return [0.0] * count
    if len(values) != count:
        raise InputError(f'{label} has {len(values)} values for {count} names '
                         '(give one per name, or none)')
    floats = []
    for value in values:
        if not _is_real(value):
            raise InputError(f'{label} must hold numbers, got the {_type_name(value)} '
                             f'{quoted(value)}')
        try:
            floats.append(float(value))
        except OverflowError:
            raise InputError(f'{label} holds a number too large for a float') from None
    return floats


def check_perturbation_size(size):
    """
    Raise InputError if a serialized perturbation message of ``size`` bytes is too large.

    Checked on the raw bytes, before deserialising (see :data:`MAX_PERTURBATION_BYTES`).
    """
    if size > MAX_PERTURBATION_BYTES:
        raise InputError(f'the message has {size} bytes, more than the '
                         f'{MAX_PERTURBATION_BYTES} of any valid kick (not deserialised)')


def parse_perturbation(names, positions, velocities, joint_names, max_position,
                       max_velocity):
    """
    Turn the fields of a perturbation ``JointState`` into kicks, or refuse the message whole.

    Parameters
    ----------
    names : sequence of str
        The message's ``name``: joints to kick, each at most once, each in ``joint_names``.
    positions : sequence of float
        The message's ``position`` [rad]: one per name, or empty for zeros.
    velocities : sequence of float
        The message's ``velocity`` [rad/s]: one per name, or empty for zeros.
    joint_names : sequence of str
        The node's joint names in network order (θ3, θ9, θ12).
    max_position : float
        Largest accepted |position| [rad].
    max_velocity : float
        Largest accepted |velocity| [rad/s].

    Returns
    -------
    list of (int, float, float)
        ``(index, delta_theta, delta_theta_dot)`` per name, ``index`` into ``joint_names``
        (the network order), Δθ in rad and Δθ̇ in rad/s, all finite and within the limits.
        Empty for a message without names.

    Raises
    ------
    InputError
        For a non-finite number, a length that does not match ``name``, a duplicate or unknown
        joint name, more than 3 names, or a value beyond the limits; nothing is clamped.

    """
    try:
        names = list(names)
    except TypeError:
        raise InputError(f'name must be an array of strings, got {quoted(names)}') from None
    joint_names = list(joint_names)
    if len(names) > len(joint_names):
        raise InputError(f'{len(names)} names for {len(joint_names)} joints '
                         f'{joint_names!r}')
    for name in names:
        if not isinstance(name, str):
            raise InputError(f'name must hold strings, got the {_type_name(name)} '
                             f'{quoted(name)}')
    seen = set()
    for name in names:
        if name in seen:
            raise InputError(f'joint {quoted(name)} is named twice')
        seen.add(name)
        if name not in joint_names:
            raise InputError(f'unknown joint {quoted(name)} (joints are {joint_names!r})')
    positions = _values('position', positions, len(names))
    velocities = _values('velocity', velocities, len(names))
    kicks = []
    for name, delta_theta, delta_theta_dot in zip(names, positions, velocities):
        for label, value, limit, unit in (('position', delta_theta, max_position, 'rad'),
                                          ('velocity', delta_theta_dot, max_velocity, 'rad/s')):
            if not math.isfinite(value):
                raise InputError(f'{label} of {quoted(name)} is {_describe_non_finite(value)}')
            if not abs(value) <= limit:
                raise InputError(f'{label} of {quoted(name)} is {value!r} {unit}, beyond the '
                                 f'limit of {limit!r} {unit} (refused, not clamped)')
        kicks.append((joint_names.index(name), delta_theta, delta_theta_dot))
    return kicks
