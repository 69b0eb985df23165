"""
The ROS 2 node ``cpg_node``: hip and knee joint references from the pattern generator.

A thin shell around :class:`~cpg_gait.pattern_generator.PatternGenerator`: a timer advances the
core to the node clock and publishes ``sensor_msgs/msg/JointState`` on ``joint_references``;
parameters change the gait while it runs; ``perturbation`` messages kick the oscillators.
With a robot map (``robot_file``) :class:`RobotOutputs` also publishes the robot's joints and
the formats of ros2_control's forward_command_controller and joint_trajectory_controller.
All the mathematics is in the core, all the checks of what comes in are in
:mod:`cpg_gait.inputs`.

Units (REP 103): parameters and messages are in rad, rad/s, Hz and s. The network is
integrated in its own unit (degrees for the paper's preset, see ``config/hip_knee.yaml``)
and converted only here, at the boundary.

Run it with ``ros2 run cpg_gait cpg_node [--executor single|events] [--ros-args ...]``.
"""

import argparse
import math
import signal
import sys
import threading
import time

from builtin_interfaces.msg import Duration
from cpg_gait.inputs import check_parameter
from cpg_gait.inputs import InputError
from cpg_gait.inputs import JOINT_COUNT
from cpg_gait.inputs import PARAMETERS
from cpg_gait.inputs import parse_perturbation
from cpg_gait.inputs import SPECS
from cpg_gait.kinematics import DEFAULT_MODEL
from cpg_gait.kinematics import step_length
from cpg_gait.network import ConfigError
from cpg_gait.network import default_network_path
from cpg_gait.network import load_network
from cpg_gait.network import unit_factor
from cpg_gait.pattern_generator import PatternGenerator
from cpg_gait.robot_map import load_robot_map
from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import IntegerRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import InvalidParameterValueException
from rclpy.exceptions import InvalidTopicNameException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

NODE_NAME = 'cpg_node'
OUTPUT_TOPIC = 'joint_references'
PERTURBATION_TOPIC = 'perturbation'
#: The robot's joints (with a robot map), published in the same tick as OUTPUT_TOPIC.
COMMANDS_TOPIC = 'joint_commands'
QUEUE_DEPTH = 10
#: Minimum interval [s] between two log lines of the same kind of refusal.
THROTTLE_S = 1.0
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
    """Return the ``ParameterDescriptor`` of a :class:`~cpg_gait.inputs.ParameterSpec`."""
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
    """Return the reason of an rclpy parameter exception without its wrapping."""
    text = str(error)
    if text.endswith(f': {name}'):
        text = text[:-len(name) - 2]
    marker = 'Reason: '
    return text[text.index(marker) + len(marker):] if marker in text else text


def _degrees(angle_rad):
    return math.degrees(angle_rad)


