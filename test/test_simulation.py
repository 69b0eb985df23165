"""Offline runs: sampling grid, events at their times, unit conversion of a trajectory."""

import math

from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.simulation import perturbation
from cpg_gait.core.simulation import retarget
from cpg_gait.core.simulation import simulate
import numpy as np
import pytest

NET = load_network()


def test_samples_on_a_regular_grid_from_the_start_time():
    gen = PatternGenerator(NET, omega=2.0)
    gen.advance_to(1.0)
    traj = simulate(gen, 0.5, sample=0.01)
    np.testing.assert_allclose(traj.t, np.arange(51) * 0.01, atol=1e-12)
    assert traj.theta.shape == (51, 3) and traj.unit == 'deg'
    assert gen.t == pytest.approx(1.5)


def test_events_are_applied_at_their_time_and_nowhere_else():
    calls = []

    def action(g):
        calls.append(g.t)

    gen = PatternGenerator(NET, omega=2.0)
    simulate(gen, 1.0, sample=0.01, events=[(0.505, action), (0.2, action)])
    assert calls == [pytest.approx(0.2), pytest.approx(0.505)]


def test_perturbation_and_retarget_actions():
    gen = PatternGenerator(NET, omega=2.0)
    before = gen.velocities[2]
    perturbation(2, 0.0, 0.1, unit='rad')(gen)
    assert gen.velocities[2] - before == pytest.approx(math.degrees(0.1))
    action = retarget(omega=3.0)
    assert action.target == {'omega': 3.0, 'hip_amplitude': None, 'unit': None}
    action(gen)
    assert gen.target.omega == 3.0 and gen.in_transition


def test_in_unit_converts_angles_and_velocities():
    traj = simulate(PatternGenerator(NET), 0.1, sample=0.01)
    rad = traj.in_unit('rad')
    np.testing.assert_allclose(rad.theta, np.radians(traj.theta))
    np.testing.assert_allclose(rad.dtheta, np.radians(traj.dtheta))
    assert rad.unit == 'rad' and rad.names == traj.names
