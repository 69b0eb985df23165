"""
``cpg_sim tune``: a search of the free walker's settings that anyone can rerun.

The search space maps onto the shipped files, a study runs in its storage with worker
processes, and its best trial writes files that load.
"""

import math

from cpg_gait.cli.cpg_sim import main
from cpg_gait.core.network import ConfigError, load_network
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.walker import tune
from cpg_gait.walker.body import load_controller
import pytest
import yaml

pytest.importorskip('mujoco')
optuna = pytest.importorskip('optuna')


def test_the_shipped_values_are_where_the_space_says():
    values = tune.shipped_values()
    robot = load_robot_map('walker')
    assert values['omega'] == robot.parameters['omega']
    assert values['feedback_hold'] == robot.parameters['feedback_hold']
    assert math.radians(values['touchdown_lag_deg']) == pytest.approx(robot.touchdown_lag)
    controller = load_controller(mode='free')
    assert math.radians(values['torso_pitch_deg']) == pytest.approx(controller.torso_pitch)
    assert 'hip_kp' not in tune.SPACE   # the client's gains are the baseline's, not searched
    for name, value in values.items():
        low, high, _, _ = tune.SPACE[name]
        assert low <= value <= high, name


def test_values_put_in_change_exactly_their_place():
    base = tune._base_files()
    files = tune.apply({'omega': 5.0, 'knee_swing': 50.0, 'lean_deg': 12.0,
                        'stance_ankle_deg': 3.0}, base)
    network, robot, controller = tune.build(files, base['map_dir'])
    assert robot.parameters['omega'] == 5.0
    assert controller.stance_ankle == pytest.approx(math.radians(3.0))
    hips = [robot.offset[robot.joint_names.index(n)] for n in ('right_hip', 'left_hip')]
    assert hips == [pytest.approx(math.radians(12.0))] * 2
    d, swing, stance = tune._knee_shape(files['network'])
    assert swing == pytest.approx(50.0, abs=0.01)   # the knee sets carry 3 decimals
    assert (d, stance) == pytest.approx(tune._knee_shape(base['network'])[::2], abs=0.01)
    assert base['map']['parameters']['omega'] != 5.0   # the base is left as it was
    with pytest.raises(ConfigError, match='not a tuned value'):
        tune.apply({'gravity': 1.0}, base)


def test_settings_the_package_refuses_score_below_any_walk():
    assert tune.objective({'lean_deg': 0.0, 'hip_amplitude': 0.8},
                          tune.Budget(0.2)) == tune.REFUSED


def test_a_study_runs_in_its_storage_and_its_best_writes_files_that_load(tmp_path):
    storage = f'sqlite:///{tmp_path / "study.db"}'
    best, written = tmp_path / 'best.yaml', tmp_path / 'files'
    assert main(['tune', '--trials', '3', '--workers', '2', '--duration', '0.3',
                 '--storage', storage, '--output', str(best), '--write', str(written),
                 '--no-progress']) == 0
    study = optuna.load_study(study_name='walker_free', storage=storage)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(complete) >= 3
    shipped = tune.shipped_values()   # the first trial (what the files lack is sampled)
    assert {k: study.trials[0].params[k] for k in shipped} == pytest.approx(shipped)
    result = yaml.safe_load(best.read_text())
    assert result['score'] == pytest.approx(study.best_value, abs=1e-3)
    robot = load_robot_map(str(written / 'walker.yaml'))
    load_network(robot.parameters['network_file'])
    load_controller(written / 'walker_controller_free.yaml')
    assert robot.parameters['omega'] == pytest.approx(result['values']['omega'], rel=1e-3)
    # the same storage resumes the study: more trials, the old ones kept
    assert main(['tune', '--trials', '4', '--workers', '1', '--duration', '0.3',
                 '--storage', storage, '--output', str(best), '--no-progress']) == 0
    assert len(optuna.load_study(study_name='walker_free', storage=storage).trials) >= 4


@pytest.mark.parametrize('args, words', [
    (['--trials', '0'], 'trials'),
    (['--workers', 'x'], 'workers'),
    (['--duration', '-1'], 'duration'),
    (['--speed', 'nan'], 'speed'),
    (['--link', 'udp'], 'link'),
    (['--link', 'dds:x'], 'latency'),
    (['--push', '1:100'], 'push'),
])
def test_bad_arguments_are_refused_in_one_line(args, words, capsys):
    assert main(['tune', *args]) == 2
    assert words in capsys.readouterr().err


def test_pushed_walks_add_their_mean_score():
    """A push that throws the walker adds less than one it survives."""
    values = tune.shipped_values()
    calm = tune.objective(values, tune.Budget(3.0))
    thrown = tune.objective(values, tune.Budget(3.0, pushes=((1.5, -600.0, 0.3),)))
    mild = tune.objective(values, tune.Budget(3.0, pushes=((1.5, 5.0, 0.2),)))
    assert calm > tune.NO_FALL   # stood 3 s: no fall
    assert mild == pytest.approx(2 * calm, abs=1.0)   # survived: as much again
    assert thrown < calm + tune.NO_FALL   # thrown over: no bonus, less time stood
