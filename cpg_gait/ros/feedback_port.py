"""
The sensory feedback inputs of ``cpg_node``: ``joint_states``, ``imu``, ``odom``.

Made whenever a robot map is loaded (``robot_file``): the measured joints
(``sensor_msgs/JointState``, by the map's joint names), the torso's pitch and pitch rate
(``sensor_msgs/Imu``) and the forward speed (``nav_msgs/Odometry`` ``twist.twist.linear.x``)
go into the skill's :class:`~cpg_gait.robot.feedback.SensoryFeedback`, whose laws set the
generator's rate and correct the robot's joint references (docs/feedback.md). Every term is
off by default; its gain is a ``feedback_*`` parameter (:data:`cpg_gait.robot.inputs.PARAMETERS`),
whose default a robot map's ``parameters`` block may give (``-p`` and later sets win).

Samples are stamped with their header stamp, or the node clock when it is zero, and kept on
the gait's own clock. A sample the feedback refuses (non-finite, beyond its range, lacking
the hips) is never used: a throttled WARN says why. An input older than ``feedback_timeout``
switches its terms off (the library does); a throttled WARN and a WARN on ``/diagnostics``
say so until it is fresh again.
"""

import math

from cpg_gait.robot.diagnostics import RECENT_S
from cpg_gait.robot.feedback import FeedbackGains
from cpg_gait.robot.feedback import FeedbackRefused
from cpg_gait.robot.feedback import INPUT_TERMS
from cpg_gait.robot.feedback import SensoryFeedback
from cpg_gait.robot.feedback import TERMS
from cpg_gait.robot.inputs import FEEDBACK_PARAMETERS
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import QUEUE_DEPTH
from nav_msgs.msg import Odometry
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from sensor_msgs.msg import Imu
from sensor_msgs.msg import JointState

#: The topic of each input of SensoryFeedback (the contacts: the skill port's touchdowns).
TOPICS = {'joints': 'joint_states', 'imu': 'imu', 'odom': 'odom',
          'contacts': 'touchdown/leg_a|leg_b'}
#: Interval [s, steady clock] of the look for stale inputs.
STALE_CHECK_S = 0.05
#: How far [relative] an orientation's norm may be from 1 (beyond: refused, not normalised).
QUATERNION_TOLERANCE = 0.1


def imu_pitch(msg):
    """
    Return (pitch [rad, + forward], pitch rate [rad/s]) of an Imu message, or refuse it.

    The pitch is the torso's lean about its own y axis from the gravity direction in its
    frame: ``atan2(2(wy - xz), 1 - 2(x² + y²))``, which is the rotation about y of a planar
    body over the whole circle and ignores yaw (the convention of ``walker_sim``'s odom and
    of the walker's ``rooty``: a rotation about +y leans the torso forward, REP 103 axes).
    The rate is ``angular_velocity.y`` (the body frame, as sensor_msgs/Imu has it).
    """
    q = msg.orientation
    x, y, z, w = q.x, q.y, q.z, q.w
    if msg.orientation_covariance[0] == -1.0:
        raise FeedbackRefused('imu has no orientation (orientation_covariance[0] = -1)')
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise FeedbackRefused(f'imu orientation must be finite, got {(x, y, z, w)!r}')
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise FeedbackRefused(f'imu orientation is not a unit quaternion (norm {norm:.6g})')
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    pitch = math.atan2(2.0 * (w * y - x * z), 1.0 - 2.0 * (x * x + y * y))
    return pitch, msg.angular_velocity.y


