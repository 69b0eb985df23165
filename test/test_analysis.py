"""Measurements on sampled trajectories, checked on signals whose answer is known."""

import math

from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.analysis import hip_extrema
from cpg_gait.core.analysis import recovery_time
from cpg_gait.core.analysis import turning_points
from cpg_gait.core.analysis import zero_crossings
import numpy as np
import pytest


def test_zero_crossings_are_interpolated():
    t = np.linspace(0.0, 2.0 * math.pi, 2001)
    up = zero_crossings(t, np.sin(t - 0.5), +1)
    down = zero_crossings(t, np.sin(t - 0.5), -1)
    np.testing.assert_allclose(up, [0.5], atol=1e-6)
    np.testing.assert_allclose(down, [0.5 + math.pi], atol=1e-6)


def test_cycle_table_of_a_two_half_signal():
    """A hip cosine and a knee whose two halves have different amplitudes and offsets."""
    omega = 2.0
    t = np.arange(0.0, 5 * math.pi, 1e-3)
    phi = omega * t
    hip = 50.0 * np.cos(phi)
    first = np.sin(phi) >= 0.0
    knee = np.where(first, 32.0 - 29.0 * np.cos(2 * phi), 13.0 - 10.0 * np.cos(2 * phi))
    theta = np.column_stack([knee, hip])
    dtheta = np.gradient(theta, t, axis=0)
    table = cycle_table(t, theta, dtheta, hip=1)
    assert len(table['period']) >= 3
    np.testing.assert_allclose(table['period'], math.pi, rtol=1e-4)
    np.testing.assert_allclose(table['hip_amplitude'], 50.0, rtol=1e-4)
    np.testing.assert_allclose(table['amplitude'][:, 0, 0], 29.0, rtol=1e-3)
    np.testing.assert_allclose(table['amplitude'][:, 1, 0], 10.0, rtol=1e-3)
    np.testing.assert_allclose(table['offset'][:, 0, 0], 32.0, atol=0.05)
    np.testing.assert_allclose(table['offset'][:, 1, 0], 13.0, atol=0.05)


def test_hip_extrema_times_and_values():
    t = np.arange(0.0, 10.0, 1e-3)
    times, values = hip_extrema(t, 40.0 * np.cos(t), -40.0 * np.sin(t))
    np.testing.assert_allclose(times, [math.pi, 2 * math.pi, 3 * math.pi], atol=1e-6)
    np.testing.assert_allclose(values, [-40.0, 40.0, -40.0], rtol=1e-6)


def test_turning_points_of_samples():
    """Interior extrema only, the first sample of a flat top, nothing if monotonic."""
    np.testing.assert_array_equal(turning_points([0, 1, 2, 1, 0, 1]), [2, 4])
    np.testing.assert_array_equal(turning_points([0, 1, 2, 2, 2, 1]), [2])
    np.testing.assert_array_equal(turning_points([0, 1, 1, 2]), [])


def test_trajectory_deviation_measure():
    t = np.linspace(0, 10, 101)
    ref = np.zeros((101, 2))
    kicked = ref.copy()
    kicked[30:60, 0] = 1.0
    assert recovery_time(t, kicked, ref, [10.0, 10.0], 2.0) == pytest.approx(4.0)
    assert recovery_time(t, ref, ref, [10.0, 10.0], 2.0) == 0.0
    kicked[-1, 1] = 5.0
    assert recovery_time(t, kicked, ref, [10.0, 10.0], 2.0) == math.inf