class CpgNode(Node):
    """
    The pattern generator as a node: parameters in, joint references out.

    Create it, add it to an executor, then call :meth:`start` (the timer is created after
    ``add_node``, which the EventsExecutor needs). Raises :class:`StartupError` for a bad
    start-up parameter or network file (the node is destroyed first).
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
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
        self._timer = None
        self._t0_ns = None
        self._recoveries = 0
        self._refusal = None
        self._throttle = {}  # kind of log line -> (time of the last one, lines held back)
        # Registered before the declarations, so that start-up values (-p, --params-file)
        # are checked exactly as later changes are.
        self.add_pre_set_parameters_callback(self._warn_refusals)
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
        self._to_network = unit_factor('rad', self._network.unit)
        try:
            self._gen = PatternGenerator(
                self._network, omega=value['omega'],
                hip_amplitude=value['hip_amplitude'] * self._to_network,
                dt=value['integration_step'], transition_time=value['transition_time'],
                start='limit-cycle')
        except ConfigError as err:
            raise StartupError(f'the pattern generator refuses the start-up gait: {err}') \
                from None
        self._joint_names = list(value['joint_names'])
        self._perturbation_enabled = value['perturbation_enabled']
        self._max_position = value['max_perturbation_position']
        self._max_velocity = value['max_perturbation_velocity']
        self._rate = value['publish_rate']
        self._robot = RobotOutputs.from_parameters(self, value)

        self._publisher = self.create_publisher(JointState, OUTPUT_TOPIC, QUEUE_DEPTH)
        self._subscription = self.create_subscription(
            JointState, PERTURBATION_TOPIC, self._on_perturbation, QUEUE_DEPTH)
        self.get_logger().info(
            f'gait: omega {self._gen.omega:.4g} rad/s (hip period about '
            f'{2.0 * math.pi / self._gen.omega:.3f} s), {self._gait_words()}, '
            f'{self._rate:g} Hz on {self._publisher.topic_name}, network '
            f'{self._network_path} (integrated in {self._network.unit}, published in rad), '
            f'joints {self._joint_names}')

    def _gait_words(self, hip_amplitude_rad=None):
        amplitude = (self.get_parameter('hip_amplitude').value if hip_amplitude_rad is None
                     else hip_amplitude_rad)
        return (f'hip amplitude {_degrees(amplitude):.2f} deg ({amplitude:.4f} rad), '
                f'step length {step_length(amplitude, model=self._leg_model):.3f} m')

    def start(self):
        """Create the publishing timer (call after the node was added to its executor)."""
        self._make_timer()

    def _make_timer(self):
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self._rate, self._tick)

    # -- parameters ------------------------------------------------------------------------

    def _warn_refusals(self, parameters):
        """
        Log a WARN for each change that will be refused (pre-set callback); change nothing.

        rclpy applies the descriptors (type, range, read-only) before the on-set callback and
        refuses with its own reason without calling it: the warning is logged here, where
        every requested change passes. The core's refusals are logged by the on-set callback.
        """
        for parameter in parameters:
            if parameter.name not in SPECS:
                continue
            if SPECS[parameter.name].read_only:
                reason = f'{parameter.name} is read-only (set it at start-up)'
            else:
                try:
                    check_parameter(parameter.name, parameter.value)
                    continue
                except InputError as err:
                    reason = str(err)
            self.get_logger().warning(f'parameter change refused: {reason}')
        return parameters

    def _check_parameters(self, parameters):
        """Validate a set of parameters as a whole (on-set callback); change nothing."""
        own = {p.name: p.value for p in parameters if p.name in SPECS}
        try:
            for name, value in own.items():
                check_parameter(name, value)
        except InputError as err:  # already logged by _warn_refusals (or at start-up)
            self._refusal = str(err)
            return SetParametersResult(successful=False, reason=str(err))
        if self._gen is not None and ('omega' in own or 'hip_amplitude' in own):
            try:
                self._gen.check_target(omega=own.get('omega'),
                                       hip_amplitude=own.get('hip_amplitude'), unit='rad')
            except ConfigError as err:
                reason = f'the pattern generator refuses this gait: {err}'
                self.get_logger().warning(f'parameter change refused: {reason}')
                return SetParametersResult(successful=False, reason=reason)
            reason = None if self._robot is None else self._robot.refusal(
                own.get('omega'), own.get('hip_amplitude'))
            if reason:
                self.get_logger().warning(f'parameter change refused: {reason}')
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        """Apply accepted parameters (post-set callback); nothing to do while declaring."""
        if self._gen is None:
            return
        changed = {p.name: p.value for p in parameters}
        log = self.get_logger()
        if 'use_sim_time' in changed:
            self._t0_ns = None  # re-base on the next tick: the gait continues, no jump
            log.info(f'use_sim_time {changed["use_sim_time"]}: clock re-based')
        if 'transition_time' in changed:
            self._gen.transition_time = changed['transition_time']
            log.info(f'transition_time {changed["transition_time"]:g} s')
        target = {k: changed[k] for k in ('omega', 'hip_amplitude') if k in changed}
        if target:
            try:
                self._gen.set_target(unit='rad', **target)
            except ConfigError as err:  # checked in _check_parameters: should not happen
                log.error(f'gait change failed after it was accepted: {err}')
            else:
                omega = self.get_parameter('omega').value
                log.info(
                    f'gait change to omega {omega:.4g} rad/s (hip period about '
                    f'{2.0 * math.pi / omega:.3f} s), {self._gait_words()}, over '
                    f'{self._gen.transition_time:g} s')
        if 'publish_rate' in changed:
            self._rate = changed['publish_rate']
            self._make_timer()
            log.info(f'publish_rate {self._rate:g} Hz')
        if 'joint_names' in changed:
            self._joint_names = list(changed['joint_names'])
            log.info(f'joint_names {self._joint_names}')
        if 'perturbation_enabled' in changed:
            self._perturbation_enabled = changed['perturbation_enabled']
            log.info(f'perturbation_enabled {self._perturbation_enabled}')
        if 'max_perturbation_position' in changed:
            self._max_position = changed['max_perturbation_position']
            log.info(f'max_perturbation_position {self._max_position:g} rad')
        if 'max_perturbation_velocity' in changed:
            self._max_velocity = changed['max_perturbation_velocity']
            log.info(f'max_perturbation_velocity {self._max_velocity:g} rad/s')

    # -- publishing ------------------------------------------------------------------------

    def _tick(self):
        """Advance the core to the clock's now and publish the references."""
        now = self.get_clock().now()
        now_ns = now.nanoseconds
        if now_ns == 0:
            return  # simulated time before the first /clock message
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
        if gen.recoveries != self._recoveries:
            self._recoveries = gen.recoveries
            self.get_logger().error(
                'the pattern generator left its bounds and was put back on the limit cycle '
                f'({gen.recoveries} times so far)', throttle_duration_sec=THROTTLE_S)
        theta, dtheta = gen.state_in('rad')
        position, velocity = theta.tolist(), dtheta.tolist()
        if not all(math.isfinite(v) for v in position + velocity):
            self.get_logger().error(
                f'non-finite joint references {position} {velocity}: the pattern generator '
                'is reset to the limit cycle')
            gen.reset('limit-cycle')
            theta, dtheta = gen.state_in('rad')
            position, velocity = theta.tolist(), dtheta.tolist()
        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = self._joint_names
        msg.position = position
        msg.velocity = velocity
        self._publisher.publish(msg)
        if self._robot is not None:
            self._robot.publish(msg.header.stamp, now_ns, position, velocity)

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

    def _on_perturbation(self, msg):
        """Apply a perturbation message whole, or refuse it whole."""
        if not self._perturbation_enabled:
            suffix = self._throttled('disabled')
            if suffix is not None:
                self.get_logger().warning(
                    f'perturbation refused: perturbation_enabled is false{suffix}')
            return
        try:
            kicks = parse_perturbation(msg.name, msg.position, msg.velocity,
                                       self._joint_names, self._max_position,
                                       self._max_velocity)
        except InputError as err:
            suffix = self._throttled('refused')
            if suffix is not None:
                self.get_logger().warning(f'perturbation refused: {err}{suffix}')
            return
        for index, dtheta, ddtheta in kicks:
            self._gen.perturb(self._network.names[index], dtheta, ddtheta, unit='rad')
        suffix = self._throttled('applied') if kicks else None
        if suffix is not None:
            words = ', '.join(f'{self._joint_names[i]} {p:+.4g} rad {v:+.4g} rad/s'
                              for i, p, v in kicks)
            self.get_logger().info(
                f'perturbation applied at t = {self._gen.t:.3f} s: {words}{suffix}')


