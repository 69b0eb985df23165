"""
The walking skill's interface of ``cpg_node``: ``~/walk``, ``cmd_vel``, touchdowns, the phase.

The skill itself (:class:`~cpg_gait.robot.skill.GaitSkill`: walk and stand, the speed policy,
touchdown phase resetting) is robot-facing logic; this port is its ROS side: the service
``~/walk`` (``std_srvs/srv/SetBool``), the speed command ``cmd_vel`` (``linear.x`` [m/s]), the
contact states ``touchdown/leg_a`` and ``touchdown/leg_b`` (``std_msgs/msg/Bool``) and the hip
phase [rad] on ``gait_phase`` each tick.
"""

from cpg_gait.core.network import ConfigError
from cpg_gait.core.phase_reset import PhaseReset
from cpg_gait.robot.skill import GaitSkill
from cpg_gait.robot.skill import SpeedRefused
from cpg_gait.robot.speed import SpeedPolicy
from cpg_gait.ros.message_layout import float64_layout
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import QUEUE_DEPTH
from cpg_gait.ros.port import StartupError
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

PHASE_TOPIC = 'gait_phase'
CMD_VEL_TOPIC = 'cmd_vel'
TOUCHDOWN_TOPICS = {'leg_a': 'touchdown/leg_a', 'leg_b': 'touchdown/leg_b'}
#: Seconds [gait clock] between the feedback inputs turning fresh and a start on sensing.
SENSED_WALK_S = 0.5


