"""Reading network files: bounded size, regular files only, bounded oscillator count."""

import os
from pathlib import Path
import subprocess
import sys

from cpg_gait.network import ConfigError, default_network_path, load_network
from cpg_gait.network import MAX_FILE_BYTES, MAX_OSCILLATORS
import pytest

PRESET = default_network_path().read_text()


def load_in_a_process(path, timeout=20.0):
    """Return (exit code, stderr) of load_network(path) in a child with 1 GiB of memory."""
    code = ('import resource, sys\n'
            'resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))\n'
            'from cpg_gait.network import ConfigError, load_network\n'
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
    assert f'100000 oscillators, more than the {MAX_OSCILLATORS}' in err


def test_alias_bomb_of_a_matrix_is_refused_by_its_shape(tmp_path):
    row = '[' + ', '.join(['0.0'] * 1000) + ']'
    text = (PRESET + '\nbig_row: &r ' + row + '\n'
            'cross_frequency_coupling: [' + ', '.join(['*r'] * 100_000) + ']\n')
    text = text.replace('cross_frequency_coupling:\n', 'old_cross:\n', 1)
    path = tmp_path / 'matrix.yaml'
    path.write_text(text)
    code, err = load_in_a_process(path)
    assert code == 3, err
    assert 'cross_frequency_coupling must be a 3x3 matrix' in err and '100000 rows' in err


def test_not_utf8_is_refused(tmp_path):
    path = tmp_path / 'latin.yaml'
    path.write_bytes(PRESET.encode() + b'# caf\xe9\n')
    with pytest.raises(ConfigError, match='not UTF-8'):
        load_network(path)


def test_unreadable_file_names_the_path(tmp_path):
    with pytest.raises(ConfigError, match='cannot read network file'):
        load_network(Path(tmp_path) / 'missing.yaml')