class RobotOutputs:
    """
    The robot's joints on ``joint_commands`` and in ros2_control's formats, for a CpgNode.

    Built from the start-up parameters by :meth:`from_parameters` (None without a robot
    map). Each tick, :meth:`publish` maps the network's state through the robot map
    (:mod:`cpg_gait.robot_map`) and sends ``joint_commands`` (JointState), the positions on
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
        self._command_msg = JointState(name=self._names)
        self._forward_msg = Float64MultiArray()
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
        """Publish this tick's outputs for the network state (θ [rad], θ̇ [rad/s] lists)."""
        position, velocity, saturated = self.robot.map_lists(theta, dtheta)
        if saturated:
            self._saturated(saturated)
        # the messages are reused: publish serialises them at once, and the names are set
        # (and checked by rclpy) only once
        msg = self._command_msg
        msg.header.stamp = stamp
        msg.position = position
        msg.velocity = velocity
        self._commands.publish(msg)
        if self._forward is not None:
            self._forward_msg.data = position
            self._forward.publish(self._forward_msg)
        if self._trajectory is not None:
            # the first tick in each period of the clock: trajectory_rate on average, without
            # drift, through stalls and jumps of the clock
            slot = now_ns // self._period_ns
            if slot != self._slot:
                self._slot = slot
                self._publish_trajectory(stamp)

    def _publish_trajectory(self, stamp):
        theta, dtheta = self._node._gen.predict(self._offsets, unit='rad')
        msg = self._trajectory_msg
        msg.header.stamp = stamp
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


class _Stop:
    """The stop signals (SIGINT, SIGTERM) that :func:`main` has received."""

    received = []

    @classmethod
    def handler(cls, signum, frame):
        cls.received.append(signum)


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
        if not _Stop.received:
            if options.executor == 'events':
                from rclpy.experimental import EventsExecutor
                executor = EventsExecutor()
            else:
                executor = SingleThreadedExecutor()
            node = CpgNode()
            executor.add_node(node)
            node.start()
            # EventsExecutor.spin() is unreliable here (platform notes): poll spin_once.
            timeout = 0.1 if options.executor == 'events' else None
            while rclpy.ok() and not _Stop.received:
                executor.spin_once(timeout_sec=timeout)
    except (KeyboardInterrupt, ExternalShutdownException):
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
