"""
The ROS 2 node ``cpg_node``: hip and knee joint references from the pattern generator.

A thin shell around :class:`~cpg_gait.core.pattern_generator.PatternGenerator`: a timer advances
the core to the node clock and publishes ``sensor_msgs/msg/JointState`` on ``joint_references``;
parameters change the gait while it runs; ``perturbation`` messages kick the oscillators.
The walking skill (:class:`~cpg_gait.robot.skill.GaitSkill`) adds the service ``~/walk``, the
``cmd_vel`` speed command, ``gait_phase``, touchdown phase resetting
(``touchdown/leg_a``, ``touchdown/leg_b``) and a 1 Hz status on ``/diagnostics``.
With a robot map (``robot_file``) :class:`RobotOutputs` also publishes the robot's joints and
the formats of ros2_control's forward_command_controller and joint_trajectory_controller.
All the mathematics is in the core, all the checks of what comes in are in
:mod:`cpg_gait.robot.inputs`.

Units (REP 103): parameters and messages are in rad, rad/s, Hz and s. The network is
integrated in its own unit (degrees for the paper's preset, see ``config/hip_knee.yaml``)
and converted only here, at the boundary.

Run it with ``ros2 run cpg_gait cpg_node [--executor single|events] [--ros-args ...]``.
"""

import argparse
import functools
import math
import re
import signal
import sys
import threading
import time

from builtin_interfaces.msg import Duration
from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.kinematics import step_length
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import default_network_path
from cpg_gait.core.network import load_network
from cpg_gait.core.network import unit_factor
from cpg_gait.core.pattern_generator import DEFAULT_MAX_GAP
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.phase_reset import PhaseReset
from cpg_gait.robot.diagnostics import gait_status
from cpg_gait.robot.inputs import check_parameter
from cpg_gait.robot.inputs import check_perturbation_size
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import JOINT_COUNT
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.inputs import parse_perturbation
from cpg_gait.robot.inputs import QUOTE_LENGTH
from cpg_gait.robot.inputs import quoted
from cpg_gait.robot.inputs import SPECS
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.robot.skill import GaitSkill
from cpg_gait.robot.skill import SpeedRefused
from cpg_gait.robot.speed import SpeedPolicy
from cpg_gait.ros.message_layout import float64_array_layout
from cpg_gait.ros.message_layout import float64_layout
from cpg_gait.ros.message_layout import joint_state_layout
from cpg_gait.ros.ticker import POLL_S
from cpg_gait.ros.ticker import Ticker
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import IntegerRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import InvalidParameterValueException
from rclpy.exceptions import InvalidTopicNameException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

NODE_NAME = 'cpg_node'
OUTPUT_TOPIC = 'joint_references'
PERTURBATION_TOPIC = 'perturbation'
#: The robot's joints (with a robot map), published in the same tick as OUTPUT_TOPIC.
COMMANDS_TOPIC = 'joint_commands'
PHASE_TOPIC = 'gait_phase'
CMD_VEL_TOPIC = 'cmd_vel'
TOUCHDOWN_TOPICS = {'leg_a': 'touchdown/leg_a', 'leg_b': 'touchdown/leg_b'}
DIAGNOSTICS_TOPIC = '/diagnostics'
#: Period [s] of /diagnostics.
DIAGNOSTICS_PERIOD = 1.0
QUEUE_DEPTH = 10
#: Perturbation messages held when the node lags: kicks are events, not a stream to replay.
PERTURBATION_DEPTH = 4
#: Minimum interval [s] between two log lines of the same kind (a refusal, a change).
THROTTLE_S = 1.0
#: For how long [s] after its start a node looks for another of its fully-qualified name.
DUPLICATE_WINDOW_S = 2.0
#: Interval [s] of those looks.
DUPLICATE_POLL_S = 0.1
#: How long [s] another node of the name may show no start time before it counts as first.
TOKENLESS_S = 1.0
#: Hidden private topic whose name ends in the node's start time [ns since the epoch]: tells
#: another node of the same name which of the two was there first.
START_TOKEN = '_started_'
EXECUTORS = ('single', 'events')

_TYPES = {
    'double': ParameterType.PARAMETER_DOUBLE,
    'integer': ParameterType.PARAMETER_INTEGER,
    'bool': ParameterType.PARAMETER_BOOL,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
}


class StartupError(Exception):
    """The node cannot start; the message is the one line to log."""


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


def _reason(error, name):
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


#: rclpy's InvalidParameterTypeException text (rclpy/exceptions.py).
_WRONG_TYPE = re.compile(r"Trying to set parameter '.*?' to '(.*)' of type '(\w+)', "
                         r"expecting type '(\w+)'", re.DOTALL)


def _max_gap(publish_rate):
    """Return the longest gap [s] between ticks the gait catches up on: beyond it, a stall."""
    return max(DEFAULT_MAX_GAP, 5.0 / publish_rate)


def _locked(method):
    """Run a callback of the executor with the node's lock: the ticker thread shares the core."""
    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)
    return locked


