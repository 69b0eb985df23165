"""The network as data: the preset, the loader's refusals, derived couplings, units."""

import math
import os
from pathlib import Path
import subprocess
import sys

from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import default_network_path
from cpg_gait.core.network import load_network
from cpg_gait.core.network import MAX_FILE_BYTES
from cpg_gait.core.network import MAX_OSCILLATORS
from cpg_gait.core.network import network_from_dict
from cpg_gait.core.network import unit_factor
import numpy as np
import pytest
import yaml

NET = load_network()


def preset_dict():
    from cpg_gait.core.network import default_network_path
    return yaml.safe_load(default_network_path().read_text())


def test_the_preset_is_the_paper_in_degrees():
    assert NET.names == ('theta3', 'theta9', 'theta12') and NET.joints == (3, 9, 12)
    assert NET.unit == 'deg' and NET.hip == 1 and NET.halves == 2
    np.testing.assert_array_equal(NET.multiple, [2, 1, 2])
    assert NET.hip_amplitude == 50.0


def test_coupling_pairs_are_the_non_zero_entries():
    rows, cols, values = NET.same_pairs
    assert sorted(zip(rows.tolist(), cols.tolist(), values.tolist())) == [(0, 2, 0.1),
                                                                          (2, 0, 0.1)]
    rows, cols, _ = NET.cross_pairs
    assert sorted(zip(rows.tolist(), cols.tolist())) == [(0, 1), (1, 0), (1, 2), (2, 1)]
    assert NET.with_coupling_scale(0.0).same_pairs[0].size == 0


def test_amplitudes_set_the_hip_and_keep_its_sign():
    np.testing.assert_array_equal(NET.amplitudes(0), [-29.0, 50.0, 10.0])
    np.testing.assert_array_equal(NET.amplitudes(1, 30.0), [-10.0, 30.0, 29.0])


def test_unit_conversion_has_one_factor():
    assert unit_factor('deg', 'rad') == pytest.approx(math.pi / 180.0)
    assert unit_factor('rad', 'deg') == pytest.approx(180.0 / math.pi)
    assert unit_factor('deg', 'deg') == 1.0
    with pytest.raises(ConfigError, match='unknown angle unit'):
        unit_factor('grad', 'rad')
    rad = NET.in_unit('rad')
    np.testing.assert_allclose(rad.amplitude, np.radians(NET.amplitude))
    np.testing.assert_array_equal(rad.delta, NET.delta)


@pytest.mark.parametrize('change, reason', [
    (lambda d: d.update(unit='grad'), 'unit must be one of'),
    (lambda d: d['oscillators'][0].update(delta=float('nan')), 'non-finite'),
    (lambda d: d['oscillators'][0].update(delta=-0.1), 'damping delta must be > 0'),
    (lambda d: d['oscillators'][1].update(amplitude=0.0), 'amplitude must be non-zero'),
    (lambda d: d['oscillators'][0].pop('delta'), "lacks 'delta'"),
    (lambda d: d.update(hip='theta4'), 'is not one of the oscillators'),
    (lambda d: d.update(same_frequency_coupling=[[0, 1], [1, 0]]), 'must be a 3x3 matrix'),
    (lambda d: d['same_frequency_coupling'][0].__setitem__(0, 0.5), 'coupled to itself'),
    (lambda d: d.update(omega='fast'), 'omega must be a number'),
    (lambda d: d['oscillators'][0].update(amplitude=[1, 2, 3]), 'list of 1 or 2 numbers'),
])
def test_a_bad_network_is_refused_with_its_reason(change, reason):
    data = preset_dict()
    change(data)
    with pytest.raises(ConfigError, match=reason):
        network_from_dict(data)


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('oscillators: [\n')
    with pytest.raises(ConfigError, match='not valid YAML at line'):
        load_network(path)
    with pytest.raises(ConfigError, match='cannot read network file'):
        load_network(tmp_path / 'missing.yaml')


PRESET = default_network_path().read_text()


def load_in_a_process(path, timeout=20.0):
    """Return (exit code, stderr) of load_network(path) in a child with 1 GiB of memory."""
    code = ('import resource, sys\n'
            'resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))\n'
            'from cpg_gait.core.network import ConfigError, load_network\n'
            'try:\n'
            '    load_network(sys.argv[1])\n'
            'except ConfigError as err:\n'
            '    print(err, file=sys.stderr)\n'
            '    sys.exit(3)\n')
    done = subprocess.run([sys.executable, '-c', code, str(path)], capture_output=True,
                          text=True, timeout=timeout)
    return done.returncode, done.stderr.strip()


def test_the_preset_loads():
    net = load_network()
    assert net.size == 3 and net.unit == 'deg'


def test_a_file_over_the_size_limit_is_refused(tmp_path):
    big = tmp_path / 'big.yaml'
    big.write_text(PRESET + '#' * (MAX_FILE_BYTES + 1 - len(PRESET.encode())) + '\n')
    with pytest.raises(ConfigError, match=f'larger than {MAX_FILE_BYTES} bytes'):
        load_network(big)
    fits = tmp_path / 'fits.yaml'
    fits.write_text(PRESET + '#' * (MAX_FILE_BYTES - 2 - len(PRESET.encode())) + '\n')
    assert os.path.getsize(fits) <= MAX_FILE_BYTES
    assert load_network(fits).size == 3


def test_dev_zero_is_refused_at_once():
    code, err = load_in_a_process('/dev/zero')
    assert code == 3, err
    assert 'not a regular file' in err


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / 'net.fifo'
    os.mkfifo(fifo)
    try:
        code, err = load_in_a_process(fifo, timeout=20.0)
    finally:   # never leave a child blocked on the FIFO
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass
    assert code == 3, err
    assert 'not a regular file' in err


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(ConfigError, match='not a regular file'):
        load_network(tmp_path)


def test_alias_bomb_of_oscillators_is_refused_before_building_matrices(tmp_path):
    # 10^5 oscillators in 400 kB: old code built 10^5 x 10^5 matrices (74.5 GiB)
    text = ('x: &x {name: x, delta: 0.1, amplitude: 1.0}\n'
            'oscillators: [' + ', '.join(['*x'] * 100_000) + ']\n')
    assert len(text) < MAX_FILE_BYTES
    path = tmp_path / 'bomb.yaml'
    path.write_text(text)
    code, err = load_in_a_process(path)
    assert code == 3, err
    # refused before any oscillator is looked at: the aliases expand beyond the bound
    assert 'YAML aliases are expanded' in err
    assert MAX_OSCILLATORS < 100_000


def test_alias_bomb_of_a_matrix_is_refused(tmp_path):
    row = '[' + ', '.join(['0.0'] * 1000) + ']'
    text = (PRESET + '\nbig_row: &r ' + row + '\n'
            'cross_frequency_coupling: [' + ', '.join(['*r'] * 100_000) + ']\n')
    text = text.replace('cross_frequency_coupling:\n', 'old_cross:\n', 1)
    path = tmp_path / 'matrix.yaml'
    path.write_text(text)
    code, err = load_in_a_process(path)
    assert code == 3, err
    assert 'YAML aliases are expanded' in err


def test_not_utf8_is_refused(tmp_path):
    path = tmp_path / 'latin.yaml'
    path.write_bytes(PRESET.encode() + b'# caf\xe9\n')
    with pytest.raises(ConfigError, match='not UTF-8'):
        load_network(path)


def test_unreadable_file_names_the_path(tmp_path):
    with pytest.raises(ConfigError, match='cannot read network file'):
        load_network(Path(tmp_path) / 'missing.yaml')
