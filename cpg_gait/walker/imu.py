"""
The walker's torso IMU as a real one reads it: orientation, angular velocity, specific force.

What ``walker_sim`` publishes on ``imu`` (``sensor_msgs/Imu``, frame ``torso``) and what a
robot's IMU on the torso would give the sensory feedback (:mod:`cpg_gait.robot.feedback`):

* orientation: the torso's pitch as a rotation about +y (the ``rooty`` hinge; + leans the torso
  forward), the same pitch that ``odom`` carries;
* angular velocity [rad/s], in the torso's frame: the planar body turns about y only, at
  ``rooty``'s rate;
* linear acceleration [m/s²], in the torso's frame: the specific force (acceleration less
  gravity, +9.81 up at rest, REP 145), MuJoCo's ``mj_objectAcceleration`` of the torso
  after ``mj_rnePostConstraint``, as its accelerometer sensor computes it. After ``mj_step``
  MuJoCo's derived quantities belong to the state the step started from: this is the
  acceleration that carried the body through the last step (1 ms), not a new evaluation
  (``mj_forward`` here would change the next step's bias forces).
"""

import math

import numpy as np


def torso_imu(sim):
    """
    Return (quaternion (x, y, z, w), angular velocity (3,), linear acceleration (3,)).

    ``sim`` is a :class:`~cpg_gait.walker.body.WalkerSim`; the vectors are in the torso's
    frame, in rad/s and m/s².
    """
    _, _, pitch, _, _, rate = sim.torso()
    mj = sim._mj
    mj.mj_rnePostConstraint(sim.model, sim.data)
    acc = np.zeros(6)  # (angular, linear), the torso's own frame (flg_local = 1)
    mj.mj_objectAcceleration(sim.model, sim.data, mj.mjtObj.mjOBJ_BODY, sim._torso, acc, 1)
    half = 0.5 * pitch
    return ((0.0, math.sin(half), 0.0, math.cos(half)), (0.0, rate, 0.0),
            tuple(float(a) for a in acc[3:]))
