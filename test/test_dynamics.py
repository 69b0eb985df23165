"""The equations of motion on their two paths, the RK4 step, and the unit check."""

import math

from cpg_gait.core.dynamics import check_integrable
from cpg_gait.core.dynamics import make_dynamics
from cpg_gait.core.dynamics import MAX_RATE_STEP
from cpg_gait.core.dynamics import oscillator_rates
from cpg_gait.core.dynamics import rk4_step
from cpg_gait.core.dynamics import SCALAR_LIMIT
from cpg_gait.core.dynamics import ScalarDynamics
from cpg_gait.core.dynamics import UnitMismatch
from cpg_gait.core.dynamics import VectorDynamics
from cpg_gait.core.harmonic_balance import oscillator_parameters
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import default_network_path
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.presets import ring_network
import numpy as np
import pytest

NET = load_network()


def test_scalar_and_vector_paths_compute_the_same_step():
    for net in (NET, ring_network(30), ring_network(7, closed=False)):
        params = oscillator_parameters(net, 1.3)
        fast, vec = make_dynamics(net, False), make_dynamics(net, True)
        rng = np.random.default_rng(1)
        y = rng.uniform(-30, 30, 2 * net.size)
        a = np.array(fast.step(tuple(y), 1e-3, fast.coefficients(net, params)))
        b = vec.step(y, 1e-3, vec.coefficients(net, params))
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(fast.derivative(y, fast.coefficients(net, params)),
                                   vec.derivative(y, vec.coefficients(net, params)),
                                   rtol=1e-13, atol=1e-12)


def test_the_path_follows_the_size_unless_forced():
    assert isinstance(make_dynamics(NET), ScalarDynamics)
    assert isinstance(make_dynamics(ring_network(SCALAR_LIMIT + 2)), VectorDynamics)
    assert isinstance(make_dynamics(NET, vectorised=True), VectorDynamics)
    assert make_dynamics(NET).state([1, 2, 3], [4, 5, 6]) == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    np.testing.assert_array_equal(make_dynamics(NET, True).state([1, 2, 3], [4, 5, 6]),
                                  [1, 2, 3, 4, 5, 6])


def test_rk4_step_is_fourth_order():
    """Halving h divides the one-step error of y' = y by about 2^5 = 32."""
    errors = [abs(rk4_step(lambda y: y, 1.0, h) - math.exp(h)) for h in (0.1, 0.05)]
    assert 28 < errors[0] / errors[1] < 36


def test_q_for_one_unit_never_meets_a_network_in_the_other():
    deg, rad = NET, NET.in_unit('rad')
    with pytest.raises(UnitMismatch):
        make_dynamics(deg).coefficients(deg, oscillator_parameters(rad, 1.0))
    with pytest.raises(UnitMismatch):
        make_dynamics(rad, True).coefficients(rad, oscillator_parameters(deg, 1.0))


PRESET = default_network_path().read_text()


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
        gen.resolve(omega=20.0)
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
