"""
The ROS 2 node ``cpg_node``: hip and knee joint references from the pattern generator.

A thin shell around :class:`~cpg_gait.core.pattern_generator.PatternGenerator`: a timer advances
the core to the node clock and publishes ``sensor_msgs/msg/JointState`` on ``joint_references``;
parameters change the gait while it runs; ``perturbation`` messages kick the oscillators, and
so does the service ``~/perturb``, which answers whether the kick was applied and why not.
The walking skill (:class:`~cpg_gait.robot.skill.GaitSkill`) adds the service ``~/walk``, the
``cmd_vel`` speed command, ``gait_phase``, touchdown phase resetting
(``touchdown/leg_a``, ``touchdown/leg_b``) and a 1 Hz status on ``/diagnostics``.
With a robot map (``robot_file``) :class:`~cpg_gait.ros.robot_outputs.RobotOutputs` also
publishes the robot's joints and the formats of ros2_control's forward_command_controller and
joint_trajectory_controller. All the mathematics is in the core, all the checks of what comes
in are in :mod:`cpg_gait.robot.inputs`.

:class:`CpgNode` is a composition of ports (:class:`~cpg_gait.ros.port.Port`), one module
each: :mod:`~cpg_gait.ros.parameters`, :mod:`~cpg_gait.ros.perturbation_port`,
:mod:`~cpg_gait.ros.robot_outputs`, :mod:`~cpg_gait.ros.skill_port`,
:mod:`~cpg_gait.ros.feedback_port` (with a robot map: ``joint_states``, ``imu``, ``odom``),
:mod:`~cpg_gait.ros.diagnostics_port` and :mod:`~cpg_gait.ros.single_instance`. The node itself
holds the core (generator, skill), the one lock and the ticking: it advances the core to the
clock and publishes ``joint_references``.

Units (REP 103): parameters and messages are in rad, rad/s, Hz and s. The network is
integrated in its own unit (degrees for the paper's preset, see ``config/hip_knee.yaml``)
and converted only here, at the boundary.

Run it with ``ros2 run cpg_gait cpg_node [--executor single|events] [--ros-args ...]``;
``--lifecycle`` runs it as a managed node (:mod:`cpg_gait.ros.lifecycle`).
"""

import argparse
import math
import signal
import sys
import threading

from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.kinematics import step_length
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import default_network_path
from cpg_gait.core.network import load_network
from cpg_gait.core.network import unit_factor
from cpg_gait.core.pattern_generator import DEFAULT_MAX_GAP
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.inputs import JOINT_COUNT
from cpg_gait.ros.clock_watch import ClockWatch
from cpg_gait.ros.clock_watch import HOLD
from cpg_gait.ros.clock_watch import REWIND
from cpg_gait.ros.diagnostics_port import DiagnosticsPort
from cpg_gait.ros.feedback_port import FeedbackPort
from cpg_gait.ros.message_layout import joint_state_layout
from cpg_gait.ros.parameters import ParameterPort
from cpg_gait.ros.parameters import reason
from cpg_gait.ros.perturbation_port import PerturbationPort
from cpg_gait.ros.port import QUEUE_DEPTH
from cpg_gait.ros.port import StartupError
from cpg_gait.ros.port import Throttle
from cpg_gait.ros.port import THROTTLE_S
from cpg_gait.ros.robot_outputs import RobotOutputs
from cpg_gait.ros.services import guard_responses
from cpg_gait.ros.single_instance import DUPLICATE_WINDOW_S  # noqa: F401 - re-exported
from cpg_gait.ros.single_instance import SingleInstance
from cpg_gait.ros.single_instance import TOKENLESS_S  # noqa: F401 - re-exported
from cpg_gait.ros.skill_port import SkillPort
from cpg_gait.ros.stacks import print_stacks_on_signal
from cpg_gait.ros.ticker import POLL_S
from cpg_gait.ros.ticker import Ticker
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

NODE_NAME = 'cpg_node'
OUTPUT_TOPIC = 'joint_references'
EXECUTORS = ('single', 'events')
#: /clock messages kept for the clock watch while the executor is busy (two sources at
#: 1 kHz each: 0.5 s).
CLOCK_QUEUE_DEPTH = 1000


