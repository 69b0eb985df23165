"""
The robot outputs of ``cpg_node``: the robot's joints, and ros2_control's command formats.

Made only with a robot map (``robot_file``, :mod:`cpg_gait.robot.robot_map`): ``joint_commands``
(JointState) each tick, the positions on ``forward_commands_topic`` (forward_command_controller's
Float64MultiArray) and the gait's own future on ``trajectory_topic`` (joint_trajectory_controller's
JointTrajectory).
"""

import copy

from builtin_interfaces.msg import Duration
from cpg_gait.core.network import ConfigError
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.ros.look_ahead import look_ahead_words
from cpg_gait.ros.look_ahead import LookAhead
from cpg_gait.ros.message_layout import float64_array_layout
from cpg_gait.ros.message_layout import joint_state_layout
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import QUEUE_DEPTH
from cpg_gait.ros.port import StartupError
from rclpy.exceptions import InvalidTopicNameException
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint

#: The robot's joints (with a robot map), published in the same tick as joint_references.
COMMANDS_TOPIC = 'joint_commands'
#: Trajectory points mapped per hold of the node's lock (cpg_gait.ros.look_ahead).
MAP_CHUNK = 50


class RobotOutputs(Port):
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
        super().__init__(node)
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
        self._look_ahead = LookAhead(self._publish_trajectory)
        if self._trajectory is not None:
            self._check_look_ahead(value['publish_rate'], value)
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

    def _check_look_ahead(self, publish_rate, value):
        """Refuse (StartupError) or warn of look-aheads the ticks cannot afford."""
        # one trajectory a tick at most: the rate that counts is the lower of the two
        self._trajectory_settings = (value['trajectory_points'], value['trajectory_horizon'],
                                     value['trajectory_rate'])
        why = self.look_ahead_refusal(publish_rate)
        if why:
            raise StartupError(f'the trajectory settings cannot be afforded: {why}')
        _, _, warning = self._look_ahead_words(publish_rate)
        if warning:
            self._node.get_logger().warning(f'trajectory settings: {warning}')

    def _look_ahead_words(self, publish_rate):
        points, horizon, rate = self._trajectory_settings
        return look_ahead_words(points, horizon, min(rate, publish_rate))

    def look_ahead_refusal(self, publish_rate):
        """Return why ``publish_rate`` makes the look-ahead unaffordable, or None."""
        if self._trajectory is None:
            return None
        return self._look_ahead_words(publish_rate)[1]

    def start(self):
        """Start the look-ahead's thread (with trajectories)."""
        if self._trajectory is not None:
            self._look_ahead.start()

    def stop(self):
        """Stop the look-ahead's thread."""
        self._look_ahead.stop()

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
                f'(a position limit, or a velocity limit: of the velocity field or from the '
                f'last command){suffix}')

    def publish(self, stamp, now_ns, theta, dtheta):
        """
        Publish this tick's outputs for the network state (θ [rad], θ̇ [rad/s] lists).

        ``stamp`` is the tick's time as (sec, nanosec), ``now_ns`` the same in nanoseconds.
        """
        skill = self._node._skill
        position, velocity, saturated = skill.joint_commands(self.robot, theta, dtheta)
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
                if self._look_ahead.error is not None:
                    raise self._look_ahead.error
                # a copy of the state (cpg_gait.ros.look_ahead): the tick goes on at once
                self._look_ahead.request((stamp, copy.copy(skill.gen)))

    def _publish_trajectory(self, request):
        """Integrate the gait ahead on its copy (no lock), then map and publish (lock)."""
        stamp, gen = request
        theta, dtheta = gen.predict(self._offsets, unit='rad')
        with self._lock:
            if self._look_ahead.stopped:
                return  # stopped meanwhile: the publisher may be gone (a managed node)
            skill = self._node._skill
            theta, dtheta = skill.blend_future(theta, dtheta, gen.t, self._offsets, 'rad')
        msg = self._trajectory_msg  # only this thread fills it
        points = list(zip(msg.points, theta.tolist(), dtheta.tolist()))
        for first in range(0, len(points), MAP_CHUNK):
            # the map reads the skill's feedback, under the lock: a chunk at a time, so that
            # a tick waits for one chunk at most (1000 points held it for about 5 ms)
            with self._lock:
                if self._look_ahead.stopped:
                    return
                for point, th, dth in points[first:first + MAP_CHUNK]:
                    point.positions, point.velocities, _ = skill.planned_references(
                        self.robot, th, dth)
        with self._lock:
            if not self._look_ahead.stopped:
                msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
                self._trajectory.publish(msg)
