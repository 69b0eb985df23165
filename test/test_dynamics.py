"""The equations of motion on their two paths, the RK4 step, and the unit check."""

import math

from cpg_gait.dynamics import make_dynamics
from cpg_gait.dynamics import rk4_step
from cpg_gait.dynamics import SCALAR_LIMIT
from cpg_gait.dynamics import ScalarDynamics
from cpg_gait.dynamics import UnitMismatch
from cpg_gait.dynamics import VectorDynamics
from cpg_gait.harmonic_balance import oscillator_parameters
from cpg_gait.network import load_network
from cpg_gait.presets import ring_network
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
