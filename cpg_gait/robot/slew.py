"""
The velocity contract on the positions a robot receives, from one command to the next.

:meth:`~cpg_gait.robot.robot_map.RobotMap.map_lists` saturates each sample on its own: every
position within its limits, every velocity field within its velocity limit. A term that
changes between two commands, such as a sensory feedback shift fading at the legs' swap or a
foot rule that follows a moved thigh, can still carry a position further in one tick than its
velocity limit allows: a position-controlled joint would then be asked to move faster than the
map's contract. :class:`SlewGuard` holds each command within ``limit × Δt`` of the one before
(Δt the gait time between them) and reports the joints it held, as the map reports the ones it
saturated.

Pure and small (no ROS): the node's tick and the in-process walker's tick use the same guard
through :meth:`cpg_gait.robot.skill.GaitSkill.joint_commands`.
"""


class SlewGuard:
    """
    Hold every joint's command within its velocity limit of the command before.

    Parameters
    ----------
    joint_names : sequence of str
        The joints, in the order of the lists :meth:`apply` takes.
    velocity_limit : sequence of float
        Each joint's velocity limit [rad/s] (> 0), the unit of the positions per second.

    """

    def __init__(self, joint_names, velocity_limit):
        self.joint_names = tuple(joint_names)
        self.velocity_limit = tuple(float(v) for v in velocity_limit)
        if len(self.velocity_limit) != len(self.joint_names):
            raise ValueError(f'{len(self.joint_names)} joints but '
                             f'{len(self.velocity_limit)} velocity limits')
        if not all(v > 0.0 for v in self.velocity_limit):  # also NaN
            raise ValueError(f'velocity limits must be > 0, got {self.velocity_limit}')
        self.reset()

    def reset(self):
        """Forget the last command: the next one is taken as it is."""
        self._t = None
        self._position = None

    def apply(self, t, position, velocity):
        """
        Hold ``position`` (a list, changed in place) within reach of the last command.

        ``t`` [s] is the command's gait time. A joint held back gets its velocity field set to
        its limit toward the target (the rate it is moved at); the others keep theirs. The
        first command, one at a time not after the last (a clock that jumped back) and a
        non-finite ``t`` restart the guard and pass unchanged. Return the held joints' names.
        """
        last, t_last = self._position, self._t
        if last is None or not t > t_last or t - t_last == float('inf'):
            self._t = t if t == t else None  # NaN: never a reference time
            self._position = list(position) if self._t is not None else None
            return ()
        dt = t - t_last
        held = []
        for j, (p, p_last, limit) in enumerate(zip(position, last, self.velocity_limit)):
            reach = limit * dt
            if p > p_last + reach:
                position[j], velocity[j] = p_last + reach, limit
                held.append(self.joint_names[j])
            elif p < p_last - reach:
                position[j], velocity[j] = p_last - reach, -limit
                held.append(self.joint_names[j])
        self._t, self._position = t, list(position)
        return tuple(held)
