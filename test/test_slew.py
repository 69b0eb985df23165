"""The slew guard: no command moves a joint faster than its velocity limit from the last one."""

import math

from cpg_gait.core.network import config_dir
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.robot.skill import GaitSkill
from cpg_gait.robot.slew import SlewGuard
import pytest


def test_a_step_beyond_reach_is_held_at_the_limit_and_reported():
    guard = SlewGuard(['hip', 'knee'], [10.0, 2.0])
    assert guard.apply(1.0, [0.0, 0.0], [0.0, 0.0]) == ()  # the first passes as it is
    position, velocity = [0.5, -0.01], [3.0, -1.0]
    assert guard.apply(1.01, position, velocity) == ('hip',)
    assert position == pytest.approx([0.1, -0.01]) and velocity == [10.0, -1.0]
    # the next command is measured from the held one, not from the target
    position, velocity = [-0.5, -0.5], [0.0, 0.0]
    assert guard.apply(1.02, position, velocity) == ('hip', 'knee')
    assert position == pytest.approx([0.0, -0.03]) and velocity == [-10.0, -2.0]


def test_a_clock_that_jumps_back_or_is_not_finite_restarts_the_guard():
    guard = SlewGuard(['hip'], [1.0])
    guard.apply(5.0, [0.0], [0.0])
    for t in (4.0, 5.0, math.nan):  # back, the same time, NaN: nothing to measure a rate on
        position = [3.0]
        assert guard.apply(t, position, [0.0]) == () and position == [3.0]
    position = [3.0]
    assert guard.apply(5.5, position, [0.0]) == () and position == [3.0]  # NaN restarted it
    guard.reset()
    position = [-3.0]
    assert guard.apply(6.0, position, [0.0]) == () and position == [-3.0]


@pytest.mark.parametrize('limits', [[0.0], [-1.0], [math.nan], [1.0, 2.0]])
def test_limits_that_are_not_positive_or_do_not_match_the_joints_are_refused(limits):
    with pytest.raises(ValueError):
        SlewGuard(['hip'], limits)


def test_the_skill_commands_are_the_references_within_reach_of_the_last():
    # A touchdown's reset is spread, but a shift of the oscillators' state (here put in by
    # hand) is not: the commands follow it at the map's velocity limits, within its limits.
    robot = load_robot_map('walker_boom')
    network = load_network(config_dir() / 'hip_knee_walk.yaml')
    gen = PatternGenerator(network, omega=3.0, hip_amplitude=40.0, dt=0.001)
    skill = GaitSkill(gen)
    theta, dtheta = skill.output_in('rad')
    first, _, _ = skill.joint_commands(robot, theta, dtheta)
    assert first == skill.joint_references(robot, theta, dtheta)[0]
    skill.advance_to(0.01)
    theta, dtheta = skill.output_in('rad')
    moved = [value + 0.5 for value in theta]
    wanted, _, _ = skill.joint_references(robot, moved, dtheta)
    position, velocity, saturated = skill.joint_commands(robot, moved, dtheta)
    reach = robot.velocity_limit * 0.01
    for name, p, w, p0, r, low, high in zip(robot.joint_names, position, wanted, first, reach,
                                            robot.lower, robot.upper):
        assert abs(p - p0) <= r * (1 + 1e-9), name
        assert low <= p <= high
        if abs(w - p0) > r:
            assert name in saturated and p == pytest.approx(p0 + math.copysign(r, w - p0))
        else:
            assert p == w
    assert saturated  # the test moves at least one joint beyond reach
