"""
Every loader of an outside file refuses what it cannot use at once, in one line (issue 22).

The network file, the robot map, the calibration table and the walker's controller file all
read through :mod:`cpg_gait.core.files`: a FIFO, a device or a directory is refused without
reading, at most a bounded number of bytes is read, text that is not UTF-8 is refused, and a
YAML document that its aliases expand beyond a bounded number of values is refused before
any value is looked at or printed. Error messages show a value from a file cut short.
"""

import os
from pathlib import Path
import subprocess
import sys

from cpg_gait.core.calibration_table import CalibrationTable, load_table, table_for
from cpg_gait.core.files import count_values, MAX_YAML_VALUES, parse_yaml, shown
from cpg_gait.core.network import config_dir, ConfigError, load_network
from cpg_gait.core.pattern_generator import PatternGenerator
import numpy as np
import pytest
import yaml

NET = load_network()
#: loader name -> (module, function, the package's own file)
LOADERS = {
    'network': ('cpg_gait.core.network', 'load_network', 'hip_knee.yaml'),
    'robot_map': ('cpg_gait.robot.robot_map', 'load_robot_map', 'robots/walker.yaml'),
    'calibration': ('cpg_gait.core.calibration_table', 'load_table',
                    'hip_knee_calibration.yaml'),
    'controller': ('cpg_gait.walker.body', 'load_controller', 'walker_controller.yaml'),
}


def bomb(width=9, depth=9):
    """Return a YAML flow list whose aliases expand to width**depth numbers (under 500 bytes)."""
    parts = ['&a0 [' + ', '.join(['1.0'] * width) + ']']
    for k in range(1, depth):
        parts.append(f'&a{k} [' + ', '.join([f'*a{k - 1}'] * width) + ']')
    return '[' + ', '.join(parts) + ']'


def load_in_a_process(loader, path):
    """
    Return (exit code, stderr) of a loader on ``path`` in a child with 1 GiB of memory.

    Exit 3 is a ConfigError (its message on stderr); a hang is caught by the generous
    timeout, which bounds no duration the test measures.
    """
    module, function, _ = LOADERS[loader]
    code = ('import resource, sys\n'
            'resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))\n'
            'from cpg_gait.core.network import ConfigError\n'
            f'from {module} import {function} as load\n'
            'try:\n'
            '    load(sys.argv[1])\n'
            'except ConfigError as err:\n'
            '    print(err, file=sys.stderr)\n'
            '    sys.exit(3)\n')
    try:
        done = subprocess.run([sys.executable, '-c', code, str(path)], capture_output=True,
                              text=True, timeout=120.0)
    except subprocess.TimeoutExpired:
        pytest.fail(f'the {loader} loader hung on {path}')
    return done.returncode, done.stderr.strip()


def package_text(loader):
    return (config_dir() / LOADERS[loader][2]).read_text()


#: Where each loader's file can take a bomb: (the text to replace, its replacement with {}).
BOMB_SITES = {
    'network': [('omega: 1.0', 'omega: {}'), ('unit: deg', 'unit: deg\nextra: {}')],
    'robot_map': [('thigh: 0.45', 'thigh: {}'),
                  ('description: dm_control suite walker (planar biped), free, with sensory '
                   'feedback',
                   'description: {}')],
    'calibration': [('unit: deg', 'unit: {}'), ('fingerprint: ', 'comment: {}\nfingerprint: ')],
    'controller': [('torso_pitch_deg: 0.0', 'torso_pitch_deg: {}'),
                   ('hung_height_m: 0.3', 'hung_height_m: {}')],
}


@pytest.mark.parametrize('loader, site', [(loader, k) for loader in LOADERS
                                          for k in range(2)])
def test_an_alias_bomb_is_refused_at_once_by_every_loader(loader, site, tmp_path):
    # issue 22 item 4: 460 bytes of aliases (9^9 numbers) as a robot map's leg length hung
    # start-up, RSS growing past 1 GB while the error message built repr() of the value
    old, new = BOMB_SITES[loader][site]
    text = package_text(loader)
    assert old in text
    path = tmp_path / 'bomb.yaml'
    path.write_text(text.replace(old, new.format(bomb()), 1))
    code, err = load_in_a_process(loader, path)
    assert code == 3, err
    assert 'aliases' in err and len(err) < 400, err


@pytest.mark.parametrize('loader', LOADERS)
def test_a_value_from_a_file_is_never_printed_whole(loader, tmp_path):
    # below the bound on values, a wrong value is still shown cut short
    old, new = BOMB_SITES[loader][0]
    path = tmp_path / 'long.yaml'
    path.write_text(package_text(loader).replace(old, new.format(bomb(30, 3)), 1))
    code, err = load_in_a_process(loader, path)
    assert code == 3, err
    assert len(err) < 600 and '...' in err, err


@pytest.mark.parametrize('loader', LOADERS)
def test_a_fifo_is_refused_without_waiting_for_a_writer(loader, tmp_path):
    # issue 22 items 5 and 6: a FIFO as robot_file (or controller_file) hung start-up
    fifo = tmp_path / 'file.fifo'
    os.mkfifo(fifo)
    try:
        code, err = load_in_a_process(loader, fifo)
    finally:   # never leave a child blocked on the FIFO
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass
    assert code == 3, err
    assert 'not a regular file' in err


