"""The walker's torso IMU against the model: its specific force integrates to the velocity."""

import math

from cpg_gait.robot.robot_map import load_robot_map
import numpy as np
import pytest

pytest.importorskip('mujoco')


def test_the_specific_force_less_gravity_integrates_to_the_torso_velocity():
    from cpg_gait.walker.body import load_controller, TIMESTEP, WalkerSim
    from cpg_gait.walker.imu import torso_imu
    sim = WalkerSim(load_robot_map('walker'), load_controller(), 'boom')
    q = np.zeros(6)
    sim.reset(sim.command_for(q))
    world, velocity = [], []
    for k in range(1000):
        sim.push_force = 100.0 if 200 <= k < 400 else 0.0  # forward, then let go
        sim.step(sim.command_for(q), np.zeros(6))
        quaternion, angular, (ax, ay, az) = torso_imu(sim)
        pitch = 2.0 * math.atan2(quaternion[1], quaternion[3])
        assert pitch == pytest.approx(sim.torso()[2], abs=1e-12)
        assert angular == (0.0, sim.torso()[5], 0.0) and ay == 0.0
        # the torso's frame turned into the world's, gravity taken out
        world.append((math.cos(pitch) * ax + math.sin(pitch) * az,
                      -math.sin(pitch) * ax + math.cos(pitch) * az - 9.81))
        velocity.append(sim.torso()[3:5])
    world, velocity = np.array(world), np.array(velocity)
    # MuJoCo's derived quantities after a step belong to its start: the acceleration read
    # after step k carried the body from step k-1's velocity to step k's
    change = velocity[900] - velocity[100]
    integral = world[101:901].sum(axis=0) * TIMESTEP
    assert abs(change[0]) > 0.05  # the push moved it
    np.testing.assert_allclose(integral, change, atol=1e-3)
