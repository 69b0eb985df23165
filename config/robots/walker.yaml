# dm_control's planar walker (suite/walker.xml) walking FREE on the hip-knee network with
# sensory feedback (cpg_gait/robot/feedback.py; docs/feedback.md):
#   cpg_node -p robot_file:=walker -p use_sim_time:=true   beside   walker_sim -p mode:=free
#   cpg_sim walk --mode free
# Its joints and limits are the boom map's (walker_boom.yaml, which explains the signs and
# the velocity contract); what differs is what suits free walking, all from the search
#   cpg_sim tune (cpg_gait/walker/tune.py; the study and its result: bench/tune_free.md)
# with walker_controller_free.yaml (the client's stance-hip torso control):
# - parameters: cpg_node's parameters for this robot (its network, its gait, its phase
#   resetting and feedback gains), in the node's units (rad, rad/s); a -p given wins;
# - the hips' lean, the feet's toe angle and the touchdown lag.
description: dm_control suite walker (planar biped), free, with sensory feedback
# The URDF generated from the same MJCF (cpg_sim urdf): walker_sim publishes it on
# robot_description, robot_state_publisher and RViz/Foxglove draw it.
urdf: ../urdf/walker.urdf
unit: deg                 # offsets, angles and limits in deg; velocity limits in deg/s
touchdown_lag: 30.636393       # deg of hip phase
leg:                      # metres (the model: hip to knee, knee to ankle, ankle to toe tip)
  thigh: 0.45
  shank: 0.50
  foot: 0.21
parameters:               # cpg_node's parameters that suit the free walker (a -p wins)
  network_file: ../hip_knee_free.yaml
  omega: 7.4501195
  hip_amplitude: 0.3984344
  phase_reset_gain: 0.88745585
  max_phase_reset: 0.23055058
  feedback_earliest_touchdown: 0.4355815
  feedback_entrainment: 0.42553607
  feedback_gravity: 1.0
  feedback_hold: 0.46951999
  feedback_liftoff_blend: 0.30718096
  feedback_placement_fade: 0.5623985
  feedback_placement_offset: -1.0687373
  feedback_placement_speed: 0.070765542
  # cmd_vel (and cpg_sim walk --speed) keeps the gait; foot placement holds the speed
  # (the grid over k_i: bench/tune_free.md, stage 7)
  placement_speed_max: 0.4
  feedback_speed_integral: 0.1
joints:
  - name: right_hip       # leg B
    oscillators: {theta9: 0.5}
    offset: 4.8636126          # lean (the torso's own: walker_controller_free.yaml)
    limits: [-20.0, 100.0]
    velocity_limit: 573.0
  - name: right_knee
    oscillators: {theta12: 1.0}
    limits: [-150.0, 0.0]
    velocity_limit: 573.0
  - name: right_ankle     # keep the foot level: ankle = -(hip + knee), clipped to +-45 deg
    foot: {thigh: right_hip, knee: right_knee, angle: -3.6954884}
    limits: [-45.0, 45.0]
    velocity_limit: 573.0
  - name: left_hip        # leg A
    oscillators: {theta9: -0.5}
    offset: 4.8636126
    limits: [-20.0, 100.0]
    velocity_limit: 573.0
  - name: left_knee
    oscillators: {theta3: -1.0}
    limits: [-150.0, 0.0]
    velocity_limit: 573.0
  - name: left_ankle
    foot: {thigh: left_hip, knee: left_knee, angle: -3.6954884}
    limits: [-45.0, 45.0]
    velocity_limit: 573.0
