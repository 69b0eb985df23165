# The paper's hip-knee network (Pina Filho & Dutra): three mutually coupled Rayleigh
# oscillators, knee theta3, hip theta9, knee theta12 -- eqs 14-16, with eq 16 read as the mirror
# image of eq 14 (see README "Reading of the paper"), Table 1 couplings and damping, Table 2
# amplitude and offset sets for the two halves of the hip cycle.
#
# UNIT: degrees. Tables 1 and 2 are in degrees and the cross-frequency coupling
# c * dtheta_i * (theta_i - theta_io) is quadratic in the angle, so these numbers describe one
# particular gait only when the network is integrated in degrees. The package integrates this
# file in degrees and converts to radians only at the ROS boundary (REP 103) and in CSV output.
unit: deg

# Hip angular frequency omega [rad/s]; the oscillators run at multiple * omega.
omega: 1.0

# The oscillator whose amplitude is the hip amplitude A_h and whose own phase selects the
# half of the cycle (row of Table 2). Its amplitude in 'oscillators' is the default A_h.
hip: theta9

# Per oscillator: paper index (joint), frequency multiple, damping delta (Table 1's epsilon),
# wanted amplitude A and offset theta_o -- one value per half of the hip cycle:
# [first half 0 < phi9 <= pi, second half pi < phi9 <= 2 pi] (Table 2). A signed amplitude is
# the paper's way of writing phase alpha = pi; all phases alpha are 0 (eqs 17-19).
# Optional, for every oscillator or for none: 'stand', its angle in the standing posture
# (~/walk false); without it the hip stands at its offset and the knees at double support
# (3 and -3 deg here).
oscillators:
  - {name: theta3, joint: 3, multiple: 2, delta: 0.01, amplitude: [-29.0, -10.0], offset: [32.0, 13.0]}
  - {name: theta9, joint: 9, multiple: 1, delta: 0.1, amplitude: [50.0, 50.0], offset: [0.0, 0.0]}
  - {name: theta12, joint: 12, multiple: 2, delta: 0.01, amplitude: [10.0, 29.0], offset: [-13.0, -32.0]}

# Same-frequency coupling, eq 3: row h, column k multiplies (dtheta_h - dtheta_k).
# Rows and columns in the order of 'oscillators' (theta3, theta9, theta12).
same_frequency_coupling:
  - [0.0, 0.0, 0.1]   # c3,12
  - [0.0, 0.0, 0.0]
  - [0.1, 0.0, 0.0]   # c12,3

# Cross-frequency coupling, eq 8: row h, column i multiplies dtheta_i * (theta_i - theta_io).
cross_frequency_coupling:
  - [0.0, 0.001, 0.0]     # c3,9
  - [0.001, 0.0, 0.001]   # c9,3 and c9,12
  - [0.0, 0.001, 0.0]     # c12,9