def _with_queued(subscription, msg):
    """
    Return ``[msg]`` and the messages queued behind it on ``subscription``, oldest first.

    Taken here, not one callback each: an executor that turns slowly (rclpy's
    ``MultiThreadedExecutor`` served 40 to 100 of 1400 /clock messages a callback each) must
    not lose readings, and the clock watch needs them all. This is the
    executor's own take (rclpy's ``Executor._take_subscription``) on the same handle.
    """
    messages = [msg]
    try:
        with subscription.handle:
            while len(messages) < CLOCK_QUEUE_DEPTH:
                taken = subscription.handle.take_message(subscription.msg_type, False)
                if taken is None:
                    break
                messages.append(taken[0])
    except InvalidHandle:  # destroyed meanwhile (the node is going)
        pass
    return messages


def _max_gap(publish_rate):
    """Return the longest gap [s] between ticks the gait catches up on: beyond it, a stall."""
    return max(DEFAULT_MAX_GAP, 5.0 / publish_rate)


class CpgNode(Node):
    """
    The pattern generator as a node: parameters in, joint references out.

    Create it, add it to an executor, then call :meth:`start`, which starts the publishing
    thread (:class:`~cpg_gait.ros.ticker.Ticker`); the executor serves parameters, services and
    subscriptions, each callback with the node's lock. Raises :class:`StartupError` for a
    bad start-up parameter or network file (the node is destroyed first).

    The node holds the core (``_gen``, ``_skill``), the lock, the clock's bookkeeping and the
    ``joint_references`` publisher; every other interface is a port in :attr:`ports`, made in
    :meth:`_setup` (a new interface, such as the sensory feedback inputs, is one more port).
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
                               f'{reason(err, name)}') from None
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    # -- construction ----------------------------------------------------------------------

    def _setup(self):
        self._configure(self._declare())

    def _declare(self):
        """Make the node's bookkeeping and its parameters; return their start-up values."""
        self._gen = None
        self._robot = None
        self._leg_model = DEFAULT_MODEL
        self._lock = threading.RLock()  # the core is shared by the ticker and the executor
        self._ticker = None
        self._t0_ns = None
        self._last_tick_ns = None
        self._stale_ns = None  # the simulated time shown before the first new /clock
        self._recoveries = 0
        self._skipped_time = 0.0
        self._ticks = 0
        self._trip_t = None  # the gait's time [s] of the last guard trip
        self._clock_watch = ClockWatch()  # which /clock readings the gait follows
        self._watch_lock = threading.Lock()  # the executor feeds it, the ticker asks it
        self._said_back_and_forth = False
        # every /clock message goes to the watch, queued: a tick only samples the clock, and
        # rclpy's clock keeps one message, so a busy executor saw the earlier of two sources
        # run alone (a rewind to it: stamps 100.455 s, then 50.78 s). Best effort, as rclpy's.
        self._clock_readings = self.create_subscription(
            Clock, '/clock', self._on_clock_reading,
            QoSProfile(depth=CLOCK_QUEUE_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT),
            callback_group=MutuallyExclusiveCallbackGroup())
        self._guard_resets = 0
        self._throttled = Throttle()
        self._ros_time = self.get_clock().ros_time_is_active
        #: Why the node must stop (another node of its name was there first), or None.
        self.failure = None
        # changes refused, and the gait's time [s] of the last (it never goes back, as /clock)
        self._refusals, self._refusal_t = 0, None
        # First of all, so that another node of this name sees it with the name.
        self._single_instance = SingleInstance(self)
        # the services made by now, and again once configured: no answer to a client that
        # went away, which would stall the whole process (cpg_gait.ros.services)
        self.responses = guard_responses(self)
        # Before the declarations (its callbacks check start-up values as later changes).
        self._parameter_port = ParameterPort(self)
        self.ports = [self._single_instance, self._parameter_port]
        return self._parameter_port.declare()

    def _configure(self, value):
        """
        Load the network and the robot map, check the gait, make the publisher and the ports.

        From the parameter ``value``s; raises :class:`StartupError` naming a refusal.
        Publishes nothing: :meth:`start` starts the ticking.
        """
        self._setup_generator(value)
        self._to_rad = unit_factor(self._network.unit, 'rad')
        self._joint_names = list(value['joint_names'])
        self._layout = joint_state_layout(self._joint_names)
        self._rate = value['publish_rate']
        self._perturbation = PerturbationPort(self, value)
        self._robot = RobotOutputs.from_parameters(self, value)
        # before the skill, which takes its SensoryFeedback (None without a robot map)
        self._feedback_port = FeedbackPort.from_parameters(self, value)
        self._publisher = self.create_publisher(JointState, OUTPUT_TOPIC, QUEUE_DEPTH)
        self._skill_port = SkillPort(self, value)
        self._skill = self._skill_port.skill
        self._diagnostics = DiagnosticsPort(self)
        #: The node's ports, in the order they apply parameter changes and start.
        self.ports = [port for port in (
            self._single_instance, self._parameter_port, self._skill_port, self._perturbation,
            self._robot, self._feedback_port, self._diagnostics) if port is not None]
        self.responses.wrap_all()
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
        Start publishing (call after the node was added to its executor), then the ports.

        The single-instance port then looks, in the background for DUPLICATE_WINDOW_S, for
        another node of this fully-qualified name (:mod:`cpg_gait.ros.single_instance`).
        """
        self._ticker = Ticker(self, self._rate, self._tick, lock=self._lock)
        self._ticker.start()
        for port in self.ports:
            port.start()
        self.responses.wrap_all()

    @property
    def ticker_error(self):
        """Return the exception that stopped the publishing thread, or None."""
        return None if self._ticker is None else self._ticker.error

    def destroy_node(self):
        """Stop the publishing thread, then destroy the node as rclpy does."""
        if getattr(self, '_ticker', None) is not None:
            self._ticker.stop()
        for port in getattr(self, 'ports', ()):
            port.stop()
        return super().destroy_node()

    def _note_refusal(self):
        """Count a refused change and note when (a recent one makes the diagnostics WARN)."""
        self._refusals += 1
        self._refusal_t = self._gen.t

    # -- parameters ------------------------------------------------------------------------

    def set_parameters_atomically(self, parameter_list):
        """
        Set parameters as rclpy does; log a refusal with the very reason returned.

        The parameter services call this for every set (``set_parameters`` one parameter at a
        time): logged here, what the log says is what the caller got, whichever check refused
        (rclpy's descriptors: type, range, read-only; or the parameter port's on-set check).
        """
        # Under the lock from the on-set to the post-set callback: between them rclpy switches
        # the clock of a use_sim_time change, and a tick there would integrate across clocks.
        with self._lock:
            result = super().set_parameters_atomically(parameter_list)
        self._parameter_port.log_result(parameter_list, result)
        return result

    def apply_parameters(self, changed):
        """
        Apply the real changes ``{name: value}`` of accepted parameters (with the lock).

        In this order: the clock and the transition time (the rest uses both), the ports (the
        skill's cmd_vel_enabled decides what a gait change does), then the gait, the rate and
        the joint names. INFO lines are throttled per parameter (THROTTLE_S), each says how
        many were held back.
        """
        self._apply_clock(changed)
        for port in self.ports:
            port.apply_parameters(changed)
        self._apply_gait(changed)

    def _info(self, kind, text):
        suffix = self._throttled(f'set {kind}')
        if suffix is not None:
            self.get_logger().info(text + suffix)

    def _apply_clock(self, changed):
        """Re-base the gait on a new clock (use_sim_time); take a new transition_time."""
        clock = self.get_clock()
        if clock.ros_time_is_active != self._ros_time:
            # Brought to the old clock's now by the on-set check: on from the new clock's
            # now. The system clock's is at hand; a simulated clock shows the last /clock it
            # had (zero, or stale from its last use) until a new one comes: from that one.
            self._ros_time = clock.ros_time_is_active
            now_ns = clock.now().nanoseconds
            self._stale_ns = now_ns if self._ros_time else None
            with self._watch_lock:
                self._clock_watch = ClockWatch()
            self._t0_ns = None if self._ros_time else now_ns - round(self._gen.t * 1e9)
            self._last_tick_ns = None
            self._info('use_sim_time', f'use_sim_time {self._ros_time}: the gait goes on on '
                       f'the {"simulated (/clock)" if self._ros_time else "system"} clock')
        if 'transition_time' in changed:
            self._gen.transition_time = changed['transition_time']
            self._info('transition_time', f'transition_time {changed["transition_time"]:g} s')

    def _apply_gait(self, changed):
        """Take a new gait (omega, hip_amplitude), publish_rate or joint_names."""
        gait = 'omega' in changed or 'hip_amplitude' in changed
        if gait and self._skill_port.cmd_vel_enabled:
            self._info('gait', 'omega/hip_amplitude stored: cmd_vel sets the gait while '
                       'cmd_vel_enabled is true')
        elif gait:
            self._gen.retarget(self._parameter_port.pending_gait)  # resolved by the on-set check
            omega = self.get_parameter('omega').value
            self._info('gait', f'gait change to omega {omega:.4g} rad/s (hip period about '
                       f'{2.0 * math.pi / omega:.3f} s), {self._gait_words()}, over '
                       f'{self._gen.transition_time:g} s')
        if 'publish_rate' in changed:
            self._rate = changed['publish_rate']
            self._gen.max_gap = _max_gap(self._rate)
            # the next tick is one new period after the last one: at once if that has passed
            if self._ticker is not None:  # none while a managed node is inactive
                self._ticker.set_rate(self._rate)
            self._info('publish_rate', f'publish_rate {self._rate:g} Hz')
        if 'joint_names' in changed:
            self._joint_names = list(changed['joint_names'])
            self._layout = joint_state_layout(self._joint_names)
            self._info('joint_names', f'joint_names {self._joint_names}')

    # -- publishing ------------------------------------------------------------------------

    def _advance(self):
        """Advance the core to the clock's now; return that now (None before sim time)."""
        now = self.get_clock().now()
        now_ns = now.nanoseconds
        if now_ns == 0 or now_ns == self._stale_ns:
            return None  # simulated time before the first (new) /clock message
        self._stale_ns = None
        gen = self._gen
        if self._ros_time and not self._follow_clock(now_ns):
            return None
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
        self._skill.advance_to(elapsed)   # the feedback sets the rate first
        if gen.skipped_time != self._skipped_time:
            suffix = self._throttled('stalled')
            if suffix is not None:
                self.get_logger().warning(
                    f'stalled: {gen.skipped_time - self._skipped_time:.3f} s of the gait '
                    f'skipped (a gap longer than {gen.max_gap:g} s is not caught up){suffix}')
                self._skipped_time = gen.skipped_time
        if gen.recoveries != self._recoveries:
            self._recoveries = gen.recoveries
            self._trip_t = gen.t
            self.get_logger().error(
                'the pattern generator left its bounds and was put back on the limit cycle '
                f'({gen.recoveries} times so far)', throttle_duration_sec=THROTTLE_S)
        return now

    def _on_clock_reading(self, msg):
        """Feed this /clock message and every one queued behind it to the watch, in order."""
        readings = _with_queued(self._clock_readings, msg)
        if self.get_clock().ros_time_is_active:
            with self._watch_lock:
                for reading in readings:
                    self._clock_watch.reading(reading.clock.sec * 10**9 + reading.clock.nanosec)

    def _follow_clock(self, now_ns):
        """
        Return False to hold on a /clock reading the gait must not follow (ClockWatch).

        A rewind (an earlier timeline that runs on alone) re-bases the gait on it. A clock that
        goes back and forth (two /clock sources) is said once, at ERROR; the gait follows the
        later time and holds on the earlier readings.
        """
        with self._watch_lock:
            watch = self._clock_watch
            decision, back_ns = watch.tick(now_ns)
        if watch.back_and_forth >= 2 and not self._said_back_and_forth:
            self._said_back_and_forth = True
            self.get_logger().error(
                '/clock goes back and forth (two /clock sources?): the gait follows the '
                'latest time and holds on the earlier readings; its output does not jump')
        if decision == HOLD:
            return False
        if decision == REWIND:
            self._t0_ns = now_ns - round(self._gen.t * 1e9)
            suffix = self._throttled('clock back')
            if suffix is not None:
                self.get_logger().warning(
                    f'clock jumped back by {back_ns * 1e-9:.6g} s: re-based, the gait '
                    f'continues from where it was{suffix}')
        return True

    def _tick(self):
        """Advance the core to the clock's now and publish the references."""
        now = self._advance()
        if now is None:
            return
        self._last_tick_ns = now_ns = now.nanoseconds
        self._ticks += 1
        self._skill_port.watch(now_ns)
        gen = self._gen
        position, velocity = self._skill.output_in('rad')
        if not all(math.isfinite(v) for v in position + velocity):
            self.get_logger().error(
                f'non-finite joint references {position} {velocity}: the pattern generator '
                'is reset to the limit cycle')
            gen.reset('limit-cycle')
            self._trip_t = gen.t
            self._guard_resets += 1
            position, velocity = self._skill.output_in('rad')
        # serialized once, refilled in place (cpg_gait.ros.message_layout)
        stamp = divmod(now_ns, 1_000_000_000)
        self._publisher.publish(self._layout.pack(stamp, position, velocity))
        self._skill_port.publish_phase(gen.phase)
        if self._robot is not None:
            self._robot.publish(stamp, now_ns, position, velocity)


def _parse_options(argv):
    parser = argparse.ArgumentParser(
        prog=NODE_NAME, description='Publish hip and knee joint references of the coupled '
        'Rayleigh oscillator pattern generator (ROS arguments go after --ros-args).')
    parser.add_argument('--executor', choices=EXECUTORS, default='single',
                        help="'single' (SingleThreadedExecutor, default) or 'events' "
                        '(rclpy.experimental.EventsExecutor)')
    parser.add_argument('--lifecycle', action='store_true',
                        help='a managed (lifecycle) node: starts unconfigured, configure, '
                        'activate, deactivate, cleanup, shutdown over ~/change_state')
    options = parser.parse_args(remove_ros_args(argv)[1:])
    if options.lifecycle and options.executor != 'single':
        # its deactivate stands in a coroutine, which the EventsExecutor does not resume
        parser.error('--lifecycle runs on the single-threaded executor (--executor single)')
    return options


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
    are only noted (by ``_Stop``): the node is not created after one, and the spin loop ends on
    one within POLL_S; the context is shut down here, once the loop has ended. rclpy installs
    no handler of its own (``SignalHandlerOptions.NO``): its handler shut the context down at
    once, so a signal while the executor was being made failed the executor's ``__init__``
    half-way, and its ``__del__`` printed a traceback at exit (masking the signals in this
    thread would not close that window: the process's other threads take them). Nothing
    raises KeyboardInterrupt: one raised by a signal handler lands wherever the main thread
    is, which may be a weakref callback or a ``__del__`` that swallows it (a node that then
    ignored the signal) or a half-made rclpy ``Task``. A SIGTERM before ``rclpy.init`` does not
    kill the process (exit -15). An error after a signal (``RCLError`` of a context being shut
    down) is the shutdown, not a failure.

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
        print_stacks_on_signal()
    node = None
    code = 0
    try:
        argv = list(sys.argv if args is None else args)
        try:
            options = _parse_options(argv)
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as err:  # noqa: B902 - rclpy's RCLInvalidROSArgsError and the like
            print(f'[ERROR] [{NODE_NAME}]: invalid arguments: {err}', file=sys.stderr)
            return 2
        # The executor is made before the window in which a signal raises: one interrupted
        # half-way through its __init__ prints a traceback from its __del__.
        executor = _make_executor(options)
        _Stop.starting = not _Stop.received
        try:
            if not _Stop.received:
                node = _make_node(options)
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
            getattr(node, 'stop', lambda: None)()  # a managed node's waits end
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def _make_executor(options):
    """Return the executor for the command-line ``options``."""
    if options.executor == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def _make_node(options):
    """Return the node for the command-line ``options``."""
    if options.lifecycle:
        from cpg_gait.ros.lifecycle import CpgLifecycleNode
        return CpgLifecycleNode()
    return CpgNode()


if __name__ == '__main__':
    sys.exit(main())
