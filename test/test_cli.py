"""The offline simulator ``cpg_sim``: outputs, measured numbers and its errors."""

import json
import math
import os
from pathlib import Path
import subprocess
import sys

from cpg_gait.cli.cpg_sim import main
from cpg_gait.core.analysis import cycle_table
import numpy as np
import pytest

CPG_SIM = Path(sys.executable).parent / 'cpg_sim'
HEADER = 't,theta3,theta9,theta12,dtheta3,dtheta9,dtheta12'


def read_csv(path):
    lines = Path(path).read_text().splitlines()
    assert lines[0] == HEADER
    return np.loadtxt(path, delimiter=',', skiprows=1)


def test_simulate_writes_the_gait_in_radians(tmp_path):
    csv = tmp_path / 'run.csv'
    assert main(['simulate', '--omega', '2', '--hip-amplitude-deg', '40', '--duration', '20',
                 '--csv', str(csv)]) == 0
    data = read_csv(csv)
    assert np.all(np.diff(data[:, 0]) <= 0.01 + 1e-9)
    table = cycle_table(data[:, 0], data[:, 1:4], data[:, 4:7])
    np.testing.assert_allclose(table['hip_amplitude'], math.radians(40), rtol=0.01)
    np.testing.assert_allclose(table['period'], math.pi, rtol=0.01)
    # velocities are the derivative of the angles, in rad/s
    derivative = np.gradient(data[:, 2], data[:, 0])
    np.testing.assert_allclose(derivative[5:-5], data[5:-5, 5], atol=0.01)


def test_perturb_and_at_events_reach_the_run(tmp_path):
    plain, kicked = tmp_path / 'plain.csv', tmp_path / 'kicked.csv'
    common = ['simulate', '--duration', '30']
    assert main(common + ['--csv', str(plain)]) == 0
    assert main(common + ['--perturb', '10:12:0:0.35', '--at', '20:omega=2',
                          '--csv', str(kicked)]) == 0
    a, b = read_csv(plain), read_csv(kicked)
    before = a[:, 0] < 10 - 1e-9
    np.testing.assert_array_equal(a[before], b[before])
    i = np.searchsorted(a[:, 0], 10.0 + 1e-9)
    assert b[i, 6] - a[i, 6] == pytest.approx(0.35, abs=0.02)
    late = b[:, 0] > 25
    table = cycle_table(b[late, 0], b[late, 1:4], b[late, 4:7])
    np.testing.assert_allclose(table['period'], math.pi, rtol=0.01)


def test_coupling_scale_zero_is_one_option_away(tmp_path):
    csv = tmp_path / 'u.csv'
    assert main(['simulate', '--coupling-scale', '0', '--duration', '20', '--perturb',
                 '1:3:0:0.35', '--csv', str(csv), '--start', 'rest']) == 0
    assert read_csv(csv).shape[1] == 7


def test_plot_option_writes_a_png(tmp_path):
    png = tmp_path / 'p.png'
    assert main(['simulate', '--duration', '7', '--csv', str(tmp_path / 'p.csv'),
                 '--plot', str(png)]) == 0
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_simulate_plot_names_the_joints_and_marks_every_event(tmp_path, monkeypatch):
    from cpg_gait.cli import figures
    drawn = []
    real = figures.plot_trajectory
    monkeypatch.setattr(figures, 'plot_trajectory',
                        lambda *a, **k: drawn.append(real(*a, **k)))
    png = tmp_path / 'p.png'
    assert main(['simulate', '--omega', '4', '--duration', '10', '--csv',
                 str(tmp_path / 'p.csv'), '--plot', str(png), '--at', '2:walk=false',
                 '--at', '4:walk=true', '--touchdown', '6.1:b', '--at', '7:speed=0.5',
                 '--perturb', '9:3:0:0.35']) == 0
    (plot,) = drawn
    assert plot['traces'] == ['knee θ3', 'hip θ9', 'knee θ12']
    assert plot['events'] == [(2.0, 'walk=false'), (4.0, 'walk=true'), (6.1, 'touchdown b'),
                              (7.0, 'speed=0.5'), (9.0, 'kick θ3')]
    assert plot['legend_outside']
    assert 'cpg_sim' not in plot['title'] and 'ω = 4 rad/s' in plot['title'] \
        and 'A_h = 50°' in plot['title']


def test_step_length_json(capsys):
    assert main(['step-length', '--hip-amplitude-deg', '50', '40', '30', '--json']) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r['hip_amplitude_deg'] for r in rows] == [50.0, 40.0, 30.0]
    assert [round(r['step_length_m'], 2) for r in rows] == [0.63, 0.51, 0.38]


