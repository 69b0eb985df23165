"""Speed: v = step_length(A_h)·ω/π and the walk-ratio policy that splits v into (ω, A_h)."""

import math

from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.kinematics import LegModel, step_length
from cpg_gait.core.network import ConfigError, load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.simulation import simulate
from cpg_gait.robot.skill import GaitSkill, SpeedRefused
from cpg_gait.robot.speed import HIP_AMPLITUDE_RANGE, OMEGA_RANGE, speed, SpeedPolicy
import numpy as np
import pytest

NET = load_network()


def test_speed_is_step_length_times_two_steps_per_hip_cycle():
    assert speed(1.0, math.radians(50)) == pytest.approx(0.6250 / math.pi, rel=1e-3)
    legs = LegModel(femur=0.45, tibia=0.5)
    assert speed(3.0, 0.5, legs) == pytest.approx(step_length(0.5, model=legs) * 3 / math.pi)


@pytest.mark.parametrize('v', [0.05, 0.3, 0.8, 1.5, 3.0])
def test_split_gives_the_speed_back_inside_the_ranges(v):
    policy = SpeedPolicy()
    omega, amplitude, used = policy.split(v)
    assert used == v
    assert OMEGA_RANGE[0] <= omega <= OMEGA_RANGE[1]
    assert HIP_AMPLITUDE_RANGE[0] <= amplitude <= HIP_AMPLITUDE_RANGE[1]
    assert policy.speed(omega, amplitude) == pytest.approx(v, rel=1e-6)


def test_the_walk_ratio_is_constant_where_no_range_binds():
    policy = SpeedPolicy()
    for v in (0.1, 0.5, 1.0, 1.5):
        omega, amplitude, _ = policy.split(v)
        ratio = step_length(amplitude) / (omega / math.pi)
        assert ratio == pytest.approx(policy.step_per_cadence, rel=1e-4)
    # human-like: 1.3 m/s takes about 2 steps/s of 0.65 m with the paper's 0.74 m legs
    omega, amplitude, _ = policy.split(1.3)
    assert 1.8 < omega / math.pi < 2.4 and 0.55 < step_length(amplitude) < 0.75


def test_froude_scaling_gives_longer_legs_longer_slower_steps():
    short, long_ = SpeedPolicy(), SpeedPolicy(model=LegModel(femur=0.45, tibia=0.5))
    assert long_.split(0.8)[0] < short.split(0.8)[0]
    assert long_.step_per_cadence / short.step_per_cadence == pytest.approx(
        (0.95 / 0.74) ** 1.5)


def test_a_binding_range_gives_the_rest_of_the_speed_to_the_other():
    policy = SpeedPolicy(hip_amplitude_range=(0.0175, math.radians(30)))
    omega, amplitude, used = policy.split(1.5)
    assert amplitude == pytest.approx(math.radians(30))
    assert policy.speed(omega, amplitude) == pytest.approx(1.5, rel=1e-6)
    policy = SpeedPolicy(omega_range=(0.1, 3.0))
    omega, amplitude, _ = policy.split(0.8)
    assert omega == 3.0 and policy.speed(omega, amplitude) == pytest.approx(0.8, rel=1e-6)


def test_an_unreachable_speed_is_clamped():
    policy = SpeedPolicy()
    low, high = policy.reachable
    assert policy.split(high * 2)[2] == high
    assert policy.split(low / 2)[2] == low


@pytest.mark.parametrize('bad', [0.0, -0.1, math.nan, math.inf, True, '1'])
def test_a_bad_speed_is_refused_by_the_policy(bad):
    with pytest.raises(ValueError, match='speed'):
        SpeedPolicy().split(bad)


@pytest.mark.parametrize('bad', [-0.1, math.nan, -math.inf])
def test_a_bad_speed_command_changes_nothing(bad):
    skill = GaitSkill(PatternGenerator(NET, omega=4.0))
    with pytest.raises(SpeedRefused, match='speed'):
        skill.command_speed(bad)
    target = skill.gen.target
    assert (target.omega, target.hip_amplitude) == (4.0, 50.0) and skill.walking


def test_a_speed_held_by_placement_keeps_the_gait_and_is_clamped():
    policy = SpeedPolicy(placement_max=0.4)
    assert policy.split(0.3) == (None, None, 0.3)
    assert policy.split(2.0) == (None, None, 0.4)
    skill = GaitSkill(PatternGenerator(NET, omega=4.0), speed_policy=policy)
    used, _ = skill.command_speed(0.9)
    target = skill.gen.target
    assert used == 0.4 and skill.speed_command == 0.4 and skill.walking
    assert (target.omega, target.hip_amplitude) == (4.0, 50.0)   # degrees: the preset's unit
    with pytest.raises(ValueError, match='speed'):
        policy.split(-0.1)


