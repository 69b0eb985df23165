"""
The ROS 2 node ``walker_sim``: dm_control's walker in MuJoCo as a robot on DDS.

A thin shell around :class:`~cpg_gait.walker.body.WalkerSim`: it takes the robot map's joint
commands (``sensor_msgs/JointState`` on ``joint_commands``, the map ``walker``'s order), holds
the last one with the acceleration its velocities imply over the commands' stamps
(:class:`~cpg_gait.walker.body.CommandHold`, for the swing leg's inverse dynamics, as
``cpg_sim walk`` holds them), steps the body at 1 kHz of simulated time,
``real_time_factor`` × wall time, and publishes

* ``/clock`` (``rosgraph_msgs/Clock``): the simulated time, every step, so that a node with
  ``use_sim_time`` (``cpg_node -p robot_file:=walker -p use_sim_time:=true``) runs on it;
* ``joint_states`` (``sensor_msgs/JointState``): measured positions, velocities and applied
  torques (effort), map order;
* ``touchdown/leg_a``, ``touchdown/leg_b`` (``std_msgs/Bool``): true while the leg is loaded
  (leg B is the right leg), published on every change and with the states;
* ``odom`` (``nav_msgs/Odometry``): the torso in the plane (x forward, z up, pitch about y);
* ``imu`` (``sensor_msgs/Imu``, frame ``torso``, with the states): the torso's orientation
  (its pitch about +y, + forward, as odom's), angular velocity and linear acceleration (the
  specific force, +9.81 m/s² up at rest) in the torso's frame, from the model
  (:mod:`cpg_gait.walker.imu`): what ``cpg_node``'s feedback takes;
* ``robot_description`` (``std_msgs/String``, transient local, once at start): the URDF the
  robot map names (``config/urdf/walker.urdf``, generated from the same MJCF by
  ``cpg_sim urdf``), as ``robot_state_publisher`` takes it;
* ``/tf`` (``tf2_msgs/TFMessage``): the torso in ``odom``, with the states, when tf2_msgs is
  installed (a full ROS install; the PyPI wheels here have none).

Before the first command the body waits in the air and time runs; the first command puts it
at that pose in its mode's start (on the ground for ``boom`` and ``free``). Parameters
(read-only): ``mode`` hung|boom|free (default boom), ``real_time_factor`` (default 1),
``state_rate`` [Hz of simulated time] for joint_states, odom and imu (default 200),
``controller_file`` (default the package's ``walker_controller.yaml``).

A command beyond the map's position or velocity limits is clipped to them, with a throttled
WARN naming the joint. A second ``walker_sim`` of the same fully-qualified name exits with
one ERROR line (:mod:`cpg_gait.ros.single_instance`, ``cpg_node``'s rule); another node that
publishes ``/clock`` besides this one is named in a WARN, once for each new set.
"""

import math
import signal
import sys
import threading
import time

from cpg_gait.core.network import ConfigError
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.ros.single_instance import SingleInstance
from cpg_gait.ros.stacks import print_stacks_on_signal
from cpg_gait.walker.body import CommandHold, load_controller, MODES, TIMESTEP
from cpg_gait.walker.body import WalkerSim
from cpg_gait.walker.imu import torso_imu
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_msgs.msg import String
try:  # a full ROS install has it; the PyPI wheels do not
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the installation
    TFMessage = None

NODE_NAME = 'walker_sim'
MAX_STEPS_PER_TICK = 100  # a stalled process skips simulated time rather than spiral
MAX_REAL_TIME_FACTOR = 100.0
THROTTLE_S = 1.0
#: Interval [s, steady] of the look for other publishers of /clock.
CLOCK_SOURCES_S = 1.0


class StartupError(Exception):
    """A parameter or file that keeps the node from starting; the message names it."""


def _stamp(seconds):
    return Time(nanoseconds=int(round(seconds * 1e9))).to_msg()


