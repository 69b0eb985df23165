"""Walk and stand: the output blends into the posture and back, without a jump."""

import math

from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.network import ConfigError, load_network, network_from_dict
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.posture import blend_duration, stand_posture, WalkStand
from cpg_gait.robot.skill import GaitSkill
import numpy as np
import pytest
import yaml

NET = load_network()
TWO_PI = 2 * math.pi
TICK = 0.005   # a 200 Hz publisher


def run(skill, duration, events=()):
    """Tick ``skill`` for ``duration`` s; return (t, positions, velocities) of the output."""
    pending = sorted(events)
    t0, rows, times = skill.t, [], []
    for k in range(1, int(round(duration / TICK)) + 1):
        t = t0 + k * TICK
        while pending and pending[0][0] <= t - t0:
            pending.pop(0)[1](skill)
        skill.advance_to(t)
        times.append(t - t0)
        rows.append(skill.y)
    rows = np.array(rows)
    return np.array(times), rows[:, :3], rows[:, 3:]


def test_default_posture_is_hip_at_zero_and_the_knees_at_double_support():
    np.testing.assert_allclose(stand_posture(NET), [3.0, 0.0, -3.0])


def network_data():
    """Return the preset network file as a mapping."""
    with open(load_network.__globals__['default_network_path']()) as f:
        return yaml.safe_load(f)


def test_the_network_file_can_give_the_posture():
    data = network_data()
    for osc, value in zip(data['oscillators'], (10.0, 5.0, -10.0)):
        osc['stand'] = value
    np.testing.assert_allclose(stand_posture(network_from_dict(data)), [10.0, 5.0, -10.0])


@pytest.mark.parametrize('values, match', [((1.0, None, None), 'every oscillator'),
                                           ((1.0, float('nan'), 2.0), 'finite'),
                                           ((1.0, 'x', 2.0), 'finite')])
def test_a_bad_posture_in_the_file_is_refused(values, match):
    data = network_data()
    for osc, value in zip(data['oscillators'], values):
        if value is not None:
            osc['stand'] = value
    with pytest.raises(ConfigError, match=match):
        network_from_dict(data)


def test_a_posture_outside_the_bounds_is_refused():
    data = network_data()
    for osc, value in zip(data['oscillators'], (3.0, 1000.0, -3.0)):
        osc['stand'] = value
    with pytest.raises(ConfigError, match='stand angle of theta9'):
        GaitSkill(PatternGenerator(network_from_dict(data)))


@pytest.mark.parametrize('omega, transition_time', [(4.0, 0.0), (4.0, 1.0), (1.0, 0.5)])
@pytest.mark.parametrize('stop_phase', [0.0, 1.3, 2.9, 4.4])
def test_stop_and_start_are_smooth_and_in_time(omega, transition_time, stop_phase):
    period = TWO_PI / omega
    gen = PatternGenerator(NET, omega=omega, transition_time=transition_time)
    skill = GaitSkill(gen)
    t_stop = 2 * period + stop_phase / omega
    t_start = t_stop + transition_time + 2 * period
    t, pos, vel = run(skill, t_start + transition_time + 5 * period, [
        (t_stop, lambda s: s.walk(False)), (t_start, lambda s: s.walk(True))])
    step = np.abs(np.diff(pos, axis=0))
    walking = t[1:] <= t_stop
    limit = 1.5 * step[walking].max(axis=0)
    assert np.all(step < limit), (step.max(axis=0), limit)   # no jump, joint by joint
    accel = np.abs(np.diff(vel, axis=0))
    assert accel.max() < 3 * accel[walking].max()       # velocities continuous
    # velocities are the derivative of the published positions, also while blending
    np.testing.assert_allclose(np.gradient(pos[:, 1], TICK)[2:-2], vel[2:-2, 1],
                               atol=0.02 * np.abs(vel[:, 1]).max())
    standing = (t >= t_stop + transition_time + period + TICK) & (t < t_start)
    assert standing.any()
    np.testing.assert_allclose(pos[standing], np.tile(stand_posture(NET), (standing.sum(), 1)))
    np.testing.assert_array_equal(vel[standing], 0.0)
    late = t >= t_start + transition_time + 2 * period
    table = cycle_table(t[late], pos[late], vel[late])
    assert table['hip_amplitude'].size >= 2
    np.testing.assert_allclose(table['hip_amplitude'], 50.0, rtol=0.03)