class FeedbackPort(Port):
    """
    The feedback inputs and gains of a node with a robot map (see the module docstring).

    Made before the skill, which takes :attr:`feedback`; :meth:`from_parameters` returns
    None without a robot map. The gains are the parameters' values (a robot map's own are
    their defaults already: :meth:`~cpg_gait.ros.parameters.ParameterPort.declare`).
    """

    def __init__(self, node):
        super().__init__(node)
        robot = node._robot.robot
        #: The skill's SensoryFeedback (GaitSkill(feedback=...)).
        self.feedback = SensoryFeedback(robot, self._gains())
        self._stale = ()          # the inputs found stale at the last look
        self._refused_t = None    # gait time [s] of the last refused sample
        self._subscriptions = [
            node.create_subscription(JointState, TOPICS['joints'], self._on_joints,
                                     QUEUE_DEPTH),
            node.create_subscription(Imu, TOPICS['imu'], self._on_imu, QUEUE_DEPTH),
            node.create_subscription(Odometry, TOPICS['odom'], self._on_odom, QUEUE_DEPTH)]
        # steady: a /clock that stops makes nothing stale (the gait's time stops too)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(STALE_CHECK_S, self._look_at_inputs,
                                        clock=self._steady)
        node.get_logger().info(
            f'feedback on {", ".join(TOPICS.values())}: {self._terms_words()}')

    @classmethod
    def from_parameters(cls, node, value):
        """Return the port of a node with a robot map (``node._robot``), or None without."""
        return None if node._robot is None else cls(node)

    def _gains(self):
        get = self._node.get_parameter
        return FeedbackGains.from_parameters({name: get(name).value
                                              for name in FEEDBACK_PARAMETERS})

    def _terms_words(self):
        gains = self.feedback.gains
        on = [f'{field} {getattr(gains, field):g}' for field in TERMS if getattr(gains, field)]
        return (', '.join(on) if on else 'every term off') + \
            f' (timeout {gains.timeout:g} s)'

    # -- parameters ------------------------------------------------------------------------

    def apply_parameters(self, changed):
        """Rebuild the gains when a feedback parameter changed (post-set, with the lock)."""
        if not set(changed) & set(FEEDBACK_PARAMETERS):
            return
        self.feedback.gains = self._gains()
        self.info_change('feedback', f'feedback: {self._terms_words()}')

    # -- inputs (executor callbacks) -------------------------------------------------------

    def _gait_time(self, header):
        """Return the gait time [s] of a header's stamp (zero: the node clock's now)."""
        node = self._node
        stamp_ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        if stamp_ns == 0:
            stamp_ns = node.get_clock().now().nanoseconds
        if node._t0_ns is None:  # before the first tick: the sample is now
            return node._gen.t
        return (stamp_ns - node._t0_ns) * 1e-9

    def _take(self, topic, feed):
        """Call ``feed()``; a FeedbackRefused is a throttled WARN, the sample dropped."""
        try:
            feed()
        except FeedbackRefused as err:
            self.feedback.refused += 1
            self._refused_t = self._node._gen.t
            suffix = self._node._throttled(f'feedback refused {topic}')
            if suffix is not None:
                self._node.get_logger().warning(
                    f'{topic} sample refused, not used by the feedback: {err}{suffix}')

    @locked
    def _on_joints(self, msg):
        self._take(TOPICS['joints'], lambda: self.feedback.joints(
            self._gait_time(msg.header), list(msg.name), list(msg.position),
            list(msg.velocity)))

    @locked
    def _on_imu(self, msg):
        def feed():
            pitch, rate = imu_pitch(msg)
            self.feedback.imu(self._gait_time(msg.header), pitch, rate)
        self._take(TOPICS['imu'], feed)

    @locked
    def _on_odom(self, msg):
        self._take(TOPICS['odom'], lambda: self.feedback.odom(
            self._gait_time(msg.header), msg.twist.twist.linear.x))

    # -- staleness -------------------------------------------------------------------------

    @locked
    def _look_at_inputs(self):
        """WARN (throttled) for each input an active term needs that is stale; INFO when back."""
        node = self._node
        if node._ticker is None or node._gen is None:  # not publishing: nothing is used
            return
        t = node._gen.t
        stale = tuple(self.feedback.stale(t))
        gains = self.feedback.gains
        for kind in stale:
            suffix = node._throttled(f'feedback stale {kind}')
            if suffix is None:
                continue
            last = self.feedback.sample_time(kind)
            age = ('none received' if last is None
                   else f'the last is {t - last:.3g} s old on the gait clock')
            terms = [f for f in INPUT_TERMS[kind] if getattr(gains, f)]
            node.get_logger().warning(
                f'feedback input {TOPICS[kind]} stale ({age}, feedback_timeout '
                f'{gains.timeout:g} s): {", ".join(terms)} off until it is fresh{suffix}')
        for kind in set(self._stale) - set(stale):
            node.get_logger().info(f'feedback input {TOPICS[kind]} fresh again')
        self._stale = stale

    def status(self):
        """Return (WARN reasons, values) for /diagnostics: stale inputs, recent refusals."""
        warn = []
        if self._stale:
            warn.append('feedback input(s) stale: ' + ', '.join(TOPICS[k] for k in self._stale))
        gen = self._node._gen
        if self._refused_t is not None and gen is not None \
                and gen.t - self._refused_t <= RECENT_S:
            warn.append(f'a feedback sample was refused in the last {RECENT_S:g} s')
        gains = self.feedback.gains
        terms = [f for f in TERMS if getattr(gains, f)]
        values = (('feedback_terms', ','.join(terms)),
                  ('feedback_stale', ','.join(TOPICS[k] for k in self._stale)),
                  ('feedback_refused', str(self.feedback.refused)))
        return warn, values