@pytest.mark.parametrize('bad', [{'walk_ratio': 0.0}, {'walk_ratio': math.nan},
                                 {'omega_range': (2.0, 1.0)}, {'placement_max': -0.1},
                                 {'placement_max': math.inf}])
def test_bad_policy_parameters_are_refused_by_name(bad):
    with pytest.raises(ValueError, match=list(bad)[0]):
        SpeedPolicy(**bad)


@pytest.mark.parametrize('v', [0.3, 0.6])
def test_the_speed_measured_from_the_references_is_the_command(v):
    gen = PatternGenerator(NET, omega=4.0, transition_time=0.5)
    skill = GaitSkill(gen)
    skill.command_speed(v)
    simulate(skill, 2.0, sample=0.01)
    traj = simulate(skill, 4 * 2 * math.pi / gen.omega, sample=0.002).in_unit('rad')
    table = cycle_table(traj.t, traj.theta, traj.dtheta)
    measured = step_length(table['hip_amplitude']) * 2 / table['period']
    np.testing.assert_allclose(measured, v, rtol=0.03)


def test_a_gait_the_robot_cannot_do_refuses_the_speed():
    def at_most_30_degrees(generator, omega, hip_amplitude):
        if hip_amplitude > math.radians(30):
            raise ConfigError(f'hip amplitude {hip_amplitude:.3f} rad beyond the hip limits')
    skill = GaitSkill(PatternGenerator(NET, omega=4.0), gait_check=at_most_30_degrees)
    assert skill.command_speed(0.5)[0] == 0.5
    with pytest.raises(SpeedRefused, match='beyond the hip limits'):
        skill.command_speed(1.0)
    assert skill.speed_command == 0.5


def test_speed_zero_and_the_timeout_stand_and_a_speed_walks_again():
    skill = GaitSkill(PatternGenerator(NET, omega=4.0, transition_time=0.2))
    assert skill.command_speed(0.0) == (0.0, 'stopping')
    simulate(skill, 1.5, sample=0.01)
    assert skill.posture.standing
    assert skill.command_speed(0.5)[1] == 'starting to walk'
    assert skill.speed_timeout() == 'reversed: stopping'
    assert 'standing until a speed > 0' in skill.walk(True)
    assert skill.command_speed(0.5)[1] == 'reversed: walking again'
    assert skill.speed_commands_off() == 'already starting to walk'


def walker_skill(**kwargs):
    from cpg_gait.robot.robot_map import load_robot_map
    robot = load_robot_map('walker_boom')
    checks = []

    def check(generator, omega, hip_amplitude):
        checks.append((omega, hip_amplitude))
        robot.check_gait(generator, omega, hip_amplitude)
    gen = PatternGenerator(NET, omega=1.0, **kwargs)
    skill = GaitSkill(gen, speed_policy=SpeedPolicy(model=robot.leg_model), gait_check=check)
    return skill, checks


def test_a_speed_that_varies_slightly_reaches_its_gait():
    # issue 22 item 8: cmd_vel at 20 Hz alternating 0.5994/0.6006 m/s left ω at 3.1-3.2
    # after 12 s against 3.74: each change restarted the smoothstep from slope zero
    skill, _ = walker_skill()
    target = skill.speed_policy.split(0.6)[0]
    assert target == pytest.approx(3.74, abs=0.01)
    t = 0.0
    for k in range(240):
        skill.command_speed(0.5994 if k % 2 else 0.6006)
        t += 0.05
        skill.advance_to(t)
    assert skill.gen.omega == pytest.approx(target, rel=2e-3)


def test_alternating_speeds_check_each_gait_once():
    # each change cost 3.7 ms of gait check under the node's lock: a 1 kHz flood
    # alternating 0.3/0.6 m/s halved the node's rate
    skill, checks = walker_skill()
    for k in range(200):
        skill.command_speed(0.3 if k % 2 else 0.6)
        skill.advance_to(skill.t + 1e-3)
    assert len(checks) == 2
    # a refusal is remembered too, and still refused
    from cpg_gait.robot import skill as module
    for k in range(module.GAIT_CACHE_SIZE + 5):   # the cache stays bounded
        skill.command_speed(0.3 + 1e-4 * k)
    assert len(skill._gaits) == module.GAIT_CACHE_SIZE
