# Parameters of cpg_node, every one at its default.
#
# Only what a robot map cannot name is set here (the map, the joint names, the output topics);
# the rest is written as comments at its default. A value in this file is explicit and wins
# over a robot map's parameters block (e.g. config/robots/walker.yaml names its network, gait
# and feedback gains): uncomment a line to pin a value for every robot.
#
#   ros2 run cpg_gait cpg_node --ros-args --params-file config/cpg_node.yaml
#   (-p name:=value after the file wins over it)
#
# Units are those of REP 103: angles in rad, angular velocities and frequencies in rad/s,
# rates in Hz, times in s. The oscillator network of network_file is written and integrated
# in its own unit (degrees for the paper's preset config/hip_knee.yaml: its q depends on
# it); the node converts to rad only at the ROS boundary (these parameters, the
# joint_references and perturbation messages).
/**:
  ros__parameters:
    # Hip angular frequency omega [rad/s], 0.5 ... 20. The hip period is 2 pi / omega
    # (6.28 s at 1.0); the knees run at 2 omega. A change ramps over transition_time.
    # omega: 1.0
    # Hip amplitude A_h [rad], 0.1222 ... 1.3963 (7 ... 80 deg): the peak of theta9, the
    # angle between the thighs. 0.8727 rad = 50 deg, a step length of 0.625 m.
    # hip_amplitude: 0.8727
    # Rate of the joint_references messages [Hz], 1 ... 2000; a change takes effect at once.
    # publish_rate: 100.0
    # JointState names in the order theta3 (knee of leg A), theta9 (angle between the
    # thighs), theta12 (knee of leg B): exactly 3 unique non-empty names.
    joint_names: [knee_a, hip, knee_b]
    # Network YAML file; '' = the package's config/hip_knee.yaml. Read-only (start-up only).
    # network_file: ''
    # Largest integration step [s], 1e-4 ... 1e-2. Read-only (start-up only).
    # integration_step: 0.001
    # Duration [s] of the smooth ramp of a change of omega or hip_amplitude, 0 ... 10.
    # transition_time: 1.0
    # Apply the messages of the perturbation topic (false: refuse them).
    # perturbation_enabled: true
    # Largest |position| [rad] (0 ... 1) and |velocity| [rad/s] (0 ... 10) of a
    # perturbation message; a message beyond either is refused whole, not clamped.
    # max_perturbation_position: 0.35
    # max_perturbation_velocity: 2.0
    # Robot map YAML: the robot's joints as functions of the oscillators, with their limits;
    # a bare name (no '/', no .yaml) is the package's config/robots/<name>.yaml (e.g.
    # walker). '' = no map: joint_references only; with a map also joint_commands. Read-only.
    robot_file: ''
    # Topic of std_msgs/Float64MultiArray joint positions in the map's order, e.g.
    # /forward_position_controller/commands; '' = off. Needs robot_file. Read-only.
    forward_commands_topic: ''
    # Topic of trajectory_msgs/JointTrajectory look-aheads of the gait, e.g.
    # /joint_trajectory_controller/joint_trajectory; '' = off. Needs robot_file. Read-only.
    trajectory_topic: ''
    # Points per trajectory (2 ... 1000), time_from_start evenly from 0 to the horizon [s]
    # (0.001 ... 2), sent at trajectory_rate [Hz] (0.1 ... 2000, at most publish_rate).
    # Read-only.
    # trajectory_points: 10
    # trajectory_horizon: 0.1
    # trajectory_rate: 50.0
    # Walk from the start (false: publish the standing posture until ~/walk true).
    # Read-only (start-up only).
    # start_walking: true
    # Take the walking speed from cmd_vel (geometry_msgs/Twist linear.x [m/s], 0 stands);
    # false: omega and hip_amplitude set the gait.
    # cmd_vel_enabled: false
    # With cmd_vel_enabled, stand when no cmd_vel arrived for this long [s], 0.01 ... 60.
    # cmd_vel_timeout: 0.5
    # Dimensionless walk ratio (L/l) / (c sqrt(l/g)) of the speed policy, 0.2 ... 5: step
    # length L per cadence c at leg length l (1.43: human, 0.0065 m per step/min at 0.9 m).
    # walk_ratio: 1.43
    # > 0: cmd_vel keeps omega and hip_amplitude and foot placement holds its speed, clamped
    # to this [m/s], 0 ... 5 (a walker on its feedback); 0: the speed policy splits it.
    # placement_speed_max: 0.0
    # Fraction of the phase error a touchdown (touchdown/leg_a, touchdown/leg_b) corrects,
    # 0 ... 1 (0: no phase resetting).
    # phase_reset_gain: 0.0
    # Largest phase shift [rad] of one touchdown, 0.01 ... 3.14159.
    # max_phase_reset: 1.0
    # Shortest spread of a touchdown's phase shift, a share of half a hip cycle, 0.05 ... 1:
    # 1 = over the whole half cycle; less = as fast as the joints may (1.45x their speed).
    # phase_reset_spread: 1.0
    # Sensory feedback (docs/feedback.md), with a robot map: each term off at 0.
    # Entrainment K_e [rad/s] to the hips measured on joint_states, 0 ... 10.
    # feedback_entrainment: 0.0
    # Touchdown gate width w_h [rad of hip phase]: the swing holds until its touchdown,
    # 0 ... 1.5; no touchdown before this fraction of a swing ends it, 0 ... 0.95.
    # feedback_hold: 0.0
    # feedback_earliest_touchdown: 0.4
    # Gravity term k_g: hips + k_g * torso pitch (imu), 0 ... 1.
    # feedback_gravity: 0.0
    # Foot placement c_d [rad/m] (joint_states, imu), -3 ... 3, and c_v [rad/(m/s)] (odom),
    # -2 ... 2, faded in over a fraction of the swing, 0.01 ... 1.
    # feedback_placement_offset: 0.0
    # feedback_placement_speed: 0.0
    # feedback_placement_fade: 0.5
    # Speed hold k_i [rad/m] (odom, a cmd_vel speed): db/dt = k_i (v - v_ref), 0 ... 2.
    # feedback_speed_integral: 0.0
    # Lift-off blend: fraction of a swing from the measured thigh to the reference, 0 ... 1.
    # feedback_liftoff_blend: 0.0
    # An input older than this [s] switches its terms off (WARN), 0.001 ... 10.
    # feedback_timeout: 0.1
