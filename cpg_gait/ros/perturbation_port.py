"""
The perturbation input of ``cpg_node``: kicks to the oscillators, applied or refused whole.

A ``sensor_msgs/msg/JointState`` on ``perturbation`` names joints and adds ``position`` [rad]
to their oscillator angles and ``velocity`` [rad/s] to their angular velocities. The checks
are :func:`cpg_gait.robot.inputs.parse_perturbation` (and the serialized size, before the
message is deserialised); the kick itself is the core's
(:meth:`~cpg_gait.core.pattern_generator.PatternGenerator.perturb`).
"""

from cpg_gait.robot.inputs import check_perturbation_size
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import parse_perturbation
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

PERTURBATION_TOPIC = 'perturbation'
#: Perturbation messages held when the node lags: kicks are events, not a stream to replay.
PERTURBATION_DEPTH = 4


class PerturbationPort(Port):
    """
    The ``perturbation`` topic: each message applied whole or refused whole, and counted.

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

    def _refuse(self, kind, reason):
        """Count a refused perturbation and say why (one line a second per ``kind``)."""
        self.refused += 1
        self._node._note_refusal()
        suffix = self._node._throttled(kind)
        if suffix is not None:
            self._node.get_logger().warning(f'perturbation refused: {reason}{suffix}')
        return str(reason)

    def perturb(self, names, positions, velocities):
        """
        Apply the kicks of a perturbation's fields whole, or refuse them whole (with the lock).

        Returns None when applied (or empty), else the reason of the refusal.
        """
        if not self._enabled:
            return self._refuse('disabled', 'perturbation_enabled is false')
        joint_names = self._node._joint_names
        gen = self._node._gen
        try:
            kicks = parse_perturbation(names, positions, velocities, joint_names,
                                       self._max_position, self._max_velocity)
        except InputError as err:
            return self._refuse('refused', err)
        before = gen.y
        try:
            for index, delta_theta, delta_theta_dot in kicks:
                gen.perturb(index, delta_theta, delta_theta_dot, unit='rad')
        except ValueError as err:
            gen.set_state(before[:3], before[3:])  # refused whole
            return self._refuse('refused', err)
        self.applied += 1 if kicks else 0
        suffix = self._node._throttled('applied') if kicks else None
        if suffix is not None:
            words = ', '.join(f'{joint_names[i]} {p:+.4g} rad {v:+.4g} rad/s'
                              for i, p, v in kicks)
            self._node.get_logger().info(
                f'perturbation applied at t = {gen.t:.3f} s: {words}{suffix}')
        return None
