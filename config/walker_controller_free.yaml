# The free walker's joint controller (cpg_gait/walker/body.py, mode free): the physical client
# of the references on dm_control's planar walker, the same low-level control SIMBICON's
# baseline runs on (bench/simbicon.py), so that the two are compared on one body. Torques are
# PD on the mapped references, clipped to the model's actuator limits (gear x control range:
# hip 100, knee 50, ankle 20 N*m), never raised.
#
# Gains [N*m/rad, N*m*s/rad] per joint kind (the joint name's suffix after the last '_'):
# SIMBICON's 300/30 (Yin, Loken and van de Panne 2007).
gains:
  hip: {kp: 300.0, kd: 30.0}
  knee: {kp: 300.0, kd: 30.0}
  ankle: {kp: 300.0, kd: 30.0}

# The swing leg tracks the smooth references with its inverse dynamics (MuJoCo's bias forces
# and mass matrix times the references' acceleration: what a robot's computed-torque joint
# controller adds); the stance leg is held by its hip alone (below).
bias_feedforward: true
stance_feedforward: false

# The stance hip holds the torso at this pitch [deg] (+ leans forward): the loaded leg with
# the larger normal force is the stance leg, and its hip's torque is the torso's PD
# (balance) less the swing hip's clipped torque, whose reaction the torso takes as well
# (SIMBICON's tau_stance = tau_torso - tau_swing). A robot's low-level controller would do the
# same from its IMU and foot switches; the step's timing and placement are the CPG's.
torso_pitch_deg: 8.9775362
balance: {kp: 300.0, kd: 30.0}

# The stance ankle is held at this angle [deg] (+ lifts the toe) rather than its reference.
stance_ankle_deg: 10.755405

# boom: a pitch servo on the root hinge (rooty), unused free.
boom: {kp: 2000.0, kd: 200.0}

# A foot becomes loaded (stance; touchdown/leg_* true) above loaded_force_n [N] and unloaded
# again once below unloaded_force_n for unload_time_s; a swing foot scuffs when its contact
# force exceeds scuff_force_n in mid-swing.
loaded_force_n: 50.0
unloaded_force_n: 5.0
unload_time_s: 0.1
scuff_force_n: 1.0

# hung: the torso is fixed this high [m] above standing height, the feet off the ground.
hung_height_m: 0.3
