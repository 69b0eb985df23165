"""
The perturbation input of ``cpg_node``: kicks to the oscillators, applied or refused whole.

A ``sensor_msgs/msg/JointState`` on ``perturbation`` names joints and adds ``position`` [rad]
to their oscillator angles and ``velocity`` [rad/s] to their angular velocities. The checks
are :func:`cpg_gait.robot.inputs.parse_perturbation` (and the serialized size, before the
message is deserialised); the kick itself is the core's
(:meth:`~cpg_gait.core.pattern_generator.PatternGenerator.perturb`).

The service ``~/perturb`` takes the same kick and says what became of it. No installed
interface package has a service whose request is a ``JointState``, so it is
``rcl_interfaces/srv/SetParametersAtomically`` used as a form (see :func:`request_fields`):
the request's ``parameters`` are the message's fields by name, ``name`` (a string array),
``position`` and ``velocity`` (double arrays), each optional (missing or an empty array:
empty, as in the message); the response's ``result`` is ``successful`` (the kick was
applied) and ``reason`` (why not, or what was applied). A call is counted, logged and
checked exactly as a message on the topic is.
"""

from cpg_gait.robot.inputs import check_perturbation_size
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import parse_perturbation
from cpg_gait.robot.inputs import quoted
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

PERTURBATION_TOPIC = 'perturbation'
#: Perturbation messages held when the node lags: kicks are events, not a stream to replay.
PERTURBATION_DEPTH = 4
PERTURB_SERVICE = '~/perturb'
#: The fields of a ~/perturb request, each with the parameter type of its values.
REQUEST_FIELDS = {'name': ParameterType.PARAMETER_STRING_ARRAY,
                  'position': ParameterType.PARAMETER_DOUBLE_ARRAY,
                  'velocity': ParameterType.PARAMETER_DOUBLE_ARRAY}
_TYPE_NAMES = {getattr(ParameterType, n): n[len('PARAMETER_'):].lower()
               for n in dir(ParameterType) if n.startswith('PARAMETER_')}
_ARRAYS = {ParameterType.PARAMETER_BYTE_ARRAY: 'byte_array_value',
           ParameterType.PARAMETER_BOOL_ARRAY: 'bool_array_value',
           ParameterType.PARAMETER_INTEGER_ARRAY: 'integer_array_value',
           ParameterType.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
           ParameterType.PARAMETER_STRING_ARRAY: 'string_array_value'}


def request_fields(parameters):
    """
    Return (names, positions, velocities) of a ~/perturb request's ``parameters``.

    Each field is a ``rcl_interfaces/msg/Parameter`` named as the JointState field it stands
    for (:data:`REQUEST_FIELDS`); a missing field, one NOT_SET and an empty array of any type
    are empty. Raises InputError for another name, a field given twice or a wrong type.
    """
    fields = {name: [] for name in REQUEST_FIELDS}
    seen = set()
    for parameter in parameters:
        name, value = parameter.name, parameter.value
        if name not in REQUEST_FIELDS:
            raise InputError(f'unknown field {quoted(name)}: ~/perturb takes '
                             f'{", ".join(REQUEST_FIELDS)}')
        if name in seen:
            raise InputError(f'the field {name} is given more than once')
        seen.add(name)
        values = getattr(value, _ARRAYS[value.type]) if value.type in _ARRAYS else None
        if value.type == ParameterType.PARAMETER_NOT_SET or (
                values is not None and len(values) == 0):
            continue
        if value.type != REQUEST_FIELDS[name]:
            kind = 'strings' if name == 'name' else 'doubles'
            raise InputError(f'{name} must be an array of {kind} '
                             f'({_TYPE_NAMES[REQUEST_FIELDS[name]]}), got the type '
                             f'{_TYPE_NAMES.get(value.type, value.type)}')
        fields[name] = list(values)
    return fields['name'], fields['position'], fields['velocity']


