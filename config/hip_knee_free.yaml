# The FREE-WALKING network of the walker map (config/robots/walker.yaml names it): the
# paper's network (config/hip_knee.yaml) with the knee sets of the free walker's search
# (cpg_sim tune; bench/tune_free.md gives the study): d, S, s = 16.9, 55.8, 18.6 deg.
unit: deg
omega: 1.0
hip: theta9
oscillators:
  - {name: theta3, joint: 3, multiple: 2, delta: 0.01, amplitude: [-19.46, -0.842], offset: [36.367, 17.749]}
  - {name: theta9, joint: 9, multiple: 1, delta: 0.1, amplitude: [50.0, 50.0], offset: [0.0, 0.0]}
  - {name: theta12, joint: 12, multiple: 2, delta: 0.01, amplitude: [0.842, 19.46], offset: [-17.749, -36.367]}
same_frequency_coupling:
  - [0.0, 0.0, 0.1]
  - [0.0, 0.0, 0.0]
  - [0.1, 0.0, 0.0]
cross_frequency_coupling:
  - [0.0, 0.001, 0.0]
  - [0.001, 0.0, 0.001]
  - [0.0, 0.001, 0.0]
