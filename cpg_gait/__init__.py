"""
cpg_gait: hip and knee joint references from a central pattern generator.

Three mutually coupled Rayleigh oscillators (knee θ3, hip θ9, knee θ12) after Pina Filho and
Dutra. The package is layered; each layer imports only from the layers before it:

* :mod:`cpg_gait.core`: the paper's model (network, dynamics, harmonic balance, calibration,
  the pattern generator, transitions, phase resetting, kinematics, analysis), plain numpy;
* :mod:`cpg_gait.robot`: the robot-facing logic (robot maps, speed, posture, the walking skill,
  diagnostics, the node's input checks), plain numpy;
* :mod:`cpg_gait.walker`: the MuJoCo client (dm_control's planar walker, its controller, the
  walking preset's search, its plots); the only layer that imports MuJoCo;
* :mod:`cpg_gait.ros`: the rclpy shells (``cpg_node``, ``walker_sim``); the only layer that
  imports rclpy;
* :mod:`cpg_gait.cli`: the command line ``cpg_sim`` and the paper's figures.
"""
