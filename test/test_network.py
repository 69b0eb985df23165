"""The network as data: the preset, the loader's refusals, derived couplings, units."""

import math

from cpg_gait.network import ConfigError
from cpg_gait.network import load_network
from cpg_gait.network import network_from_dict
from cpg_gait.network import unit_factor
import numpy as np
import pytest
import yaml

NET = load_network()


def preset_dict():
    from cpg_gait.network import default_network_path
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
