"""The RK4 step: networks that load but cannot be integrated are refused with the reason."""

import math

from cpg_gait.dynamics import check_integrable, MAX_RATE_STEP, oscillator_rates
from cpg_gait.harmonic_balance import oscillator_parameters
from cpg_gait.network import ConfigError, default_network_path, load_network
from cpg_gait.pattern_generator import PatternGenerator
from cpg_gait.presets import ring_network
import numpy as np
import pytest

PRESET = default_network_path().read_text()
NET = load_network()


def edited(tmp_path, old, new):
    """Return the preset network file with ``old`` replaced by ``new`` (once)."""
    assert old in PRESET
    path = tmp_path / 'edited.yaml'
    path.write_text(PRESET.replace(old, new, 1))
    return load_network(path)


@pytest.mark.parametrize('old, new, words', [
    ('delta: 0.1,', 'delta: 1e308,', 'theta9 moves too fast to integrate: its rate inf'),
    ('multiple: 1,', 'multiple: 1000000,', 'theta9 moves too fast to integrate'),
    ('unit: deg', 'unit: rad', 'theta3 would swing to 61 rad'),
])
def test_a_network_that_loads_but_cannot_be_integrated_is_refused(tmp_path, old, new, words):
    net = edited(tmp_path, old, new)
    amplitude = None if net.unit == 'deg' else math.radians(50.0)
    with pytest.raises(ConfigError, match=words):
        PatternGenerator(net, hip_amplitude=amplitude)


def test_the_step_must_resolve_the_fastest_oscillator():
    PatternGenerator(NET, omega=20.0, dt=4e-3)
    with pytest.raises(ConfigError, match=r'theta12 moves too fast.*a step <= 0\.00\d+ s'):
        PatternGenerator(NET, omega=20.0, dt=1e-2)
    gen = PatternGenerator(NET, omega=1.0, dt=1e-2)
    with pytest.raises(ConfigError, match='too fast'):   # a target too, before any change
        gen.check_target(omega=20.0)
    before = (gen.target, gen.omega)
    with pytest.raises(ConfigError):
        gen.set_target(omega=20.0)
    assert (gen.target, gen.omega) == before


def test_rates_of_the_preset_are_those_of_its_oscillators():
    for omega in (0.1, 1.0, 20.0):
        params = [oscillator_parameters(NET, omega, half) for half in (0, 1)]
        rates = oscillator_rates(NET, params)
        assert np.all(rates >= NET.multiple * omega)        # at least Ω = m ω
        assert np.all(rates <= 1.2 * NET.multiple * omega + 3.0)  # δ and c add little
        check_integrable(NET, params, MAX_RATE_STEP / rates.max() * 0.999)
        with pytest.raises(ConfigError):
            check_integrable(NET, params, MAX_RATE_STEP / rates.max() * 1.001)


def test_a_large_ring_is_checked_without_dense_matrices():
    net = ring_network(3000)
    rates = oscillator_rates(net, [oscillator_parameters(net, 2.0)])
    assert rates.shape == (3000,) and np.all(np.isfinite(rates))
