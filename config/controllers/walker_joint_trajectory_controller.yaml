# ros2_control: the walker's six joints on a joint_trajectory_controller.
#
# The controller takes trajectory_msgs/JointTrajectory on
# /joint_trajectory_controller/joint_trajectory; cpg_node sends its look-ahead of the gait
# there (positions and velocities of the robot map's joints, 10 points over 0.1 s, every
# 20 ms by default):
#
#   ros2 run cpg_gait cpg_node --ros-args -p robot_file:=walker_boom \
#       -p trajectory_topic:=/joint_trajectory_controller/joint_trajectory
#
# The trajectories are stamped with the node's clock: the node and the controller manager
# must share it (both on the system clock, or both with use_sim_time on the same /clock).
controller_manager:
  ros__parameters:
    update_rate: 500  # Hz
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

joint_trajectory_controller:
  ros__parameters:
    joints: [right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle]  # map order
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    interpolation_method: splines
    # The gait never stops: its trajectories end moving. Jazzy's default (false) rejects them.
    allow_nonzero_velocity_at_trajectory_end: true
    # Per-joint goal tolerances are not used: every trajectory is replaced before it ends.
    constraints:
      stopped_velocity_tolerance: 0.0
      goal_time: 0.0