@pytest.mark.parametrize('loader', LOADERS)
@pytest.mark.parametrize('special', ['/dev/zero', 'directory'])
def test_devices_and_directories_are_refused(loader, special, tmp_path):
    # /dev/zero as a controller file was read at 350 MB/s into a MemoryError
    path = tmp_path if special == 'directory' else Path(special)
    code, err = load_in_a_process(loader, path)
    assert code == 3, err
    assert 'not a regular file' in err


@pytest.mark.parametrize('loader', LOADERS)
def test_not_utf8_and_constructor_errors_are_refused_in_words(loader, tmp_path):
    path = tmp_path / 'latin.yaml'
    path.write_bytes(package_text(loader).encode() + b'# caf\xe9\n')
    code, err = load_in_a_process(loader, path)
    assert code == 3 and 'not UTF-8' in err, err
    # an integer of more than 4300 digits and a date of month 13 raised a bare ValueError
    for value in ('1' * 5000, '2001-13-45'):
        path.write_text(package_text(loader) + f'\nextra_value: {value}\n')
        code, err = load_in_a_process(loader, path)
        assert code == 3 and 'not valid YAML' in err and len(err) < 400, err


def test_the_value_count_stops_at_its_bound():
    inner = [1.0] * 10
    shared = [inner] * 10
    assert count_values([shared] * 10, 10_000) == 1 + 10 + 100 + 1000
    loop = []
    loop.append(loop)
    assert count_values(loop, 50) == 51
    assert count_values({'a': [1, 2]}, 10) == 5
    with pytest.raises(ConfigError, match='aliases'):
        parse_yaml(bomb(), 'file', 'x.yaml', error=ConfigError)
    assert parse_yaml('a: [1, 2]', 'file', 'x.yaml') == {'a': [1, 2]}
    assert MAX_YAML_VALUES >= 10 * count_values(
        yaml.safe_load(package_text('calibration')), MAX_YAML_VALUES)


def test_shown_is_short_and_never_builds_the_whole_repr():
    huge = [[[1.0] * 1000] * 1000] * 1000  # 10^9 values shared: repr() would never end
    assert len(shown(huge)) <= 80
    assert shown('x' * 10_000).endswith('...') and len(shown('x' * 10_000)) < 100
    assert shown(1.5) == '1.5'


# -- the calibration table (issue 22 item 12) ---------------------------------------------------

def corrupt_table(tmp_path, monkeypatch, edit):
    """Put the package's table, changed by ``edit(data)``, where table_for looks for it."""
    import cpg_gait.core.calibration_table as module
    data = yaml.safe_load(package_text('calibration'))
    edit(data)
    (tmp_path / 'hip_knee_calibration.yaml').write_text(yaml.safe_dump(data))
    monkeypatch.setattr(module, 'config_dir', lambda: tmp_path)
    monkeypatch.setattr(module, '_TABLES', {})
    return tmp_path / 'hip_knee_calibration.yaml'


def one_half(data):
    data['q'] = [[cell[:1] for cell in row] for row in data['q']]
    data['Omega'] = [[cell[:1] for cell in row] for row in data['Omega']]


def one_column(data):
    for key in ('q', 'Omega'):
        data[key] = [[[half[:1] for half in cell] for cell in row] for row in data[key]]


def omega_times(factor):
    def edit(data):
        data['Omega'] = (np.array(data['Omega']) * factor).tolist()
    return edit


def unit(value):
    def edit(data):
        data['unit'] = value
    return edit


@pytest.mark.parametrize('edit, words', [
    (one_half, 'the network has 2 x 3'),
    (one_column, 'the network has 2 x 3'),
    (omega_times(50.0), 'factor on Omega of 50'),
    (omega_times(1e-3), 'factor on Omega of 10'),
    (unit('furlong'), 'unit must be one of'),
])
def test_a_corrupted_calibration_table_is_refused_in_words(edit, words, tmp_path, monkeypatch):
    # one half only ended in an IndexError (node and cpg_sim); one column was broadcast to
    # every oscillator; Omega x 50 froze the output, the guard tripping 100 times a second
    corrupt_table(tmp_path, monkeypatch, edit)
    with pytest.raises(ConfigError, match=words):
        PatternGenerator(NET, omega=0.5)


def test_a_table_in_rad_is_read_in_rad(tmp_path, monkeypatch):
    # unit: rad was ignored: its grid was read as degrees
    def in_rad(data):
        data['unit'] = 'rad'
        data['hip_amplitude'] = np.radians(data['hip_amplitude']).tolist()
    corrupt_table(tmp_path, monkeypatch, in_rad)
    table = table_for(NET)
    assert table.unit == 'deg'
    assert table.limits[1] == pytest.approx((7.0, 80.0))
    reference = load_table(config_dir() / 'hip_knee_calibration.yaml')
    np.testing.assert_allclose(table.correction(2.0, 33.0).q,
                               reference.correction(2.0, 33.0).q, rtol=1e-9)
    # a table whose grid claims rad for degree numbers covers no gait of the node
    corrupt_table(tmp_path, monkeypatch, unit('rad'))
    with pytest.raises(ConfigError, match='hip amplitude .* outside'):
        PatternGenerator(NET)


