# The FREE-WALKING network of the walker map (config/robots/walker.yaml names it): the
# paper's network (config/hip_knee.yaml) with the knee sets of the free walker's search
# (cpg_sim tune; bench/tune_free.md gives the study): d, S, s = 15.6, 56.8, 23.6 deg.
unit: deg
omega: 1.0
hip: theta9
oscillators:
  - {name: theta3, joint: 3, multiple: 2, delta: 0.01, amplitude: [-20.582, -3.964], offset: [36.209, 19.591]}
  - {name: theta9, joint: 9, multiple: 1, delta: 0.1, amplitude: [50.0, 50.0], offset: [0.0, 0.0]}
  - {name: theta12, joint: 12, multiple: 2, delta: 0.01, amplitude: [3.964, 20.582], offset: [-19.591, -36.209]}
same_frequency_coupling:
  - [0.0, 0.0, 0.1]
  - [0.0, 0.0, 0.0]
  - [0.1, 0.0, 0.0]
cross_frequency_coupling:
  - [0.0, 0.001, 0.0]
  - [0.001, 0.0, 0.001]
  - [0.0, 0.001, 0.0]