class CpgNode(Node):
    """
    The pattern generator as a node: parameters in, joint references out.

    Create it, add it to an executor, then call :meth:`start`, which starts the publishing
    thread (:class:`~cpg_gait.ros.ticker.Ticker`); the executor serves parameters, services and
    subscriptions, each callback with the node's lock. Raises :class:`StartupError` for a
    bad start-up parameter or network file (the node is destroyed first).
    """

    def __init__(self, **kwargs):
        try:
            super().__init__(NODE_NAME, **kwargs)
        except (InvalidParameterValueException, InvalidParameterTypeException) as err:
            # rclpy's own parameters (use_sim_time, start_type_description_service) are
            # declared inside Node.__init__, from the same -p and --params-file values.
            try:
                self.destroy_node()
            except Exception:  # noqa: B902 - half made: whatever is there goes at exit
                pass
            name = str(err).rpartition(': ')[2]
            raise StartupError(f'invalid start-up parameter {name}: '
                               f'{_reason(err, name)}') from None
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    # -- construction ----------------------------------------------------------------------

    def _setup(self):
        self._gen = None
        self._robot = None
        self._leg_model = DEFAULT_MODEL
        self._lock = threading.RLock()  # the core is shared by the ticker and the executor
        self._ticker = None
        self._t0_ns = None
        self._last_tick_ns = None
        self._stale_ns = None  # the simulated time shown before the first new /clock
        self._recoveries = 0
        self._refusal = None
        self._throttle = {}  # kind of log line -> (time of the last one, lines held back)
        # The values in effect, so that a parameter re-set to its value changes nothing.
        self._values = {'use_sim_time': self.get_parameter('use_sim_time').value}
        self._ros_time = self.get_clock().ros_time_is_active
        # First of all, so that another node of this name sees it with the name.
        self._started_ns = time.time_ns()
        self._start_token = self.create_publisher(
            JointState, f'~/{START_TOKEN}{self._started_ns}', 1)
        self._duplicate_timer = None
        #: Why the node must stop (another node of its name was there first), or None.
        self.failure = None
        self._refusals, self._refusal_ns = 0, None  # changes refused, when the last was
        # Registered before the declarations, so that start-up values (-p, --params-file)
        # are checked exactly as later changes are.
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        for spec in PARAMETERS:
            self._refusal = None
            try:
                self.declare_parameter(spec.name, spec.default, descriptor(spec))
            except (InvalidParameterValueException, InvalidParameterTypeException) as err:
                reason = self._refusal or _reason(err, spec.name)
                raise StartupError(f'invalid start-up parameter {spec.name}: {reason}') \
                    from None
        value = {spec.name: self.get_parameter(spec.name).value for spec in PARAMETERS}
        self._setup_generator(value)
        self._pending_gait = None
        self._skipped_time = 0.0
        self._joint_names = list(value['joint_names'])
        self._layout = joint_state_layout(self._joint_names)
        self._perturbation_enabled = value['perturbation_enabled']
        self._max_position = value['max_perturbation_position']
        self._max_velocity = value['max_perturbation_velocity']
        self._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
        self._rate = value['publish_rate']
        self._robot = RobotOutputs.from_parameters(self, value)
        try:
            self._skill = GaitSkill(
                self._gen, walking=value['start_walking'],
                speed_policy=SpeedPolicy(walk_ratio=value['walk_ratio'], model=self._leg_model),
                phase_reset=PhaseReset(
                    value['phase_reset_gain'], value['max_phase_reset'],
                    touchdown_lag=(0.0 if self._robot is None
                                   else self._robot.robot.touchdown_lag)),
                gait_check=None if self._robot is None else self._robot.robot.check_gait)
        except ConfigError as err:
            raise StartupError(f'the standing posture cannot be used: {err}') from None

        self._publisher = self.create_publisher(JointState, OUTPUT_TOPIC, QUEUE_DEPTH)
        # Raw: the serialized length is checked before anything is deserialised.
        self._subscription = self.create_subscription(
            JointState, PERTURBATION_TOPIC, self._on_perturbation_bytes, PERTURBATION_DEPTH,
            raw=True)
        self._setup_skill(value)
        self.get_logger().info(
            f'gait: omega {self._gen.omega:.4g} rad/s (hip period about '
            f'{2.0 * math.pi / self._gen.omega:.3f} s), {self._gait_words()}, '
            f'{self._rate:g} Hz on {self._publisher.topic_name}, network '
            f'{self._network_path} (integrated in {self._network.unit}, published in rad), '
            f'joints {self._joint_names}')

    def _setup_generator(self, value):
        """Load the network and start its pattern generator from the start-up ``value``s."""
        path = value['network_file'] or None
        try:
            self._network_path = str(path or default_network_path())
            self._network = load_network(path)
        except ConfigError as err:
            raise StartupError(f'cannot load the network: {err}') from None
        if self._network.size != JOINT_COUNT or self._network.hip is None:
            raise StartupError(
                f'network {self._network_path!r} has {self._network.size} oscillators '
                f'{list(self._network.names)} and hip {self._network.hip!r}: cpg_node needs '
                f'{JOINT_COUNT} (theta3, theta9, theta12) with a hip oscillator')
        try:
            self._gen = PatternGenerator(
                self._network, omega=value['omega'], hip_amplitude=value['hip_amplitude'],
                unit='rad', dt=value['integration_step'],
                transition_time=value['transition_time'], start='limit-cycle',
                max_gap=_max_gap(value['publish_rate']))
        except ConfigError as err:
            raise StartupError(f'the pattern generator refuses the start-up gait: {err}') \
                from None

    def _gait_words(self, hip_amplitude_rad=None):
        amplitude = (self.get_parameter('hip_amplitude').value if hip_amplitude_rad is None
                     else hip_amplitude_rad)
        return (f'hip amplitude {math.degrees(amplitude):.2f} deg ({amplitude:.4f} rad), '
                f'step length {step_length(amplitude, model=self._leg_model):.3f} m')

    def start(self):
        """
        Start publishing (call after the node was added to its executor).

        Then, in the background for DUPLICATE_WINDOW_S, look for another node of this
        fully-qualified name (see :meth:`_look_for_duplicates`).
        """
        self._ticker = Ticker(self, self._rate, self._tick, lock=self._lock)
        self._ticker.start()
        self._duplicate_deadline = time.monotonic() + DUPLICATE_WINDOW_S
        self._tokenless_since = None
        # On the steady clock: the ROS clock may be a simulated one that does not run yet.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._duplicate_timer = self.create_timer(
            DUPLICATE_POLL_S, self._look_for_duplicates, clock=steady)

    def _look_for_duplicates(self):
        """
        Stop the node (:attr:`failure`) if another of its name was in the graph first.

        Two nodes of one name on one topic would drive one robot with two gaits. Each node
        publishes, on a hidden private topic, its start time (:data:`START_TOKEN`); a node
        that sees another of its name in the graph stops if that one started first, or if
        that one shows no start time for TOKENLESS_S (it is not a cpg_node; a cpg_node
        just made shows its start time a moment after its name). A node whose window has
        ended never stops for a newcomer: the one that was there first goes on undisturbed.
        """
        me = (self.get_name(), self.get_namespace())
        count = self.get_node_names_and_namespaces().count(me)
        now = time.monotonic()
        if count > 1:
            prefix = f'{self.get_fully_qualified_name()}/{START_TOKEN}'
            others = [int(name[len(prefix):]) for name, _ in self.get_topic_names_and_types()
                      if name.startswith(prefix) and name[len(prefix):].isdigit()
                      and int(name[len(prefix):]) != self._started_ns]
            first = [t for t in others if t <= self._started_ns]
            # A node just made is in the graph a little before its start time is.
            tokenless = len(others) < count - 1
            if tokenless and self._tokenless_since is None:
                self._tokenless_since = now
            if first or (tokenless and now - self._tokenless_since >= TOKENLESS_S):
                since = (f'started {(self._started_ns - min(first)) * 1e-9:.3f} s before '
                         'this one' if first else 'it shows no start time: taken for the first')
                self._stop_for(
                    f'another node named {self.get_fully_qualified_name()} is running '
                    f'({since}): two pattern generators would publish on '
                    f'{self._publisher.topic_name}; this one exits')
                return
            if tokenless:
                return  # looking on, past the window if need be
        self._tokenless_since = None
        if now >= self._duplicate_deadline:
            self.destroy_timer(self._duplicate_timer)
            self._duplicate_timer = None

    def _stop_for(self, reason):
        """Stop publishing and looking; :func:`main` logs ``reason`` and exits with 1."""
        self.failure = reason
        self._ticker.stop()
        if self._duplicate_timer is not None:
            self.destroy_timer(self._duplicate_timer)
        self._duplicate_timer = None

    @property
    def ticker_error(self):
        """Return the exception that stopped the publishing thread, or None."""
        return None if self._ticker is None else self._ticker.error

    def destroy_node(self):
        """Stop the publishing thread, then destroy the node as rclpy does."""
        if getattr(self, '_ticker', None) is not None:
            self._ticker.stop()
        return super().destroy_node()

    # -- parameters ------------------------------------------------------------------------

    def set_parameters_atomically(self, parameter_list):
        """
        Set parameters as rclpy does; log a refusal with the very reason returned.

        The parameter services call this for every set (``set_parameters`` one parameter at a
        time): logged here, what the log says is what the caller got, whichever check refused
        (rclpy's descriptors: type, range, read-only; or :meth:`_check_parameters`).
        """
        # Under the lock from the on-set to the post-set callback: between them rclpy switches
        # the clock of a use_sim_time change, and a tick there would integrate across clocks.
        with self._lock:
            result = super().set_parameters_atomically(parameter_list)
        if not result.successful:
            self._note_refusal()
            names = ', '.join(dict.fromkeys(p.name for p in parameter_list))
            suffix = self._throttled(f'refused {names.partition(", ")[0]}')
            if suffix is not None:
                self.get_logger().warning(
                    f'parameter change refused ({names}): {result.reason}{suffix}')
        return result

    @_locked
    def _check_parameters(self, parameters):
        """
        Validate a set of parameters as a whole (on-set callback); change nothing.

        A call that names a parameter twice is refused: rclpy keeps the last value while its
        TimeSource switches the clock on the first use_sim_time, so no one value could be
        reported. The clock itself switches after this callback (rclpy's TimeSource registered
        its on-set callback first, and those run last-registered first): a real change of
        use_sim_time brings the gait to the old clock's now here, and the post-set callback
        re-bases it on the new clock.
        """
        names = [p.name for p in parameters]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            reason = f'parameters named more than once in one call: {quoted(twice)}'
            self._refusal = reason
            return SetParametersResult(successful=False, reason=reason)
        own = {p.name: p.value for p in parameters if p.name in SPECS}
        try:
            for name, value in own.items():
                check_parameter(name, value)
        except InputError as err:
            self._refusal = str(err)
            return SetParametersResult(successful=False, reason=str(err))
        if self._gen is not None and ('omega' in own or 'hip_amplitude' in own):
            try:
                self._pending_gait = self._gen.resolve(
                    omega=own.get('omega'), hip_amplitude=own.get('hip_amplitude'), unit='rad')
            except ConfigError as err:
                reason = f'the pattern generator refuses this gait: {err}'
                return SetParametersResult(successful=False, reason=reason)
            reason = None if self._robot is None else self._robot.refusal(
                own.get('omega'), own.get('hip_amplitude'))
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        sim = next((p.value for p in parameters if p.name == 'use_sim_time'), None)
        if self._gen is not None and isinstance(sim, bool) and sim != self._ros_time:
            self._advance()  # on the clock still in use
        return SetParametersResult(successful=True)

    @_locked
    def _apply_parameters(self, parameters):
        """
        Apply accepted parameters (post-set callback); nothing to do while declaring.

        Only real changes act: a parameter re-set to the value in effect changes nothing (a
        re-made timer, a re-based clock each cost the time since the last tick). INFO lines
        are throttled per parameter (THROTTLE_S), each says how many were held back.
        """
        values = {p.name: p.value for p in parameters}
        changed = {name: value for name, value in values.items()
                   if name not in self._values or self._values[name] != value}
        self._values.update(values)
        if self._gen is None or not changed:
            return

        def info(kind, text):
            suffix = self._throttled(f'set {kind}')
            if suffix is not None:
                self.get_logger().info(text + suffix)

        clock = self.get_clock()
        if clock.ros_time_is_active != self._ros_time:
            # Brought to the old clock's now by _check_parameters: on from the new clock's
            # now. The system clock's is at hand; a simulated clock shows the last /clock it
            # had (zero, or stale from its last use) until a new one comes: from that one.
            self._ros_time = clock.ros_time_is_active
            now_ns = clock.now().nanoseconds
            self._stale_ns = now_ns if self._ros_time else None
            self._t0_ns = None if self._ros_time else now_ns - round(self._gen.t * 1e9)
            self._last_tick_ns = None
            info('use_sim_time', f'use_sim_time {self._ros_time}: the gait goes on on the '
                 f'{"simulated (/clock)" if self._ros_time else "system"} clock')
        if 'transition_time' in changed:
            self._gen.transition_time = changed['transition_time']
            info('transition_time', f'transition_time {changed["transition_time"]:g} s')
        self._apply_skill_parameters(changed)
        if ('omega' in changed or 'hip_amplitude' in changed) and self._cmd_vel_enabled:
            info('gait', 'omega/hip_amplitude stored: cmd_vel sets the gait while '
                 'cmd_vel_enabled is true')
        elif 'omega' in changed or 'hip_amplitude' in changed:
            self._gen.retarget(self._pending_gait)  # resolved by _check_parameters
            omega = self.get_parameter('omega').value
            info('gait', f'gait change to omega {omega:.4g} rad/s (hip period about '
                 f'{2.0 * math.pi / omega:.3f} s), {self._gait_words()}, over '
                 f'{self._gen.transition_time:g} s')
        if 'publish_rate' in changed:
            self._rate = changed['publish_rate']
            self._gen.max_gap = _max_gap(self._rate)
            # the next tick is one new period after the last one: at once if that has passed
            self._ticker.set_rate(self._rate)
            info('publish_rate', f'publish_rate {self._rate:g} Hz')
        if 'joint_names' in changed:
            self._joint_names = list(changed['joint_names'])
            self._layout = joint_state_layout(self._joint_names)
            info('joint_names', f'joint_names {self._joint_names}')
        if 'perturbation_enabled' in changed:
            self._perturbation_enabled = changed['perturbation_enabled']
            info('perturbation_enabled', f'perturbation_enabled {self._perturbation_enabled}')
        if 'max_perturbation_position' in changed:
            self._max_position = changed['max_perturbation_position']
            self._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
            info('max_perturbation_position',
                 f'max_perturbation_position {self._max_position:g} rad')
        if 'max_perturbation_velocity' in changed:
            self._max_velocity = changed['max_perturbation_velocity']
            self._gen.set_kick_limits(self._max_position, self._max_velocity, unit='rad')
            info('max_perturbation_velocity',
                 f'max_perturbation_velocity {self._max_velocity:g} rad/s')

    # -- publishing ------------------------------------------------------------------------

    def _advance(self):
        """Advance the core to the clock's now; return that now (None before sim time)."""
        now = self.get_clock().now()
        now_ns = now.nanoseconds
        if now_ns == 0 or now_ns == self._stale_ns:
            return None  # simulated time before the first (new) /clock message
        self._stale_ns = None
        gen = self._gen
        if self._t0_ns is None:
            self._t0_ns = now_ns - round(gen.t * 1e9)
        elapsed = (now_ns - self._t0_ns) * 1e-9
        if elapsed < gen.t:
            if gen.t - elapsed > 1e-6:
                self.get_logger().warning(
                    f'clock jumped back by {gen.t - elapsed:.6g} s: re-based, the gait '
                    'continues from where it was', throttle_duration_sec=THROTTLE_S)
            self._t0_ns = now_ns - round(gen.t * 1e9)
            elapsed = gen.t
        gen.advance_to(elapsed)
        if gen.skipped_time != self._skipped_time:
            self.get_logger().warning(
                f'stalled: {gen.skipped_time - self._skipped_time:.3f} s of the gait skipped '
                f'(a gap longer than {gen.max_gap:g} s is not caught up)')
            self._skipped_time = gen.skipped_time
        if gen.recoveries != self._recoveries:
            self._recoveries = gen.recoveries
            self._trip_ns = now_ns
            self.get_logger().error(
                'the pattern generator left its bounds and was put back on the limit cycle '
                f'({gen.recoveries} times so far)', throttle_duration_sec=THROTTLE_S)
        return now

    def _tick(self):
        """Advance the core to the clock's now and publish the references."""
        now = self._advance()
        if now is None:
            return
        self._last_tick_ns = now_ns = now.nanoseconds
        self._ticks += 1
        if self._cmd_vel_enabled and now_ns - self._cmd_vel_ns > self._cmd_vel_timeout_ns \
                and not self._skill.speed_stands:
            self._speed_timed_out()
        gen = self._gen
        position, velocity = self._skill.output_in('rad')
        if not all(math.isfinite(v) for v in position + velocity):
            self.get_logger().error(
                f'non-finite joint references {position} {velocity}: the pattern generator '
                'is reset to the limit cycle')
            gen.reset('limit-cycle')
            self._trip_ns = now_ns
            self._guard_resets += 1
            position, velocity = self._skill.output_in('rad')
        # serialized once, refilled in place (cpg_gait.ros.message_layout)
        stamp = divmod(now_ns, 1_000_000_000)
        self._publisher.publish(self._layout.pack(stamp, position, velocity))
        self._phase_publisher.publish(self._phase_layout.pack((gen.phase,)))
        if self._robot is not None:
            self._robot.publish(stamp, now_ns, position, velocity)

    # -- perturbations ---------------------------------------------------------------------

    def _throttled(self, kind):
        """
        Return None within THROTTLE_S of the last log line of ``kind``, else a suffix for it.

        The suffix (usually '') says how many lines were held back since the last one.
        rclpy's own ``throttle_duration_sec`` looks the caller up on the stack on every call
        (~0.4 ms): each perturbation message cost that much, and a flood of them starved the
        EventsExecutor's timer. This check costs a clock read.
        """
        now = time.monotonic()
        last, held = self._throttle.get(kind, (-math.inf, 0))
        if now - last < THROTTLE_S:
            self._throttle[kind] = (last, held + 1)
            return None
        self._throttle[kind] = (now, 0)
        return f' ({held} more since the last such line)' if held else ''

    @_locked
    def _on_perturbation_bytes(self, data):
        """Refuse an oversized serialized perturbation from its length, else handle it."""
        try:
            check_perturbation_size(len(data))
            msg = deserialize_message(data, JointState)
        except (InputError, Exception) as err:  # noqa: B902 - any undecodable bytes too
            self._refuse_perturbation('oversized', err)
            return
        self._on_perturbation(msg)

    def _refuse_perturbation(self, kind, reason):
        """Count a refused perturbation and say why (one line a second per ``kind``)."""
        self._perturbations_refused += 1
        self._note_refusal()
        suffix = self._throttled(kind)
        if suffix is not None:
            self.get_logger().warning(f'perturbation refused: {reason}{suffix}')

    def _on_perturbation(self, msg):
        """Apply a perturbation message whole, or refuse it whole."""
        if not self._perturbation_enabled:
            self._refuse_perturbation('disabled', 'perturbation_enabled is false')
            return
        try:
            kicks = parse_perturbation(msg.name, msg.position, msg.velocity,
                                       self._joint_names, self._max_position,
                                       self._max_velocity)
        except InputError as err:
            self._refuse_perturbation('refused', err)
            return
        before = self._gen.y
        try:
            for index, delta_theta, delta_theta_dot in kicks:
                self._gen.perturb(index, delta_theta, delta_theta_dot, unit='rad')
        except ValueError as err:
            self._gen.set_state(before[:3], before[3:])  # refused whole
            self._refuse_perturbation('refused', err)
            return
        self._perturbations_applied += 1 if kicks else 0
        suffix = self._throttled('applied') if kicks else None
        if suffix is not None:
            words = ', '.join(f'{self._joint_names[i]} {p:+.4g} rad {v:+.4g} rad/s'
                              for i, p, v in kicks)
            self.get_logger().info(
                f'perturbation applied at t = {self._gen.t:.3f} s: {words}{suffix}')

    # -- walking skill: walk/stand, cmd_vel, gait phase, touchdowns, diagnostics -----------

    def _setup_skill(self, value):
        """Create the skill's service, topics and diagnostics timer (from the start values)."""
        self._to_rad = unit_factor(self._network.unit, 'rad')
        self._ticks = 0
        self._trip_ns = None
        self._guard_resets = 0
        self._perturbations_applied = 0
        self._perturbations_refused = 0
        self._cmd_vel_enabled = value['cmd_vel_enabled']
        self._cmd_vel_timeout_ns = round(value['cmd_vel_timeout'] * 1e9)
        self._cmd_vel_ns = self.get_clock().now().nanoseconds
        self._diag_last = None  # (clock ns, tick count) of the last diagnostics
        self._phase_layout = float64_layout()
        self._phase_publisher = self.create_publisher(Float64, PHASE_TOPIC, QUEUE_DEPTH)
        self._diagnostics = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                  QUEUE_DEPTH)
        self._walk_service = self.create_service(SetBool, '~/walk', self._on_walk)
        self._cmd_vel = self.create_subscription(Twist, CMD_VEL_TOPIC, self._on_cmd_vel,
                                                 QUEUE_DEPTH)
        self._touchdowns = [
            self.create_subscription(Bool, topic, self._touchdown_callback(leg), QUEUE_DEPTH)
            for leg, topic in TOUCHDOWN_TOPICS.items()]
        self._diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        lag = self._skill.phase_reset.touchdown_lag
        if lag:
            self.get_logger().info(f'touchdowns expected {lag:.4g} rad of hip phase after '
                                   "double support (the robot map's touchdown_lag)")
        if not self._skill.walking:
            self.get_logger().info('standing (start_walking false): call ~/walk true to walk')

    def _apply_skill_parameters(self, changed):
        """Apply accepted changes of the skill's parameters (post-set callback)."""
        log = self.get_logger()
        if 'walk_ratio' in changed:
            self._skill.speed_policy = SpeedPolicy(walk_ratio=changed['walk_ratio'],
                                                   model=self._leg_model)
            log.info(f'walk_ratio {changed["walk_ratio"]:g}')
        if 'phase_reset_gain' in changed:
            self._skill.phase_reset.gain = changed['phase_reset_gain']
            log.info(f'phase_reset_gain {changed["phase_reset_gain"]:g}')
        if 'max_phase_reset' in changed:
            self._skill.phase_reset.max_step = changed['max_phase_reset']
            log.info(f'max_phase_reset {changed["max_phase_reset"]:g} rad')
        if 'cmd_vel_timeout' in changed:
            self._cmd_vel_timeout_ns = round(changed['cmd_vel_timeout'] * 1e9)
            log.info(f'cmd_vel_timeout {changed["cmd_vel_timeout"]:g} s')
        if 'cmd_vel_enabled' in changed and changed['cmd_vel_enabled'] != self._cmd_vel_enabled:
            self._cmd_vel_enabled = changed['cmd_vel_enabled']
            if self._cmd_vel_enabled:
                self._cmd_vel_ns = self.get_clock().now().nanoseconds
                log.info('cmd_vel_enabled true: the speed comes from cmd_vel (stands without '
                         'one for cmd_vel_timeout s)')
            else:
                words = self._skill.speed_commands_off()
                omega = self.get_parameter('omega').value
                amplitude = self.get_parameter('hip_amplitude').value
                self._gen.set_target(omega=omega, hip_amplitude=amplitude, unit='rad')
                log.info(f'cmd_vel_enabled false: back to omega {omega:.4g} rad/s, '
                         f'{self._gait_words(amplitude)} ({words})')

    def _note_refusal(self):
        """Count a refused change and note when (a recent one makes the diagnostics WARN)."""
        self._refusals += 1
        self._refusal_ns = self.get_clock().now().nanoseconds

    @_locked
    def _on_walk(self, request, response):
        """Service ~/walk: true walks, false stands; the message says what happened."""
        words = self._skill.walk(request.data)
        response.success = True
        response.message = words
        self.get_logger().info(f'~/walk {str(request.data).lower()}: {words}')
        return response

    @_locked
    def _on_cmd_vel(self, msg):
        """Take linear.x [m/s] as the walking speed (cmd_vel_enabled), 0 stands."""
        if not self._cmd_vel_enabled:
            suffix = self._throttled('cmd_vel off')
            if suffix is not None:
                self.get_logger().info(f'cmd_vel ignored: cmd_vel_enabled is false{suffix}')
            return
        v = msg.linear.x
        before = self._skill.speed_command
        try:
            used, words = self._skill.command_speed(v)
        except SpeedRefused as err:
            self._note_refusal()
            suffix = self._throttled('cmd_vel refused')
            if suffix is not None:
                self.get_logger().warning(f'cmd_vel refused: {err}{suffix}')
            return
        self._cmd_vel_ns = self.get_clock().now().nanoseconds
        if used != v:
            suffix = self._throttled('cmd_vel clamped')
            if suffix is not None:
                low, high = self._skill.speed_policy.reachable
                self.get_logger().warning(
                    f'cmd_vel {v:g} m/s is beyond the reachable {low:.4g} .. {high:.4g} m/s: '
                    f'clamped to {used:.4g} m/s{suffix}')
        if used != before and not words.startswith('already'):
            self.get_logger().info(f'cmd_vel {used:.4g} m/s: {words}')
        elif used != before:
            suffix = self._throttled('cmd_vel speed')
            if suffix is not None:
                target = self._gen.target
                self.get_logger().info(
                    f'cmd_vel {used:.4g} m/s: omega {target.omega:.4g} rad/s, '
                    f'{self._gait_words(target.hip_amplitude * self._to_rad)}{suffix}')

    def _speed_timed_out(self):
        words = self._skill.speed_timeout()
        self.get_logger().info(
            f'no cmd_vel for {self._cmd_vel_timeout_ns * 1e-9:g} s: {words}')

    def _touchdown_callback(self, leg):
        def callback(msg):
            self._on_touchdown(leg, msg.data)
        return callback

    @_locked
    def _on_touchdown(self, leg, loaded):
        """Take a leg's contact state; a false -> true edge moves the phase."""
        if self._t0_ns is not None:  # reset at the time of the touchdown, not of the last tick
            self._advance()
        shift = self._skill.contact(leg, bool(loaded))
        if shift is not None:
            suffix = self._throttled('touchdown')
            if suffix is not None:
                self.get_logger().info(
                    f'touchdown {leg}: phase moved by {shift:+.4f} rad{suffix}')

    @_locked
    def _publish_diagnostics(self):
        """Publish one DiagnosticStatus on /diagnostics: OK, WARN or ERROR, and the values."""
        now_ns = self.get_clock().now().nanoseconds
        last = self._diag_last
        self._diag_last = (now_ns, self._ticks)
        if last is None or now_ns <= last[0]:
            return
        rate = (self._ticks - last[1]) / ((now_ns - last[0]) * 1e-9)
        skill = self._skill
        level, reasons = gait_status(
            rate, self._rate,
            None if self._refusal_ns is None else (now_ns - self._refusal_ns) * 1e-9,
            None if self._trip_ns is None else (now_ns - self._trip_ns) * 1e-9)
        status = DiagnosticStatus(name=self.get_fully_qualified_name(), hardware_id='',
                                  level=getattr(DiagnosticStatus, level))
        status.message = '; '.join(reasons) or ('walking' if skill.walking else 'standing')
        if skill.in_transition:
            state = 'starting' if skill.walking else 'stopping'
        else:
            state = 'walking' if skill.walking else 'standing'
        reset = skill.phase_reset
        values = (
            ('achieved_rate_hz', f'{rate:.2f}'), ('publish_rate_hz', f'{self._rate:g}'),
            ('omega_rad_s', f'{self._gen.omega:.6g}'),
            ('hip_amplitude_rad', f'{self._gen.hip_amplitude * self._to_rad:.6g}'),
            ('state', state), ('transition', str(skill.in_transition).lower()),
            ('phase_rad', f'{skill.phase:.6f}'),
            ('speed_command_m_s', '' if skill.speed_command is None
             else f'{skill.speed_command:.6g}'),
            ('perturbations_applied', str(self._perturbations_applied)),
            ('perturbations_refused', str(self._perturbations_refused)),
            ('changes_refused', str(self._refusals)),
            ('touchdowns_used', str(reset.used)), ('touchdowns_ignored', str(reset.ignored)),
            ('guard_trips', str(self._gen.recoveries + self._guard_resets)))
        status.values = [KeyValue(key=k, value=v) for k, v in values]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)