def test_cpg_sim_reports_a_corrupted_table_in_one_line(tmp_path, monkeypatch, capsys):
    from cpg_gait.cli.cpg_sim import main
    corrupt_table(tmp_path, monkeypatch, one_half)
    assert main(['simulate', '--duration', '0.1', '--csv', str(tmp_path / 'out.csv')]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith('cpg_sim: error:') and 'calibration table' in err
    assert len(err.splitlines()) == 1


def test_calibration_table_values_are_checked():
    q = np.ones((2, 2, 2, 3))
    with pytest.raises(ConfigError, match='fingerprint'):
        CalibrationTable(['x'] * 10, [1.0, 2.0], [10.0, 20.0], 'deg', q, q)
    with pytest.raises(ConfigError, match='increasing grid'):
        CalibrationTable('abc', [1.0, float('inf')], [10.0, 20.0], 'deg', q, q)
    with pytest.raises(ConfigError, match='numbers'):
        CalibrationTable('abc', [1.0, 2.0], [10.0, 20.0], 'deg', [['a']], q)
    with pytest.raises(ConfigError, match='same shape'):
        CalibrationTable('abc', [1.0, 2.0], [10.0, 20.0], 'deg', q, np.ones((2, 2, 1, 3)))


# -- the walker's controller file (issue 22 item 6) ---------------------------------------------

@pytest.mark.parametrize('old, new, words', [
    ('torso_pitch_deg: 0.0', "torso_pitch_deg: 'forward'", 'torso_pitch_deg must be a number'),
    ('torso_pitch_deg: 0.0', 'torso_pitch_deg: 90.0', 'torso_pitch_deg must be a finite'),
    ('gains:\n  hip: {kp: 600.0, kd: 40.0}\n  knee: {kp: 400.0, kd: 20.0}\n'
     '  ankle: {kp: 150.0, kd: 5.0}', 'gains: [600.0, 40.0]', 'gains must map'),
    ('hip: {kp: 600.0, kd: 40.0}', 'hip: [600.0, 40.0]', 'gains.hip needs numbers kp and kd'),
    ('hip: {kp: 600.0, kd: 40.0}', 'hip: {kp: 1.0e+308, kd: 40.0}', 'gains.hip: kp must be'),
    ('hip: {kp: 600.0, kd: 40.0}', "hip: {kp: '600', kd: 40.0}", 'kp must be a number'),
    ('hip_height_m', 'hip_height_m', None),
    ('hung_height_m: 0.3', 'hung_height_m: 1.0e+308', 'hung_height_m must be a finite number'),
    ('hung_height_m: 0.3', 'hung_height_m: .inf', 'hung_height_m must be a finite number'),
    ('bias_feedforward: true', "bias_feedforward: 'false'", 'bias_feedforward must be true'),
    ('loaded_force_n: 50.0', 'loaded_force_n: 1.0', 'unloaded_force_n (5 N) must not exceed'),
    ('unload_time_s: 0.1', 'unload_time_s: 1.0e+9', 'unload_time_s must be'),
    ('scuff_force_n: 1.0', 'scuf_force_n: 1.0', 'unknown key'),
    ('boom: {kp: 2000.0, kd: 200.0}', 'boom: 2000.0', 'boom needs numbers kp and kd'),
])
def test_bad_controller_values_are_refused_in_words(old, new, words, tmp_path):
    from cpg_gait.walker.body import load_controller
    text = package_text('controller')
    if words is None:   # the package's own file loads
        assert load_controller().hung_height == 0.3
        return
    assert old in text
    path = tmp_path / 'controller.yaml'
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=words.replace('(', r'\(').replace(')', r'\)')):
        load_controller(path)


# -- a missing mujoco (issue 22 item 15) --------------------------------------------------------

def run_without(module, code):
    """Return (exit code, stderr) of ``code`` run with ``module`` impossible to import."""
    prologue = f'import sys\nsys.modules[{module!r}] = None\n'
    done = subprocess.run([sys.executable, '-c', prologue + code], capture_output=True,
                          text=True, timeout=120.0)
    return done.returncode, done.stderr.strip()


def test_cpg_sim_walk_without_mujoco_says_so_in_one_line():
    code, err = run_without('mujoco', 'from cpg_gait.cli.cpg_sim import main\n'
                                      "sys.exit(main(['walk', '--duration', '1']))\n")
    assert code == 2, err
    assert err.splitlines() == [err] and 'mujoco is not installed' in err, err
    assert 'Traceback' not in err


def test_walker_sim_without_mujoco_says_so_in_one_line():
    code, err = run_without('mujoco', 'from cpg_gait.ros.walker_sim import main\n'
                                      "sys.exit(main(['walker_sim']))\n")
    assert code == 1, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and 'ERROR' in lines[0] and 'mujoco is not installed' in lines[0], err