class PerturbationPort(Port):
    """
    The ``perturbation`` topic and the ``~/perturb`` service: kicks applied or refused whole.

    Each kick is counted (for the diagnostics) and logged, throttled per kind.

    ``perturbation_enabled``, ``max_perturbation_position`` and ``max_perturbation_velocity``
    (the latter two also the generator's kick limits) are this port's parameters.
    """

    def __init__(self, node, value):
        super().__init__(node)
        self.applied = 0  # messages applied, for the diagnostics
        self.refused = 0
        self._enabled = value['perturbation_enabled']
        self._max_position = value['max_perturbation_position']
        self._max_velocity = value['max_perturbation_velocity']
        node._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
        # Raw: the serialized length is checked before anything is deserialised.
        self._subscription = node.create_subscription(
            JointState, PERTURBATION_TOPIC, self._on_bytes, PERTURBATION_DEPTH, raw=True)
        self._service = node.create_service(SetParametersAtomically, PERTURB_SERVICE,
                                            self._on_perturb)

    def apply_parameters(self, changed):
        """Apply accepted changes of the perturbation parameters (post-set callback)."""
        if 'perturbation_enabled' in changed:
            self._enabled = changed['perturbation_enabled']
            self.info_change('perturbation_enabled', f'perturbation_enabled {self._enabled}')
        if 'max_perturbation_position' in changed:
            self._max_position = changed['max_perturbation_position']
            self._node._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
            self.info_change('max_perturbation_position',
                             f'max_perturbation_position {self._max_position:g} rad')
        if 'max_perturbation_velocity' in changed:
            self._max_velocity = changed['max_perturbation_velocity']
            self._node._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
            self.info_change('max_perturbation_velocity',
                             f'max_perturbation_velocity {self._max_velocity:g} rad/s')

    @locked
    def _on_bytes(self, data):
        """Refuse an oversized serialized perturbation from its length, else handle it."""
        try:
            check_perturbation_size(len(data))
            msg = deserialize_message(data, JointState)
        except (InputError, Exception) as err:  # noqa: B902 - any undecodable bytes too
            self._refuse('oversized', err)
            return
        self.perturb(msg.name, msg.position, msg.velocity)

    @locked
    def _on_perturb(self, request, response):
        """Service ~/perturb: apply or refuse the kick; answer accepted and the reason."""
        try:
            names, positions, velocities = request_fields(request.parameters)
        except InputError as err:
            accepted, words = False, self._refuse('refused', err)
        else:
            accepted, words = self.perturb(names, positions, velocities, describe=True)
        response.result.successful = accepted
        response.result.reason = words
        return response

    def _refuse(self, kind, reason):
        """Count a refused perturbation and say why (one line a second per ``kind``)."""
        self.refused += 1
        self._node._note_refusal()
        suffix = self._node._throttled(kind)
        if suffix is not None:
            self._node.get_logger().warning(f'perturbation refused: {reason}{suffix}')
        return str(reason)

    def perturb(self, names, positions, velocities, describe=False):
        """
        Apply the kicks of a perturbation's fields whole, or refuse them whole (with the lock).

        Returns (True, what was applied) or (False, the reason of the refusal); what was
        applied is '' unless ``describe`` or logged.
        """
        if not self._enabled:
            return False, self._refuse('disabled', 'perturbation_enabled is false')
        joint_names = self._node._joint_names
        gen = self._node._gen
        try:
            kicks = parse_perturbation(names, positions, velocities, joint_names,
                                       self._max_position, self._max_velocity)
        except InputError as err:
            return False, self._refuse('refused', err)
        before = gen.y
        try:
            for index, delta_theta, delta_theta_dot in kicks:
                gen.perturb(index, delta_theta, delta_theta_dot, unit='rad')
        except ValueError as err:
            gen.set_state(before[:3], before[3:])  # refused whole
            return False, self._refuse('refused', err)
        if not kicks:
            return True, 'no joint named: nothing to apply'
        self.applied += 1
        suffix = self._node._throttled('applied')
        if suffix is None and not describe:
            return True, ''  # a flood of kicks is not formatted, only counted
        words = ', '.join(f'{joint_names[i]} {p:+.4g} rad {v:+.4g} rad/s' for i, p, v in kicks)
        words = f'perturbation applied at t = {gen.t:.3f} s: {words}'
        if suffix is not None:
            self._node.get_logger().info(words + suffix)
        return True, words