class RobotOutputs:
    """
    The robot's joints on ``joint_commands`` and in ros2_control's formats, for a CpgNode.

    Built from the start-up parameters by :meth:`from_parameters` (None without a robot
    map). Each tick, :meth:`publish` maps the network's state through the robot map
    (:mod:`cpg_gait.robot.robot_map`) and sends ``joint_commands`` (JointState), the positions on
    ``forward_commands_topic`` (Float64MultiArray) and, at ``trajectory_rate``, the gait's own
    future on ``trajectory_topic`` (JointTrajectory), all stamped with the tick's time.
    Nothing is published beyond a joint's limits: a saturated joint is logged (throttled
    WARN). The mathematics (map, saturation, limit-cycle check, look-ahead) is the core's.
    """

    def __init__(self, node, value):
        self._node = node
        try:
            self.robot = load_robot_map(value['robot_file'], node._network.names)
        except ConfigError as err:
            raise StartupError(f'cannot load the robot map: {err}') from None
        try:
            self.robot.check_gait(node._gen)
        except ConfigError as err:
            raise StartupError(f'the robot map refuses the start-up gait: {err}') from None
        self._names = list(self.robot.joint_names)
        self._commands = node.create_publisher(JointState, COMMANDS_TOPIC, QUEUE_DEPTH)
        self._forward = self._trajectory = None
        for name, msg_type in (('forward_commands_topic', Float64MultiArray),
                               ('trajectory_topic', JointTrajectory)):
            if not value[name]:
                continue
            try:
                publisher = node.create_publisher(msg_type, value[name], QUEUE_DEPTH)
            except InvalidTopicNameException as err:  # rclpy's reason without its caret
                reason = str(err).splitlines()[0].rstrip(':')
                raise StartupError(f'{name} {value[name]!r}: {reason}') from None
            if name == 'trajectory_topic':
                self._trajectory = publisher
            else:
                self._forward = publisher
        points = value['trajectory_points']
        horizon_ns = round(value['trajectory_horizon'] * 1e9)
        offsets_ns = [round(k * horizon_ns / (points - 1)) for k in range(points)]
        self._offsets = [ns * 1e-9 for ns in offsets_ns]
        self._durations = [Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
                           for ns in offsets_ns]
        self._period_ns = round(1e9 / value['trajectory_rate'])
        self._slot = None
        self._commands_layout = joint_state_layout(self._names)
        self._forward_layout = float64_array_layout(len(self._names))
        self._trajectory_msg = JointTrajectory(
            joint_names=self._names,
            points=[JointTrajectoryPoint(time_from_start=d) for d in self._durations])
        node._leg_model = self.robot.leg_model
        words = [f'{len(self._names)} joints {self._names} on {self._commands.topic_name}']
        if self._forward is not None:
            words.append(f'positions on {self._forward.topic_name}')
        if self._trajectory is not None:
            words.append(f'{points}-point trajectories over {horizon_ns * 1e-9:g} s at '
                         f'{value["trajectory_rate"]:g} Hz on {self._trajectory.topic_name}')
        node.get_logger().info(f'robot map {self.robot.name}: ' + ', '.join(words))

    @classmethod
    def from_parameters(cls, node, value):
        """Return the outputs the start-up parameters ask for, or None without a map."""
        if value['robot_file']:
            return cls(node, value)
        for name in ('forward_commands_topic', 'trajectory_topic'):
            if value[name]:
                raise StartupError(f'{name} {value[name]!r} needs a robot map (robot_file)')
        return None

    def refusal(self, omega=None, hip_amplitude=None):
        """Return why the robot map refuses the gait (ω [rad/s], A_h [rad]), or None."""
        try:
            self.robot.check_gait(self._node._gen, omega, hip_amplitude)
        except ConfigError as err:
            return f'the robot map refuses this gait: {err}'
        return None

    def _saturated(self, names):
        suffix = self._node._throttled('saturated')
        if suffix is not None:
            self._node.get_logger().warning(
                f'joint commands saturated at the robot map\'s limits: {", ".join(names)} '
                f'(a transient, e.g. after a perturbation){suffix}')

    def publish(self, stamp, now_ns, theta, dtheta):
        """
        Publish this tick's outputs for the network state (θ [rad], θ̇ [rad/s] lists).

        ``stamp`` is the tick's time as (sec, nanosec), ``now_ns`` the same in nanoseconds.
        """
        position, velocity, saturated = self.robot.map_lists(theta, dtheta)
        if saturated:
            self._saturated(saturated)
        self._commands.publish(self._commands_layout.pack(stamp, position, velocity))
        if self._forward is not None:
            self._forward.publish(self._forward_layout.pack(position))
        if self._trajectory is not None:
            # the first tick in each period of the clock: trajectory_rate on average, without
            # drift, through stalls and jumps of the clock
            slot = now_ns // self._period_ns
            if slot != self._slot:
                self._slot = slot
                self._publish_trajectory(stamp)

    def _publish_trajectory(self, stamp):
        theta, dtheta = self._node._skill.predict(self._offsets, unit='rad')
        msg = self._trajectory_msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
        for point, th, dth in zip(msg.points, theta.tolist(), dtheta.tolist()):
            point.positions, point.velocities, _ = self.robot.map_lists(th, dth)
        self._trajectory.publish(msg)


