# ros2_control: the walker's six joints on a forward_command_controller (position interface).
#
# The controller takes one std_msgs/Float64MultiArray of positions [rad] on
# /forward_position_controller/commands, in the order of `joints`: the robot map's order
# (config/robots/walker.yaml), which is the order cpg_node publishes its forward commands in:
#
#   ros2 run cpg_gait cpg_node --ros-args -p robot_file:=walker_boom -p publish_rate:=500.0 \
#       -p forward_commands_topic:=/forward_position_controller/commands
#
# Load it with the controller manager of a ros2_control hardware interface that exports a
# position command interface per joint (test/test_controller_configs.py checks the joints
# against the robot map).
controller_manager:
  ros__parameters:
    update_rate: 1000  # Hz
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    forward_position_controller:
      type: forward_command_controller/ForwardCommandController

forward_position_controller:
  ros__parameters:
    joints: [right_hip, right_knee, right_ankle, left_hip, left_knee, left_ankle]  # map order
    interface_name: position
