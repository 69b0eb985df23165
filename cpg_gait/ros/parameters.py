"""
The parameters of ``cpg_node``: declaration, descriptors, checking and applying a change.

The parameters themselves (names, kinds, ranges, defaults) and their checks are
:data:`cpg_gait.robot.inputs.PARAMETERS`; this port turns them into rclpy declarations with
a ``ParameterDescriptor`` each, checks a set as a whole in the on-set callback and hands the real
changes to :meth:`CpgNode.apply_parameters <cpg_gait.ros.node.CpgNode.apply_parameters>`
in the post-set callback.
"""

import re

from cpg_gait.core.network import ConfigError
from cpg_gait.robot.inputs import check_parameter
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import JOINT_COUNT
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.inputs import QUOTE_LENGTH
from cpg_gait.robot.inputs import quoted
from cpg_gait.robot.inputs import SPECS
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import StartupError
from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import IntegerRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import InvalidParameterValueException

_TYPES = {
    'double': ParameterType.PARAMETER_DOUBLE,
    'integer': ParameterType.PARAMETER_INTEGER,
    'bool': ParameterType.PARAMETER_BOOL,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
}

#: rclpy's InvalidParameterTypeException text (rclpy/exceptions.py).
_WRONG_TYPE = re.compile(r"Trying to set parameter '.*?' to '(.*)' of type '(\w+)', "
                         r"expecting type '(\w+)'", re.DOTALL)


def descriptor(spec):
    """Return the ``ParameterDescriptor`` of a :class:`~cpg_gait.robot.inputs.ParameterSpec`."""
    unit = f' Unit: {spec.unit}.' if spec.unit else ''
    result = ParameterDescriptor(
        name=spec.name, type=_TYPES[spec.kind], description=spec.description + unit,
        read_only=spec.read_only)
    if spec.kind == 'double':
        result.floating_point_range = [
            FloatingPointRange(from_value=spec.low, to_value=spec.high, step=0.0)]
        result.additional_constraints = (
            f'finite, {spec.low!r} <= value <= {spec.high!r} {spec.unit}'.rstrip())
    elif spec.kind == 'integer':
        result.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high, step=1)]
        result.additional_constraints = f'{spec.low} <= value <= {spec.high}'
    elif spec.kind == 'string_array':
        result.additional_constraints = f'exactly {JOINT_COUNT} unique non-empty names'
    return result


def reason(error, name):
    """Return the reason of an rclpy parameter exception without its wrapping, cut short."""
    text = str(error)
    if text.endswith(f': {name}'):
        text = text[:-len(name) - 2]
    marker = 'Reason: '
    text = text[text.index(marker) + len(marker):] if marker in text else text
    wrong_type = _WRONG_TYPE.fullmatch(text)
    if wrong_type:  # the value, whole in rclpy's text, may be a megabyte
        value, got, expected = wrong_type.groups()
        shown = quoted(value) if got == 'STRING' or len(value) > QUOTE_LENGTH else value
        return f'must be of type {expected.lower()}, got the {got.lower()} {shown}'
    return text if len(text) <= 4 * QUOTE_LENGTH else text[:4 * QUOTE_LENGTH] + '...'