class WalkerSimNode(Node):
    """The walker on DDS (see the module docstring)."""

    def __init__(self):
        super().__init__(NODE_NAME)
        #: Why the node must stop (another node of its name was there first), or None.
        self.failure = None
        # First of all, so that another node of this name sees it with the name.
        self._instance = SingleInstance(
            self, on_duplicate=self._stop_for,
            what='two simulations would publish /clock and drive the robot')
        read_only = ParameterDescriptor(read_only=True)
        mode = self.declare_parameter('mode', 'boom', read_only).value
        rtf = self.declare_parameter('real_time_factor', 1.0, read_only).value
        rate = self.declare_parameter('state_rate', 200.0, read_only).value
        controller_file = self.declare_parameter('controller_file', '', read_only).value
        if mode not in MODES:
            raise StartupError(f'mode must be one of {", ".join(MODES)}, got {mode!r}')
        for name, value, high in (('real_time_factor', rtf, MAX_REAL_TIME_FACTOR),
                                  ('state_rate', rate, 1.0 / TIMESTEP)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or not 0 < value <= high:
                raise StartupError(f'{name} must be a number in (0, {high:g}], got {value!r}')
        try:
            self.robot = load_robot_map('walker')
            controller = load_controller(controller_file or None, mode=mode)
            self.sim = WalkerSim(self.robot, controller, mode)
        except ConfigError as err:
            raise StartupError(str(err)) from None
        self.rtf = float(rtf)
        self._state_every = max(1, int(round(1.0 / (rate * TIMESTEP))))
        self._names = list(self.robot.joint_names)
        self._hold = None   # the last command (CommandHold); None before the first
        self._stamp_ns = None   # its header stamp
        self._steps = 0
        self._t = 0.0  # simulated time [s]
        self._t0 = 0.0  # simulated time at the body's reset
        self._loaded = {'leg_a': None, 'leg_b': None}
        self._last_warning = -math.inf
        self._clock_pub = self.create_publisher(ClockMsg, '/clock', 10)
        self._state_pub = self.create_publisher(JointState, 'joint_states', 10)
        self._odom_pub = self.create_publisher(Odometry, 'odom', 10)
        self._imu_pub = self.create_publisher(Imu, 'imu', 10)
        self._touch_pub = {leg: self.create_publisher(Bool, f'touchdown/{leg}', 10)
                           for leg in self._loaded}
        self.create_subscription(JointState, 'joint_commands', self._on_command, 10)
        self._tf_pub = (self.create_publisher(TFMessage, '/tf', 100)
                        if TFMessage is not None else None)
        self._description_pub = None
        if self.robot.urdf is not None:
            try:
                description = self.robot.urdf.read_text()
            except OSError as err:
                raise StartupError(f'cannot read the URDF {str(self.robot.urdf)!r} of the '
                                   f'robot map: {err.strerror}') from None
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._description_pub = self.create_publisher(String, 'robot_description',
                                                          latched)
            self._description_pub.publish(String(data=description))
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._start = None
        self._timer = None

    def start(self):
        """Start the wall-clock timer that steps the simulation; look for another of its name."""
        self._start = time.monotonic()
        self._timer = self.create_timer(TIMESTEP, self._tick, clock=self._wall)
        self._instance.start()
        self._clock_sources = ()
        self._clock_timer = self.create_timer(CLOCK_SOURCES_S, self._look_at_clock_sources,
                                              clock=self._wall)

    def _stop_for(self, reason):
        """Stop stepping; :func:`main` logs ``reason`` and exits with 1."""
        self.failure = reason
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None

    def _look_at_clock_sources(self):
        """WARN once for each new set of other nodes that publish /clock too."""
        me = (self.get_name(), self.get_namespace())
        others = tuple(sorted({
            (info.node_namespace.rstrip('/') + '/' + info.node_name)
            for info in self.get_publishers_info_by_topic('/clock')
            # a publisher whose node discovery has not named yet is named on a later look
            if (info.node_name, info.node_namespace) != me
            and info.node_name != '_NODE_NAME_UNKNOWN_'}))
        if others and others != self._clock_sources:
            self.get_logger().warning(
                f'/clock has other publishers besides this simulation: {list(others)}; a '
                'node on sim time sees two clocks (its time goes back and forth)')
        self._clock_sources = others

    def _warn(self, text):
        now = time.monotonic()
        if now - self._last_warning >= THROTTLE_S:
            self._last_warning = now
            self.get_logger().warning(text)

    def _on_command(self, msg):
        if list(msg.name) != self._names:
            self._warn(f'joint_commands refused: names {list(msg.name)} are not the map '
                       f'of the map walker {self._names}')
            return
        q = np.array(msg.position, float)
        dq = np.array(msg.velocity, float) if len(msg.velocity) else np.zeros(len(q))
        if q.shape != (len(self._names),) or dq.shape != q.shape \
                or not (np.isfinite(q).all() and np.isfinite(dq).all()):
            self._warn('joint_commands refused: positions and velocities must be '
                       f'{len(self._names)} finite numbers each')
            return
        outside = (q < self.robot.lower) | (q > self.robot.upper)
        fast = np.abs(dq) > self.robot.velocity_limit
        if outside.any() or fast.any():
            j = int(np.argmax(outside | fast))
            what = (f'position {q[j]:.6g} rad outside [{self.robot.lower[j]:.4g}, '
                    f'{self.robot.upper[j]:.4g}]' if outside[j] else
                    f'velocity {dq[j]:.6g} rad/s beyond +-{self.robot.velocity_limit[j]:.4g}')
            self._warn(f'joint_commands clipped to the limits of the map walker: '
                       f'{self._names[j]} {what} ({int(outside.sum() + fast.sum())} values '
                       'beyond their limits)')
            q = np.clip(q, self.robot.lower, self.robot.upper)
            dq = np.clip(dq, -self.robot.velocity_limit, self.robot.velocity_limit)
        q = self.sim.command_for(q)
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._hold is None:
            self.sim.reset(q)
            self._t0 = self._t - self.sim.t  # the body's clock starts at 0 on reset
            self._hold = CommandHold(q, dq)
            self.get_logger().info(f'first command at {self._t:.3f} s: the walker starts '
                                   f'({self.sim.mode})')
        # the acceleration over the commands' own interval (their stamps: the sender's
        # clock), none for unstamped ones or a stamp that does not move on
        interval = ((stamp_ns - self._stamp_ns) * 1e-9
                    if stamp_ns and self._stamp_ns and stamp_ns > self._stamp_ns else 0.0)
        self._stamp_ns = stamp_ns
        self._hold.receive(q, dq, interval, self.sim.t)

    def _tick(self):
        target = self.rtf * (time.monotonic() - self._start)
        steps = 0
        while self._t + 0.5 * TIMESTEP < target and steps < MAX_STEPS_PER_TICK:
            hold = self._hold
            if hold is not None:
                self.sim.step(hold.q, hold.dq, hold.acceleration(self.sim.t))
                self._t = self._t0 + self.sim.t
            else:
                self._t += TIMESTEP
            self._steps += 1
            steps += 1
            self._clock_pub.publish(ClockMsg(clock=_stamp(self._t)))
            if hold is not None:
                self._publish_touchdowns(False)
                if self._steps % self._state_every == 0:
                    self._publish_states()
        if steps == MAX_STEPS_PER_TICK:  # behind: drop the backlog, keep the rate
            self._start = time.monotonic() - self._t / self.rtf

    def _publish_touchdowns(self, always):
        for leg in self._loaded:
            loaded = self.sim.loaded(leg)
            if always or loaded != self._loaded[leg]:
                self._loaded[leg] = loaded
                self._touch_pub[leg].publish(Bool(data=bool(loaded)))

    def _publish_states(self):
        stamp = _stamp(self._t)
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = self._names
        msg.position = self.sim.positions.tolist()
        msg.velocity = self.sim.velocities.tolist()
        msg.effort = self.sim.last_torque.tolist()
        self._state_pub.publish(msg)
        x, z, pitch, vx, vz, rate = self.sim.torso()
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = 'odom'
        odom.child_frame_id = 'torso'
        odom.pose.pose.position.x = x
        odom.pose.pose.position.z = z
        odom.pose.pose.orientation.y = math.sin(0.5 * pitch)
        odom.pose.pose.orientation.w = math.cos(0.5 * pitch)
        odom.twist.twist.linear.x = vx
        odom.twist.twist.linear.z = vz
        odom.twist.twist.angular.y = rate
        self._odom_pub.publish(odom)
        self._publish_imu(stamp)
        if self._tf_pub is not None:
            tf = TransformStamped()
            tf.header = odom.header
            tf.child_frame_id = odom.child_frame_id
            tf.transform.translation.x = x
            tf.transform.translation.z = z
            tf.transform.rotation = odom.pose.pose.orientation
            self._tf_pub.publish(TFMessage(transforms=[tf]))
        self._publish_touchdowns(True)

    def _publish_imu(self, stamp):
        """Publish the torso's IMU (:func:`~cpg_gait.walker.imu.torso_imu`), frame torso."""
        quaternion, angular, linear = torso_imu(self.sim)
        imu = Imu()
        imu.header.stamp = stamp
        imu.header.frame_id = 'torso'
        o = imu.orientation
        o.x, o.y, o.z, o.w = quaternion
        w = imu.angular_velocity
        w.x, w.y, w.z = angular
        a = imu.linear_acceleration
        a.x, a.y, a.z = linear
        self._imu_pub.publish(imu)


class _Stop:
    """The stop signals (SIGINT, SIGTERM) that :func:`main` has received."""

    received = []

    @classmethod
    def handler(cls, signum, frame):
        """Note the signal: the spin loop ends on it."""
        cls.received.append(signum)


def main(args=None):
    """Run the node until SIGINT or SIGTERM; return 0, 1 at a bad start, 2 for bad arguments."""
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
            # no rclpy handler: it shut the context down under an executor being made (a
            # traceback at exit); the loop ends on _Stop within 0.1 s (cpg_gait.ros.node.main)
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as err:  # noqa: B902 - rclpy's RCLInvalidROSArgsError and the like
            print(f'[ERROR] [{NODE_NAME}]: invalid arguments: {err}', file=sys.stderr)
            return 2
        if not _Stop.received:
            executor = SingleThreadedExecutor()
            node = WalkerSimNode()
            executor.add_node(node)
            node.start()
            while rclpy.ok() and not _Stop.received and not node.failure:
                executor.spin_once(timeout_sec=0.1)
            if node.failure and not _Stop.received:
                node.get_logger().error(node.failure)
                code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as err:
        get_logger(NODE_NAME).error(str(err))
        code = 1
    except Exception:  # noqa: B902 - an error of a context a signal has just shut down
        if rclpy.ok() and not _Stop.received:
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