BAD = [
    (['simulate', '--omega', '0', '--csv', 'x.csv'], 'omega'),
    (['simulate', '--omega', '-2', '--csv', 'x.csv'], 'omega'),
    (['simulate', '--omega', 'nan', '--csv', 'x.csv'], 'omega'),
    (['simulate', '--omega', 'inf', '--csv', 'x.csv'], 'omega'),
    (['simulate', '--hip-amplitude-deg', '95', '--csv', 'x.csv'], 'hip amplitude'),
    (['simulate', '--hip-amplitude-deg', '0', '--csv', 'x.csv'], 'hip amplitude'),
    (['simulate', '--hip-amplitude-deg', 'NaN', '--csv', 'x.csv'], 'hip amplitude'),
    (['simulate', '--duration', '-1', '--csv', 'x.csv'], 'duration'),
    (['simulate', '--dt', '0.5', '--csv', 'x.csv'], 'dt'),
    (['simulate', '--start', 'standing', '--csv', 'x.csv'], 'standing'),
    (['simulate', '--coupling-scale', '-1', '--csv', 'x.csv'], 'coupling scale'),
    (['simulate', '--perturb', '1:7:0:0.3', '--csv', 'x.csv'], "unknown joint '7'"),
    (['simulate', '--perturb', '1:3:0', '--csv', 'x.csv'], 'T:J:DTHETA:DTHETADOT'),
    (['simulate', '--perturb', '1:3:x:0', '--csv', 'x.csv'], 'DTHETA'),
    (['simulate', '--perturb', '1:3:0:nan', '--csv', 'x.csv'], 'DTHETADOT'),
    (['simulate', '--at', '5:sped=3', '--csv', 'x.csv'], "unknown setting 'sped'"),
    (['simulate', '--at', '5omega=3', '--csv', 'x.csv'], 'T:SETTING=VALUE'),
    (['simulate', '--at', '5:walk=maybe', '--csv', 'x.csv'], "'maybe'"),
    (['simulate', '--at', '5:speed=-1', '--csv', 'x.csv'], 'speed'),
    (['simulate', '--at', '5:speed=nan', '--csv', 'x.csv'], 'speed'),
    (['simulate', '--touchdown', '5:c', '--csv', 'x.csv'], 'T:LEG'),
    (['simulate', '--touchdown', 'x:a', '--csv', 'x.csv'], 'time'),
    (['simulate', '--phase-reset-gain', '2', '--csv', 'x.csv'], 'phase_reset_gain'),
    (['simulate', '--max-phase-reset', '0', '--csv', 'x.csv'], 'max_phase_reset'),
    (['simulate', '--phase-reset-spread', '0', '--csv', 'x.csv'], 'phase_reset_spread'),
    (['simulate', '--at', '5:omega=-3', '--csv', 'x.csv'], 'omega'),
    (['simulate', '--at', '5:hip_amplitude_deg=200', '--csv', 'x.csv'], 'hip amplitude'),
    (['simulate', '--config', '/nonexistent/net.yaml', '--csv', 'x.csv'], 'cannot read'),
    (['step-length', '--hip-amplitude-deg', 'abc'], "'abc'"),
    (['simulate'], '--csv'),
]


@pytest.mark.parametrize('argv, word', BAD)
def test_wrong_input_exits_2_with_one_line_naming_it(argv, word, capsys, tmp_path,
                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith('cpg_sim: error: ') and word in err[0]
    assert not (tmp_path / 'x.csv').exists()


def test_unreadable_and_malformed_config(tmp_path, capsys):
    bad_yaml = tmp_path / 'bad.yaml'
    bad_yaml.write_text('oscillators: [\n')
    wrong = tmp_path / 'wrong.yaml'
    wrong.write_text('unit: deg\noscillators:\n  - {name: a, delta: -1, amplitude: 3}\n')
    for path, word in ((bad_yaml, 'not valid YAML'), (wrong, 'delta')):
        assert main(['simulate', '--config', str(path), '--csv', str(tmp_path / 'o.csv')]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0], err


def test_console_script_runs_as_a_process(tmp_path):
    csv = tmp_path / 'p.csv'
    done = subprocess.run([str(CPG_SIM), 'simulate', '--duration', '5', '--csv', str(csv)],
                          capture_output=True, text=True, env=dict(os.environ), timeout=60)
    assert done.returncode == 0, done.stderr
    assert read_csv(csv).shape == (501, 7)
    bad = subprocess.run([str(CPG_SIM), 'simulate', '--omega', '-1', '--csv', str(csv)],
                         capture_output=True, text=True, env=dict(os.environ), timeout=60)
    assert bad.returncode == 2
    assert bad.stderr.strip() == "cpg_sim: error: omega must be >= 0.5, got '-1'"


def test_a_network_that_cannot_be_integrated_exits_2(tmp_path, capsys):
    from cpg_gait.core.network import default_network_path
    path = tmp_path / 'fast.yaml'
    path.write_text(default_network_path().read_text().replace('delta: 0.1,', 'delta: 1e308,'))
    assert main(['simulate', '--config', str(path), '--csv', str(tmp_path / 'o.csv')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'too fast to integrate' in err[0], err


def test_walk_speed_and_touchdown_events_replay_the_skill(tmp_path):
    plain, replay = tmp_path / 'plain.csv', tmp_path / 'replay.csv'
    common = ['simulate', '--omega', '4', '--duration', '9']
    assert main(common + ['--csv', str(plain)]) == 0
    assert main(common + ['--at', '1:walk=false', '--at', '3:walk=true',
                          '--touchdown', '4.9:b', '--at', '6:speed=0.5',
                          '--csv', str(replay)]) == 0
    a, b = read_csv(plain), read_csv(replay)
    standing = (b[:, 0] > 1 + 1.0 + 0.01) & (b[:, 0] < 3)   # transition_time 1 s
    assert np.abs(b[standing, 1:4] - np.radians([3.0, 0.0, -3.0])).max() < 1e-9
    np.testing.assert_array_equal(b[standing, 4:7], 0.0)
    # the touchdown moved the phase: the hip's next maximum comes earlier than without it
    assert not np.allclose(a[(a[:, 0] > 5) & (a[:, 0] < 6)], b[(b[:, 0] > 5) & (b[:, 0] < 6)])
    late = b[:, 0] > 7.5
    table = cycle_table(b[late, 0], b[late, 1:4], b[late, 4:7])
    from cpg_gait.core.kinematics import step_length
    np.testing.assert_allclose(step_length(table['hip_amplitude']) * 2 / table['period'], 0.5,
                               rtol=0.03)