class ParameterPort(Port):
    """
    The node's parameters: declared with descriptors, checked whole, applied when changed.

    Made before any parameter is declared: the on-set and post-set callbacks are registered
    first, so that start-up values (``-p``, ``--params-file``) are checked exactly as later
    changes are. :meth:`declare` then declares them all and returns their start-up values.
    """

    def __init__(self, node):
        super().__init__(node)
        self._refusal = None  # the reason of the last refusal by _check
        #: The gait an accepted omega/hip_amplitude change resolved to (for apply_parameters).
        self.pending_gait = None
        # The values in effect, so that a parameter re-set to its value changes nothing.
        self._values = {'use_sim_time': node.get_parameter('use_sim_time').value}
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._apply)

    def declare(self):
        """
        Declare every parameter; return ``{name: start-up value}`` (StartupError if bad).

        ``robot_file`` first: the robot map's ``parameters`` (its network, gait and feedback)
        are the defaults of the rest, and a ``-p`` given explicitly wins over them.
        """
        node = self._node
        order = sorted(PARAMETERS, key=lambda spec: spec.name != 'robot_file')
        defaults = {}
        for spec in order:
            self._refusal = None
            default = defaults.get(spec.name, spec.default)
            try:
                node.declare_parameter(spec.name, default, descriptor(spec))
            except (InvalidParameterValueException, InvalidParameterTypeException) as err:
                why = self._refusal or reason(err, spec.name)
                raise StartupError(f'invalid start-up parameter {spec.name}: {why}') \
                    from None
            if spec.name == 'robot_file':
                defaults = self._map_defaults(node.get_parameter('robot_file').value)
        return {spec.name: node.get_parameter(spec.name).value for spec in PARAMETERS}

    def _map_defaults(self, robot_file):
        """Return the robot map's ``parameters`` ({} without a map or with a bad one)."""
        if not robot_file:
            return {}
        try:
            defaults = load_robot_map(robot_file).parameters
        except ConfigError:
            return {}   # the map is loaded again with the network, which says what is wrong
        if defaults:
            self._node.get_logger().info(
                f'robot map {robot_file}: defaults {", ".join(sorted(defaults))} from its '
                'parameters (a -p wins)')
        return defaults

    def log_result(self, parameter_list, result):
        """Count and log (throttled WARN) a refused set with the very reason returned."""
        if result.successful:
            return
        node = self._node
        node._note_refusal()
        names = ', '.join(dict.fromkeys(p.name for p in parameter_list))
        suffix = node._throttled(f'refused {names.partition(", ")[0]}')
        if suffix is not None:
            node.get_logger().warning(
                f'parameter change refused ({names}): {result.reason}{suffix}')

    @locked
    def _check(self, parameters):
        """
        Validate a set of parameters as a whole (on-set callback); change nothing.

        A call that names a parameter twice is refused: rclpy keeps the last value while its
        TimeSource switches the clock on the first use_sim_time, so no one value could be
        reported. The clock itself switches after this callback (rclpy's TimeSource registered
        its on-set callback first, and those run last-registered first): a real change of
        use_sim_time brings the gait to the old clock's now here, and the post-set callback
        re-bases it on the new clock.
        """
        node = self._node
        names = [p.name for p in parameters]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            why = f'parameters named more than once in one call: {quoted(twice)}'
            self._refusal = why
            return SetParametersResult(successful=False, reason=why)
        own = {p.name: p.value for p in parameters if p.name in SPECS}
        try:
            for name, value in own.items():
                check_parameter(name, value)
        except InputError as err:
            self._refusal = str(err)
            return SetParametersResult(successful=False, reason=str(err))
        if node._gen is not None and ('omega' in own or 'hip_amplitude' in own):
            try:
                self.pending_gait = node._gen.resolve(
                    omega=own.get('omega'), hip_amplitude=own.get('hip_amplitude'), unit='rad')
            except ConfigError as err:
                why = f'the pattern generator refuses this gait: {err}'
                return SetParametersResult(successful=False, reason=why)
            why = None if node._robot is None else node._robot.refusal(
                own.get('omega'), own.get('hip_amplitude'))
            if why:
                return SetParametersResult(successful=False, reason=why)
        if 'publish_rate' in own and node._robot is not None:
            # a faster tick may allow more look-aheads than the ticks can afford
            why = node._robot.look_ahead_refusal(own['publish_rate'])
            if why:
                self._refusal = why
                return SetParametersResult(successful=False, reason=why)
        sim = next((p.value for p in parameters if p.name == 'use_sim_time'), None)
        if node._gen is not None and isinstance(sim, bool) and sim != node._ros_time:
            node._advance()  # on the clock still in use
        return SetParametersResult(successful=True)

    @locked
    def _apply(self, parameters):
        """
        Hand the real changes of accepted parameters to the node (post-set callback).

        Nothing to do while declaring. Only real changes act: a parameter re-set to the value
        in effect changes nothing (a re-made timer, a re-based clock each cost the time since
        the last tick).
        """
        values = {p.name: p.value for p in parameters}
        changed = {name: value for name, value in values.items()
                   if name not in self._values or self._values[name] != value}
        self._values.update(values)
        if self._node._gen is None or not changed:
            return
        self._node.apply_parameters(changed)
