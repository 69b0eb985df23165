# The WALKING preset: the paper's network (config/hip_knee.yaml) with knee sets that let the
# swing foot clear the ground on the paper's legs and on dm_control's walker. Written by
#   cpg_sim walk-preset --omega 3 --amplitudes 20 25 30 35 40 45 50 --knee-torque-fraction 0.25 --thigh-bias-deg 5
# (cpg_gait/walker/walk_preset.py): the search over the knee flexion at double support d, the swing
# knee's peak S and the stance knee's peak s, scored on the simulated limit cycle at
# omega = 3 rad/s for A_h in 20, 25, 30, 35, 40, 45, 50 deg. Paper: d, S, s = 3, 61, 23 deg; here
# 1.9, 98.6, 5.8 deg. The stance knee is capped at 13.0 deg (static torque within
# 0.25 of the walker's 50 N*m knee). The walker's thigh pair is biased
# 5.0 deg forward (given; the controller now holds lean - pitch = 10 deg).
# Per A_h: lowest mid-swing clearance [mm] in the paper's kinematics / the walker's, and the
# walker's kinematic speed ceiling (fraction of step length x omega / pi):
#     20 deg:   26.4 /  115.9 mm, ceiling 1.22
#     25 deg:   24.6 /  109.4 mm, ceiling 1.17
#     30 deg:   20.3 /   97.2 mm, ceiling 1.13
#     35 deg:   18.0 /   89.3 mm, ceiling 1.10
#     40 deg:   15.4 /   81.0 mm, ceiling 1.08
#     45 deg:   12.8 /   72.3 mm, ceiling 1.06
#     50 deg:   10.0 /   63.5 mm, ceiling 1.00
unit: deg
omega: 1.0
hip: theta9
oscillators:
  - {name: theta3, joint: 3, multiple: 2, delta: 0.01, amplitude: [-48.35, -1.95], offset: [50.25, 3.85]}
  - {name: theta9, joint: 9, multiple: 1, delta: 0.1, amplitude: [50.0, 50.0], offset: [0.0, 0.0]}
  - {name: theta12, joint: 12, multiple: 2, delta: 0.01, amplitude: [1.95, 48.35], offset: [-3.85, -50.25]}
same_frequency_coupling:
  - [0.0, 0.0, 0.1]
  - [0.0, 0.0, 0.0]
  - [0.1, 0.0, 0.0]
cross_frequency_coupling:
  - [0.0, 0.001, 0.0]
  - [0.001, 0.0, 0.001]
  - [0.0, 0.001, 0.0]