def test_a_reversal_mid_blend_keeps_velocities_continuous():
    skill = GaitSkill(PatternGenerator(NET, omega=4.0, transition_time=1.0))
    t, pos, vel = run(skill, 6.0, [(1.0, lambda s: s.walk(False)),
                                   (1.6, lambda s: s.walk(True))])
    accel = np.abs(np.diff(vel, axis=0))
    assert accel.max() < 3 * accel[t[1:] < 1.0].max()
    assert not skill.in_transition and skill.posture.weight == 1.0


def test_walk_words_say_what_happened():
    blend = WalkStand([0.0, 0.0, 0.0])
    assert blend.set_walking(True, 0.0, 1.0) == 'already walking'
    assert blend.set_walking(False, 0.0, 1.0) == 'stopping'
    assert blend.set_walking(False, 0.5, 1.0) == 'already stopping'
    assert blend.set_walking(True, 0.5, 1.0) == 'reversed: walking again'
    blend.update(2.0)
    assert blend.set_walking(False, 2.0, 0.0) == 'stopping' and blend.standing
    assert blend.set_walking(False, 3.0, 1.0) == 'already standing'


def test_the_blend_lasts_at_least_three_and_a_half_radians_of_hip():
    assert blend_duration(0.0, 4.0) == pytest.approx(3.5 / 4.0)
    assert blend_duration(2.0, 4.0) == 2.0
    assert blend_duration(0.0, 4.0) < TWO_PI / 4.0


def test_the_prediction_of_the_output_is_the_output():
    skill = GaitSkill(PatternGenerator(NET, omega=4.0, transition_time=0.5))
    run(skill, 1.0, [(0.5, lambda s: s.walk(False))])
    offsets = [0.0, 0.1, 0.3, 0.6, 1.2]
    theta, dtheta = skill.predict(offsets, unit='rad')
    t0, got = skill.t, []
    for offset in offsets:
        skill.advance_to(t0 + offset)
        got.append(skill.output_in('rad'))
    np.testing.assert_allclose(theta, [g[0] for g in got], atol=1e-12)
    np.testing.assert_allclose(dtheta, [g[1] for g in got], atol=1e-12)
    assert skill.posture.standing
    np.testing.assert_allclose(theta[-1], np.radians(stand_posture(NET)))


def test_a_reversal_onto_a_longer_blend_turns_back_with_consistent_velocities():
    # issue 22 item 7: ω 4, transition_time 0, walk false; mid-blend transition_time 10 and
    # walk true: the new Hermite scaled ṡ by the longer duration and overshot below s = 0;
    # s was clamped and ṡ was not: 370 of 400 messages held the posture with 1.3 rad/s
    gen = PatternGenerator(NET, omega=4.0, transition_time=0.0)
    skill = GaitSkill(gen)
    stand = np.array(skill.posture.stand)

    def stop(s):
        s.walk(False)

    def reverse(s):
        s.gen.transition_time = 10.0
        assert s.walk(True) == 'reversed: walking again'
    t, p, v = run(skill, 4.0, [(0.0, stop), (0.4, reverse)])
    after = t > 0.4 + TICK
    # never the posture again once reversed
    assert np.all(np.abs(p[after] - stand).max(axis=1) > 1e-3)
    # the published velocity is the positions' derivative (no frozen position with velocity)
    dp = np.gradient(p, t, axis=0)
    assert np.abs(dp - v)[after][1:-1].max() < 0.05 * np.abs(v).max()


@pytest.mark.parametrize('seed', range(5))
def test_any_sequence_of_reversals_keeps_s_in_range_and_its_rate_its_derivative(seed):
    rng = np.random.default_rng(seed)
    posture = WalkStand([0.0], walking=True)
    t, walking, events = 0.0, True, []
    for _ in range(12):
        t += rng.uniform(0.01, 1.0)
        walking = not walking
        events.append((t, walking, rng.choice([0.05, 0.5, 1.0, 10.0, 100.0])))
    times = np.arange(0.0, t + 3.0, 1e-3)
    s, rate = [], []
    pending = list(events)
    for now in times:
        while pending and pending[0][0] <= now:
            at, walk, duration = pending.pop(0)
            posture.set_walking(walk, at, duration)
        posture.update(now)
        value, slope = posture.weight_at(now)
        s.append(value)
        rate.append(slope)
    s, rate = np.array(s), np.array(rate)
    assert np.all((0.0 <= s) & (s <= 1.0))
    # where s is at a bound, ṡ is 0; elsewhere ṡ is the derivative of s
    assert np.all(rate[(s == 0.0) | (s == 1.0)] == 0.0)
    derivative = np.gradient(s, times)
    assert np.abs(derivative - rate)[1:-1].max() < 0.05 * max(np.abs(rate).max(), 1.0)
