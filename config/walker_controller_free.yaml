# The walker's joint controller (cpg_gait/walker/body.py): the physical client of the references on
# dm_control's planar walker. Torques are PD on the mapped references, clipped to the model's
# actuator limits (gear x control range: hip 100, knee 50, ankle 20 N*m), never raised.
#
# Gains [N*m/rad, N*m*s/rad] per joint kind (the joint name's suffix after the last '_').
gains:
  hip: {kp: 508.0, kd: 57.0}
  knee: {kp: 275.0, kd: 37.0}
  ankle: {kp: 193.0, kd: 3.8}

# Add MuJoCo's own bias forces (gravity, Coriolis) of a joint to its torque while its leg is not
# loaded (the legs of a hung walker, the swing leg on the ground). A loaded leg carries the body:
# the hanging leg's bias would push it the wrong way.
bias_feedforward: true

# Add, on the hip and knee of each loaded leg, the static torques that hold the body's weight
# (28.5 kg x g, shared between the feet by their measured normal forces) as an upward force at
# its ankle: -J^T F with J the ankle's vertical Jacobian over the leg's joints, plus the joints'
# own gravity bias (cpg_gait/walker/body.py, WalkerSim.stance_torques). Without it the stance hip's
# PD only pushes once the body has fallen behind the reference (100 N*m needs 9.5 deg of error
# at kp 600): at omega 2 the body stalled over the front foot and rolled back. Still clipped
# to the actuator limits with everything else.
stance_feedforward: true

# Torso pitch [deg] the boom holds and the free-mode balance term aims at (+ leans forward).
# The robot map's hips carry a 10 deg lean; with the torso upright the thigh pair is biased
# lambda = lean - pitch = 10 deg forward of the vertical, which lets the front foot land after
# the hip's extreme instead of before it (see cpg_gait/walker/walk_preset.py). The ankles add the
# pitch to the map's level-foot rule (which assumes an upright torso) so the soles stay level.
# Was 5 deg (lambda 5). With the stance feed-forward below, 12 s boom runs from rest at
# (omega, A_h) = (2, 30) (2, 40) (2, 50) (3, 50) (4, 50) reached 75 -39 22 34 - % of the
# predicted speed at lambda 5; 103 75 -30 117 14 % at lambda 8; 100 120 -23 126 112 % at
# lambda 10; 102 -31 9 19 86 % at lambda 13. At lambda 5 the front foot lands early (knee
# still flexed ~30 deg at 0.85 of the swing) and the stance knee buckles; at 13 the front leg
# lands too far ahead for the 100 N*m hip to pull the body over it.
torso_pitch_deg: 18.4
stance_ankle_deg: 11.4

# boom: a pitch servo on the root hinge (rooty), height and forward motion free.
boom: {kp: 2000.0, kd: 200.0}

# free: the stance hip (the loaded leg's) subtracts kp * (pitch - target) + kd * pitch rate to
# hold the torso (a hip torque's reaction pitches the torso forward); part of the client, not
# of the CPG.
balance: {kp: 168.0, kd: 10.4}

# A foot becomes loaded (stance; touchdown/leg_* true) above loaded_force_n [N] and unloaded
# again once below unloaded_force_n for unload_time_s (hysteresis: the chatter of a touchdown
# and the rear foot's brief lift at double support are no new touchdowns); a swing foot scuffs
# when its contact force exceeds scuff_force_n in mid-swing.
loaded_force_n: 50.0
unloaded_force_n: 5.0
unload_time_s: 0.1
scuff_force_n: 1.0

# hung: the torso is fixed this high [m] above standing height, the feet off the ground.
hung_height_m: 0.3
