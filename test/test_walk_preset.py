"""The walking preset: its knee sets, its clearance on the simulated cycle, its rerun."""

import math

from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.network import config_dir, load_network, network_from_dict
from cpg_gait.core.swing_clearance import MIN_CLEARANCE
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.walker.walk_preset import (clear_span, clear_spans, clearance, default_base,
                                         knee_sets, limit_cycle, PAPER_SHAPE, preset_dict,
                                         PresetSearch, speed_ceiling, static_knee_torque,
                                         thigh_bias, write_preset)
import numpy as np
import pytest

BIAS = math.radians(5.0)  # the shipped preset was searched at --thigh-bias-deg 5
WALKER = ('walker', 0.45, 0.50, BIAS)
PAPER = ('paper', DEFAULT_MODEL)


def test_knee_sets_reproduce_table_2_from_the_papers_numbers():
    sets = knee_sets(*PAPER_SHAPE)
    assert sets['theta3'] == ([-29.0, -10.0], [32.0, 13.0])
    assert sets['theta12'] == ([10.0, 29.0], [-13.0, -32.0])
    paper = load_network()
    np.testing.assert_allclose(network_from_dict(preset_dict(default_base(), *PAPER_SHAPE))
                               .amplitude, paper.amplitude)


def test_knee_sets_are_continuous_at_the_switch():
    for x in ((3, 61, 23), (1.9, 98.6, 5.8)):
        for amplitude, offset in knee_sets(*x).values():
            assert amplitude[0] + offset[0] == pytest.approx(amplitude[1] + offset[1])


@pytest.mark.parametrize('hip_amplitude', [20.0, 35.0, 50.0])
def test_shipped_preset_clears_mid_swing_where_the_papers_does_not(hip_amplitude):
    preset = load_network(config_dir() / 'hip_knee_walk.yaml')
    cycle = limit_cycle(preset, hip_amplitude)
    for geometry in (PAPER, WALKER):
        assert clearance(*cycle, geometry) >= MIN_CLEARANCE * 0.95, geometry[0]
    assert speed_ceiling(*cycle, 0.45, 0.50, BIAS) >= 0.95
    paper_cycle = limit_cycle(load_network(), hip_amplitude)
    assert speed_ceiling(*paper_cycle, 0.45, 0.50, 0.0) < 0.5  # the early touchdown


def the_walker_as_held():
    """Return the walker's legs at the controller's thigh bias, and its map's touchdown lag."""
    from cpg_gait.walker.body import load_controller
    robot = load_robot_map('walker_boom')
    bias = thigh_bias(robot, load_controller())
    return ('walker', robot.leg_model.femur, robot.leg_model.tibia, bias), robot.touchdown_lag


def test_no_cycle_clears_the_whole_swing():
    # where the legs change roles the clearance changes sign: a span of 1 is impossible
    held, map_lag = the_walker_as_held()
    for network in (load_network(), load_network(config_dir() / 'hip_knee_walk.yaml')):
        cycle = limit_cycle(network, 40.0)
        for geometry in (PAPER, WALKER, held):
            for lag in (0.0, map_lag):
                assert clear_span(*cycle, geometry, lag) < 1.0
                assert clearance(*cycle, geometry, 0.0, lag) < MIN_CLEARANCE


def test_shipped_preset_clears_most_of_the_swing_where_the_walker_lands():
    # the walker as the controller holds it, its swing timed from its robot map's touchdown
    # lag; the paper's kinematics from the hip's extremes
    walker, lag = the_walker_as_held()
    assert walker[3] == pytest.approx(math.radians(10.0))  # the bias the README's table has
    preset = clear_spans(load_network(config_dir() / 'hip_knee_walk.yaml'), (20.0, 50.0),
                         walker, lag)
    paper = clear_spans(load_network(), (20.0, 50.0), walker, lag)
    for amplitude in (20.0, 50.0):
        assert preset[amplitude][1] >= 0.8  # the walker's swing but its first and last tenth
        assert preset[amplitude][0] >= 0.5
        assert paper[amplitude][0] < 0.45  # the paper's own legs clear less of the swing
    cycle = limit_cycle(load_network(config_dir() / 'hip_knee_walk.yaml'), 50.0)
    assert clearance(*cycle, walker, 0.1, lag) >= MIN_CLEARANCE
    assert clearance(*cycle, walker, 0.1) < 0.0  # timed from the hip's extremes it does not


def test_stance_knee_torque_grows_with_flexion():
    torques = [static_knee_torque(math.radians(f), 0.45, 0.5, 23.66) for f in (0, 6, 13, 23)]
    assert torques[0] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(torques) > 0)
    assert torques[3] > 12.5  # the paper's 23 deg: beyond a quarter of the 50 N*m knee


def test_the_search_scores_the_preset_above_the_paper_and_writes_it(tmp_path):
    search = PresetSearch(default_base(), [20.0, 50.0], (0.45, 0.5, BIAS, 50.0, 23.66))
    assert 10.0 < search.max_stance < 23.0  # the budget forbids the paper's stance knee
    preset = (1.9, 98.6, 5.8)
    assert search.score(preset) > search.score((3.0, 61.0, min(23.0, search.max_stance)))
    path = tmp_path / 'walk.yaml'
    write_preset(path, default_base(), preset, search, search.metrics(*preset), 'test', 0.25)
    written = load_network(path)
    np.testing.assert_allclose(written.amplitude[:, 0], [-48.35, -1.95])
    assert 'cpg_sim walk-preset test' in path.read_text()