def _parse_options(argv):
    parser = argparse.ArgumentParser(
        prog=NODE_NAME, description='Publish hip and knee joint references of the coupled '
        'Rayleigh oscillator pattern generator (ROS arguments go after --ros-args).')
    parser.add_argument('--executor', choices=EXECUTORS, default='single',
                        help="'single' (SingleThreadedExecutor, default) or 'events' "
                        '(rclpy.experimental.EventsExecutor)')
    return parser.parse_args(remove_ros_args(argv)[1:])


class _Stopped(BaseException):
    """Raised by the stop signal handler during start-up (see :func:`main`)."""


class _Stop:
    """The stop signals (SIGINT, SIGTERM) that :func:`main` has received."""

    received = []
    #: Raise _Stopped from the handler (once): set while the node starts, before spinning.
    starting = False

    @classmethod
    def handler(cls, signum, frame):
        """Note the signal; during start-up raise _Stopped (once)."""
        cls.received.append(signum)
        if cls.starting:
            cls.starting = False
            raise _Stopped()


def main(args=None):
    """
    Run the node until SIGINT or SIGTERM; return the exit code (0, 1 at a bad start, 2).

    A signal at any moment from here on ends the node with 0 and no traceback. Both signals
    are only noted (by ``_Stop``, whose handler rclpy also calls once ``rclpy.init`` has
    installed its own, which shut the context down and wake the executor): the node is not
    created after one, and the spin loop ends on one. Nothing raises KeyboardInterrupt: one
    raised by a signal handler lands wherever the main thread is, which may be a weakref
    callback or a ``__del__`` that swallows it (seen: a node that then ignored the signal) or
    a half-made rclpy ``Task``. A SIGTERM before ``rclpy.init`` no longer kills the process
    (exit -15). An error of a node being created or a message being published on the context
    a signal has just shut down (``RCLError``) is the shutdown, not a failure.

    Start-up (the node's creation: its network file, its gait) may take long, and nothing
    there spins: while it runs, the first signal also raises ``_Stopped`` (not a
    KeyboardInterrupt: no one catches it by accident), which ends it at once; should it be
    swallowed all the same, the signal is still noted and the loop never starts. A node that
    finds another of its name already running (:attr:`CpgNode.failure`) exits with 1.
    """
    _Stop.received.clear()
    if threading.current_thread() is threading.main_thread():
        for stop in (signal.SIGINT, signal.SIGTERM):
            signal.signal(stop, _Stop.handler)
    node = None
    code = 0
    try:
        argv = list(sys.argv if args is None else args)
        try:
            options = _parse_options(argv)
            rclpy.init(args=argv)
        except Exception as err:  # noqa: B902 - rclpy's RCLInvalidROSArgsError and the like
            print(f'[ERROR] [{NODE_NAME}]: invalid arguments: {err}', file=sys.stderr)
            return 2
        _Stop.starting = not _Stop.received
        try:
            if not _Stop.received:
                if options.executor == 'events':
                    from rclpy.experimental import EventsExecutor
                    executor = EventsExecutor()
                else:
                    executor = SingleThreadedExecutor()
                node = CpgNode()
                executor.add_node(node)
                node.start()
        finally:
            _Stop.starting = False
        # The executor only serves callbacks (the ticker thread publishes). Every wait ends
        # within POLL_S: to see a failure of the ticker, and a signal (a wait with no timeout
        # could sleep on through rclpy's wake-up before the shutdown: SIGINT was seen ignored
        # for good on a stale /clock); EventsExecutor.spin() is unreliable besides.
        while node is not None and rclpy.ok() and not _Stop.received and not node.failure:
            executor.spin_once(timeout_sec=POLL_S)
            if node.ticker_error is not None:
                raise node.ticker_error
        if node is not None and node.failure and not _Stop.received:
            node.get_logger().error(node.failure)
            code = 1
    except (KeyboardInterrupt, ExternalShutdownException, _Stopped):
        pass
    except StartupError as err:
        get_logger(NODE_NAME).error(str(err))
        code = 1
    except Exception:  # noqa: B902 - see the docstring
        if rclpy.ok() and not _Stop.received:
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
