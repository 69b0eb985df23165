"""
The recordings of ``cpg_sim simulate --bag`` and ``cpg_sim walk --bag`` (rosbag2, MCAP).

The topics and types are those of the live nodes, so that ``ros2 bag play`` stands in for
them and Foxglove shows what RViz would:

* simulate: ``/joint_references`` (``sensor_msgs/JointState``, ``cpg_node``'s default names
  ``knee_a, hip, knee_b`` for θ3, θ9, θ12, rad and rad/s) and ``/gait_phase``
  (``std_msgs/Float64``, rad), one of each per CSV row;
* walk: ``/joint_states`` (measured, with the applied torques as effort) and
  ``/joint_commands`` (the robot map's references) as ``walker_sim`` and ``cpg_node`` send
  them, ``/odom`` and ``/tf`` every ``STATE_INTERVAL`` of simulated time, ``/clock`` every
  step (1 ms), and the URDF once on ``/robot_description`` (latched). ``/tf`` holds the
  torso in ``odom`` (what ``walker_sim`` sends) and the six joint transforms of the URDF
  (what ``robot_state_publisher`` would make of ``joint_states``), so that a viewer draws
  the whole body from the bag alone.

Stamps are the simulation's time from 0.
"""

from cpg_gait.cli.arguments import UsageError
from cpg_gait.robot.bag import BagError, BagWriter
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.walker.urdf import LinkTransforms

#: Simulated time [s] between joint_states, joint_commands, odom and tf: walker_sim's default
#: state_rate (200 Hz).
STATE_INTERVAL = 0.005
#: The names cpg_node gives θ3, θ9, θ12 on joint_references by default.
REFERENCE_NAMES = tuple(next(p.default for p in PARAMETERS if p.name == 'joint_names'))


def _open(path):
    try:
        return BagWriter(path)
    except BagError as err:
        raise UsageError(f'--bag: {err}') from None


def write_simulation_bag(path, traj):
    """Write a ``cpg_sim simulate`` run (a rad :class:`Trajectory` with phases) to ``path``."""
    with _open(path) as bag:
        bag.add('/joint_references', 'sensor_msgs/msg/JointState')
        bag.add('/gait_phase', 'std_msgs/msg/Float64')
        for t, theta, dtheta, phase in zip(traj.t.tolist(), traj.theta, traj.dtheta,
                                           traj.phase.tolist()):
            bag.write('/joint_references', t,
                      bag.joint_state(t, REFERENCE_NAMES, theta, dtheta))
            bag.write('/gait_phase', t, bag.float64(phase))
    return path


class WalkBag:
    """
    A ``run_walk`` observer that records the walk (see the module docstring).

    Parameters
    ----------
    path : str
        The bag directory to create.
    names : sequence of str
        The robot map's joint names (its order).
    description : str or None
        The URDF for ``/robot_description``.

    """

    def __init__(self, path, names, description):
        self.bag = bag = _open(path)
        self.names = list(names)
        self._every = max(1, int(round(STATE_INTERVAL / 1e-3)))
        self._links = None
        for topic, msgtype in (('/clock', 'rosgraph_msgs/msg/Clock'),
                               ('/joint_states', 'sensor_msgs/msg/JointState'),
                               ('/joint_commands', 'sensor_msgs/msg/JointState'),
                               ('/odom', 'nav_msgs/msg/Odometry'),
                               ('/tf', 'tf2_msgs/msg/TFMessage')):
            bag.add(topic, msgtype)
        if description is not None:
            bag.add('/robot_description', 'std_msgs/msg/String', latched=True)
            bag.write('/robot_description', 0.0, bag.string(description))

    def __call__(self, k, t, sim, q_ref, dq_ref):
        """Record step ``k`` at simulated time ``t`` [s]."""
        bag = self.bag
        bag.write('/clock', t, bag.clock(t))
        if k % self._every:
            return
        bag.write('/joint_states', t, bag.joint_state(
            t, self.names, sim.positions, sim.velocities, sim.last_torque))
        bag.write('/joint_commands', t, bag.joint_state(t, self.names, q_ref, dq_ref))
        x, z, pitch, vx, vz, rate = sim.torso()
        bag.write('/odom', t, bag.odometry(t, x, z, pitch, vx, vz, rate))
        transforms = [bag.planar_transform(t, x, z, pitch)]
        if self._links is None:
            self._links = LinkTransforms(sim.model)
        transforms += [bag.transform(t, *link) for link in self._links(sim.data.qpos)]
        bag.write('/tf', t, bag.tf_message(transforms))

    def close(self):
        """Finish the bag."""
        self.bag.close()