class SkillPort(Port):
    """
    The skill (:attr:`skill`) and its service and topics, from the start-up parameters.

    Raises StartupError when the skill cannot use the standing posture. Needs the node's
    generator and robot outputs (``None`` without a robot map) made first.
    """

    def __init__(self, node, value):
        super().__init__(node)
        robot = node._robot
        feedback = None if node._feedback_port is None else node._feedback_port.feedback
        # A gait that waits for its feet (the touchdown gate) waits for its body too: it
        # stands until every input it needs is fresh, then walks (as a robot would not step
        # before its sensors report).
        self._start_on_sensing = bool(value['start_walking'] and feedback is not None
                                      and feedback.gains.hold)
        self._sensed_at = None
        try:
            self.skill = GaitSkill(
                node._gen, walking=value['start_walking'] and not self._start_on_sensing,
                speed_policy=SpeedPolicy(walk_ratio=value['walk_ratio'], model=node._leg_model,
                                         placement_max=value['placement_speed_max']),
                phase_reset=PhaseReset(
                    value['phase_reset_gain'], value['max_phase_reset'],
                    touchdown_lag=0.0 if robot is None else robot.robot.touchdown_lag,
                    spread=value['phase_reset_spread']),
                gait_check=None if robot is None else robot.robot.check_gait,
                feedback=feedback)
        except ConfigError as err:
            raise StartupError(f'the standing posture cannot be used: {err}') from None
        #: True while the speed comes from cmd_vel (the parameter cmd_vel_enabled).
        self.cmd_vel_enabled = value['cmd_vel_enabled']
        self._cmd_vel_timeout = value['cmd_vel_timeout']
        # the gait's time [s] of the last cmd_vel: it never goes back, as a /clock may
        self._cmd_vel_t = node._gen.t
        self._phase_layout = float64_layout()
        self._phase_publisher = node.create_publisher(Float64, PHASE_TOPIC, QUEUE_DEPTH)
        self._walk_service = node.create_service(SetBool, '~/walk', self._on_walk)
        self._cmd_vel = node.create_subscription(Twist, CMD_VEL_TOPIC, self._on_cmd_vel,
                                                 QUEUE_DEPTH)
        self._touchdowns = [
            node.create_subscription(Bool, topic, self._touchdown_callback(leg), QUEUE_DEPTH)
            for leg, topic in TOUCHDOWN_TOPICS.items()]
        lag = self.skill.phase_reset.touchdown_lag
        if lag:
            node.get_logger().info(f'touchdowns expected {lag:.4g} rad of hip phase after '
                                   "double support (the robot map's touchdown_lag)")
        if self._start_on_sensing:
            node.get_logger().info('standing until the feedback inputs are fresh, then walking '
                                   f'{SENSED_WALK_S:g} s later')
        elif not self.skill.walking:
            node.get_logger().info('standing (start_walking false): call ~/walk true to walk')

    def watch(self, now_ns):
        """Each tick: the cmd_vel timeout, and a start on sensing."""
        self.watch_speed(now_ns)
        self.watch_start(self._node._gen.t)

    def watch_start(self, t):
        """With a start on sensing: walk once every input is fresh (and SENSED_WALK_S on)."""
        if not self._start_on_sensing:
            return
        if self.skill.requested:   # walking already (~/walk true)
            self._start_on_sensing = False
            return
        if self.skill.feedback.stale(t):
            self._sensed_at = None
            return
        if self._sensed_at is None:
            self._sensed_at = t
        elif t - self._sensed_at >= SENSED_WALK_S:
            self._start_on_sensing = False
            words = self.skill.walk(True)
            self._node.get_logger().info(f'feedback inputs fresh: {words} (start_walking)')

    # -- each tick (the ticker thread, with the lock) --------------------------------------

    def watch_speed(self, now_ns):
        """
        Stand the speed command down if cmd_vel has been silent for cmd_vel_timeout.

        Silent on the gait's own time, which a /clock jump back does not rewind (the
        stamp of the last cmd_vel on such a clock would lie ahead of now for as long).
        """
        if self.cmd_vel_enabled and self.skill.t - self._cmd_vel_t > self._cmd_vel_timeout \
                and not self.skill.speed_stands:
            words = self.skill.speed_timeout()
            self._info('cmd_vel timeout',
                       f'no cmd_vel for {self._cmd_vel_timeout:g} s: {words}')

    def publish_phase(self, phase):
        """Publish the hip phase [rad] (message_layout bytes)."""
        self._phase_publisher.publish(self._phase_layout.pack((phase,)))

    # -- parameters ------------------------------------------------------------------------

    def apply_parameters(self, changed):
        """Apply accepted changes of the skill's parameters (post-set callback)."""
        node = self._node
        for name in ('walk_ratio', 'placement_speed_max'):
            if name in changed:
                policy = self.skill.speed_policy
                self.skill.speed_policy = SpeedPolicy(
                    walk_ratio=changed.get('walk_ratio', policy.walk_ratio),
                    model=node._leg_model,
                    placement_max=changed.get('placement_speed_max', policy.placement_max))
                self.info_change(name, f'{name} {changed[name]:g}')
        if 'phase_reset_gain' in changed:
            self.skill.phase_reset.gain = changed['phase_reset_gain']
            self.info_change('phase_reset_gain',
                             f'phase_reset_gain {changed["phase_reset_gain"]:g}')
        if 'max_phase_reset' in changed:
            self.skill.phase_reset.max_step = changed['max_phase_reset']
            self.info_change('max_phase_reset',
                             f'max_phase_reset {changed["max_phase_reset"]:g} rad')
        if 'phase_reset_spread' in changed:
            self.skill.phase_reset.spread = changed['phase_reset_spread']
            self.info_change('phase_reset_spread',
                             f'phase_reset_spread {changed["phase_reset_spread"]:g}')
        if 'cmd_vel_timeout' in changed:
            self._cmd_vel_timeout = changed['cmd_vel_timeout']
            self.info_change('cmd_vel_timeout',
                             f'cmd_vel_timeout {changed["cmd_vel_timeout"]:g} s')
        if 'cmd_vel_enabled' in changed and changed['cmd_vel_enabled'] != self.cmd_vel_enabled:
            self.cmd_vel_enabled = changed['cmd_vel_enabled']
            if self.cmd_vel_enabled:
                self._cmd_vel_t = node._gen.t
                self.info_change('cmd_vel_enabled', 'cmd_vel_enabled true: the speed comes '
                                 'from cmd_vel (stands without one for cmd_vel_timeout s)')
            else:
                words = self.skill.speed_commands_off()
                omega = node.get_parameter('omega').value
                amplitude = node.get_parameter('hip_amplitude').value
                node._gen.set_target(omega=omega, hip_amplitude=amplitude, unit='rad')
                self.info_change('cmd_vel_enabled',
                                 f'cmd_vel_enabled false: back to omega {omega:.4g} rad/s, '
                                 f'{node._gait_words(amplitude)} ({words})')

    # -- executor callbacks ----------------------------------------------------------------

    @locked
    def _on_walk(self, request, response):
        """Service ~/walk: true walks, false stands; the message says what happened."""
        self._start_on_sensing = False   # asked: no start of its own any more
        words = self.skill.walk(request.data)
        response.success = True
        response.message = words
        self._info('walk', f'~/walk {str(request.data).lower()}: {words}')
        return response

    @locked
    def _on_cmd_vel(self, msg):
        """Take linear.x [m/s] as the walking speed (cmd_vel_enabled), 0 stands."""
        node = self._node
        log = node.get_logger()
        if not self.cmd_vel_enabled:
            suffix = node._throttled('cmd_vel off')
            if suffix is not None:
                log.info(f'cmd_vel ignored: cmd_vel_enabled is false{suffix}')
            return
        v = msg.linear.x
        before = self.skill.speed_command
        try:
            used, words = self.skill.command_speed(v)
        except SpeedRefused as err:
            node._note_refusal()
            suffix = node._throttled('cmd_vel refused')
            if suffix is not None:
                log.warning(f'cmd_vel refused: {err}{suffix}')
            return
        self._cmd_vel_t = node._gen.t
        if used != v:
            suffix = node._throttled('cmd_vel clamped')
            if suffix is not None:
                policy = self.skill.speed_policy
                low, high = ((0.0, policy.placement_max) if policy.placement_max
                             else policy.reachable)
                log.warning(
                    f'cmd_vel {v:g} m/s is beyond the reachable {low:.4g} .. {high:.4g} m/s: '
                    f'clamped to {used:.4g} m/s{suffix}')
        if used != before and not words.startswith('already'):
            self._info('cmd_vel walk/stand', f'cmd_vel {used:.4g} m/s: {words}')
        elif used != before:
            suffix = node._throttled('cmd_vel speed')
            if suffix is not None:
                target = node._gen.target
                held = ' held by foot placement at' if self.skill.speed_policy.placement_max \
                    else ''
                log.info(
                    f'cmd_vel {used:.4g} m/s:{held} omega {target.omega:.4g} rad/s, '
                    f'{node._gait_words(target.hip_amplitude * node._to_rad)}{suffix}')

    def _info(self, kind, text):
        """Log ``text`` at INFO, at most once per THROTTLE_S for ``kind`` (with a count)."""
        suffix = self._node._throttled(kind)
        if suffix is not None:
            self._node.get_logger().info(text + suffix)

    def _touchdown_callback(self, leg):
        def callback(msg):
            self._on_touchdown(leg, msg.data)
        return callback

    @locked
    def _on_touchdown(self, leg, loaded):
        """Take a leg's contact state; a false -> true edge moves the phase."""
        node = self._node
        if node._t0_ns is not None:  # reset at the time of the touchdown, not of the last tick
            node._advance()
        shift = self.skill.contact(leg, bool(loaded))
        if shift is not None:
            suffix = node._throttled('touchdown')
            if suffix is not None:
                node.get_logger().info(
                    f'touchdown {leg}: phase moved by {shift:+.4f} rad{suffix}')
