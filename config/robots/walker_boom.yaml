# dm_control's planar walker (suite/walker.xml) driven by the hip-knee network ON THE BOOM
# (cpg_sim walk --mode boom, walker_sim -p mode:=boom): the walking preset's gait, open loop
# or with touchdown phase resets. The free walker's map, with its own network, gait and
# feedback, is walker.yaml.
#
# Leg B (theta9 > 0 puts it ahead) is the right leg, leg A the left. The model's signs:
# hip + swings the thigh forward relative to the torso, knee - is flexion, ankle + lifts the
# toe; all three turn the same way, so the foot's pitch in the world is hip + knee + ankle with
# the torso upright. The paper's theta3 is + when flexed (left_knee = -theta3), its theta12 is
# - when flexed (right_knee = theta12).
#
# lean: both hips carry a 10 deg forward offset. At A_h = 50 deg the rear thigh is at
# -theta9/2 = -25 deg, beyond the model's -20 deg hip limit; with the lean it is at -15 deg
# (the front one at +35 deg). A_h above 59 deg is refused (the rear hip would come within
# the check's 0.5 deg margin of -20 deg).
#
# Velocity limits: the model's actuators are torque motors (gear 100/50/20 N m, control +-1)
# without a speed limit, and the joints have none either. 573 deg/s = 10.0 rad/s for every
# joint is a chosen contract, of the order of the no-load speed of geared humanoid joints; it
# admits omega up to about 7.3 rad/s at A_h = 50 deg (beyond the 4-6 rad/s of dynamic walking
# on this model) and refuses faster gaits: the ankle, following hip and knee, is the first
# to reach it.
#
# touchdown_lag: where phase resetting expects this body's touchdowns. Its feet (loaded above
# 50 N, config/walker_controller.yaml) land after the network's double support, because the
# lean lifts the front foot there: without phase resetting, at omega = 3 rad/s, A_h = 40 deg
# (walking preset, on the boom), leg B lands 0.32 rad and leg A 0.35 rad after it (both
# within 0.01 rad from step to step). Expecting them at 0 and pi instead made every touchdown
# pull the phase back by the full 0.1 rad a touchdown.
description: dm_control suite walker (planar biped) on the boom, level feet
# cpg_node's parameters that suit this body (a -p wins): phase resetting is off by default,
# and when it is on, a short spread gives the boom walker what a reset at once gave it
# (bench/bench_walker.py: with the whole half cycle, omega 2 / A_h 40 stalls at 13 % and a
# +150 N push leaves 0.74 of the distance; docs/walker.md). With feedback_entrainment on,
# give -p phase_reset_spread:=1.0: entrainment beside a short spread lost 0.35-0.54 of the
# distance to backward pushes (bench/bench_boom_feedback.py).
parameters:
  phase_reset_spread: 0.25
# The URDF generated from the same MJCF (cpg_sim urdf): walker_sim publishes it on
# robot_description, robot_state_publisher and RViz/Foxglove draw it.
urdf: ../urdf/walker.urdf
unit: deg                 # offsets, angles and limits in deg; velocity limits in deg/s
touchdown_lag: 19.0       # deg of hip phase (0.33 rad)
leg:                      # metres (the model: hip to knee, knee to ankle, ankle to toe tip)
  thigh: 0.45
  shank: 0.50
  foot: 0.21
joints:
  - name: right_hip       # leg B
    oscillators: {theta9: 0.5}
    offset: 10.0          # lean
    limits: [-20.0, 100.0]
    velocity_limit: 573.0
  - name: right_knee
    oscillators: {theta12: 1.0}
    limits: [-150.0, 0.0]
    velocity_limit: 573.0
  - name: right_ankle     # keep the foot level: ankle = -(hip + knee), clipped to +-45 deg
    foot: {thigh: right_hip, knee: right_knee, angle: 0.0}
    limits: [-45.0, 45.0]
    velocity_limit: 573.0
  - name: left_hip        # leg A
    oscillators: {theta9: -0.5}
    offset: 10.0
    limits: [-20.0, 100.0]
    velocity_limit: 573.0
  - name: left_knee
    oscillators: {theta3: -1.0}
    limits: [-150.0, 0.0]
    velocity_limit: 573.0
  - name: left_ankle
    foot: {thigh: left_hip, knee: left_knee, angle: 0.0}
    limits: [-45.0, 45.0]
    velocity_limit: 573.0
