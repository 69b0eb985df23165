"""Harmonic balance: the general formulas, eqs 20-25, and the reading of eq 16."""

from dataclasses import replace
import math

from cpg_gait.core.harmonic_balance import (first_harmonic_residual, oscillator_parameters,
                                            OscillatorParameters)
from cpg_gait.core.network import ConfigError, load_network, Network
import numpy as np
import pytest


def hip_knee(c39, c93, c312, c123, c912, c129, d3, d9, d12, amps, offs, eq16='corrected'):
    """Build the 3-oscillator network of eqs 14-16 (eq 16 as printed or corrected)."""
    same = np.zeros((3, 3))
    cross = np.zeros((3, 3))
    same[0, 2] = c312            # eq 14: c3,12 (θ̇3 − θ̇12)
    cross[0, 1] = c39            # eq 14: c3,9 θ̇9 (θ9 − θ9o)
    cross[1, 0] = c93            # eq 15
    cross[1, 2] = c912
    if eq16 == 'corrected':      # mirror image of eq 14
        cross[2, 1] = c129       # c12,9 θ̇9 (θ9 − θ9o)
        same[2, 0] = c123        # c12,3 (θ̇12 − θ̇3)
    else:                        # as printed
        cross[2, 0] = c123       # c12,3 θ̇3 (θ3 − θ3o)
        same[2, 1] = c129        # c12,9 (θ̇12 − θ̇9)
    return Network(names=('theta3', 'theta9', 'theta12'), joints=(3, 9, 12),
                   multiple=np.array([2, 1, 2]), delta=np.array([d3, d9, d12]),
                   amplitude=np.array([amps]), offset=np.array([offs]), phase=np.zeros(3),
                   same=same, cross=cross, unit='deg', omega=1.0, hip=1)


def eqs_20_to_25(w, a3, a9, a12, c39, c312, c123, c129, d3, d12):
    """Return (q3, Ω3, q9, Ω9, q12, Ω12) exactly as printed in eqs 20-25."""
    q3 = (4 * c312 * (a3 - a12) + 4 * a3 * d3 + a9 ** 2 * c39) / (12 * w ** 2 * a3 ** 3 * d3)
    q9 = 4 / (3 * w ** 2 * a9 ** 2)
    q12 = ((4 * c123 * (a12 - a3) + 4 * a12 * d12 + a9 ** 2 * c129)
           / (12 * w ** 2 * a12 ** 3 * d12))
    return q3, 2 * w, q9, w, q12, 2 * w


@pytest.mark.parametrize('seed', range(20))
def test_general_formulas_reduce_to_eqs_20_to_25(seed):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.3, 5.0)
    a3, a12 = rng.uniform(5, 40, 2) * rng.choice([-1, 1], 2)
    a9 = rng.uniform(10, 70)
    c39, c93, c312, c123, c912, c129 = rng.uniform(0, 0.2, 6)
    d3, d9, d12 = rng.uniform(0.005, 0.3, 3)
    net = hip_knee(c39, c93, c312, c123, c912, c129, d3, d9, d12,
                   [a3, a9, a12], rng.uniform(-30, 30, 3))
    try:
        p = oscillator_parameters(net, w)
    except ConfigError:  # this draw needs q <= 0; eq 20 would give that too
        q3, _, _, _, q12, _ = eqs_20_to_25(w, a3, a9, a12, c39, c312, c123, c129, d3, d12)
        assert min(q3, q12) <= 0
        return
    expected = eqs_20_to_25(w, a3, a9, a12, c39, c312, c123, c129, d3, d12)
    got = (p.q[0], p.Omega[0], p.q[1], p.Omega[1], p.q[2], p.Omega[2])
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_preset_balances_the_first_harmonic_in_both_halves():
    net = load_network()
    for half in (0, 1):
        for omega in (0.5, 1.0, 4.0):
            params = oscillator_parameters(net, omega, half)
            assert np.abs(first_harmonic_residual(net, params)).max() < 1e-12


def test_preset_values_of_table_1_and_2():
    net = load_network()
    p0, p1 = (oscillator_parameters(net, 1.0, h) for h in (0, 1))
    np.testing.assert_allclose(p0.q, [14.26 / 2926.68, 4 / 7500, 18.5 / 120], rtol=1e-12)
    np.testing.assert_allclose(p1.q, [13.5 / 120, 4 / 7500, 19.26 / 2926.68], rtol=1e-12)
    np.testing.assert_allclose(p0.Omega, [2, 1, 2])


def test_printed_eq16_does_not_yield_eq24():
    """Eq 16 as printed cannot have eq 24's q12: its first harmonic does not balance."""
    table1 = {'c39': 0.001, 'c93': 0.001, 'c312': 0.1, 'c123': 0.1, 'c912': 0.001,
              'c129': 0.001, 'd3': 0.01, 'd9': 0.1, 'd12': 0.01}
    amps, offs = [-29.0, 50.0, 10.0], [32.0, 0.0, -13.0]
    corrected = hip_knee(**table1, amps=amps, offs=offs)
    printed = hip_knee(**table1, amps=amps, offs=offs, eq16='printed')
    q3, om3, q9, om9, q12, om12 = eqs_20_to_25(
        1.0, -29.0, 50.0, 10.0, 0.001, 0.1, 0.1, 0.001, 0.01, 0.01)
    eq24 = OscillatorParameters(q=np.array([q3, q9, q12]), Omega=np.array([om3, om9, om12]),
                                amplitude=np.array(amps), offset=np.array(offs), omega=1.0,
                                unit='deg')
    # the corrected reading: eq 24 balances theta12 exactly (residual at round-off)
    assert np.abs(first_harmonic_residual(corrected, eq24)[2]).max() < 1e-12
    # the printed reading: the same q12 leaves a first-harmonic residual on theta12 ...
    residual = first_harmonic_residual(printed, eq24)[2]
    assert np.abs(residual).max() > 1e-2
    # ... and what balances the printed form is a different q12 (no c12,3, A3 or A9 in it)
    q12_printed = oscillator_parameters(printed, 1.0).q[2]
    assert abs(q12_printed / q12 - 1) > 0.5
    assert q12_printed == pytest.approx((1 + 0.001 / 0.01) / (3 * 10.0 ** 2), rel=1e-12)
    assert np.abs(first_harmonic_residual(printed, oscillator_parameters(printed, 1.0))).max() \
        < 1e-12


@pytest.mark.parametrize('seed', range(5))
def test_eqs_6_and_7_same_frequency_network_with_phases(seed):
    rng = np.random.default_rng(100 + seed)
    n = 4
    same = rng.uniform(0, 0.05, (n, n))
    np.fill_diagonal(same, 0)
    net = Network(names=tuple(f'x{i}' for i in range(n)), joints=tuple(range(n)),
                  multiple=np.ones(n, int), delta=rng.uniform(0.2, 1, n),
                  amplitude=rng.uniform(10, 40, (1, n)), offset=rng.uniform(-5, 5, (1, n)),
                  phase=rng.uniform(-0.3, 0.3, n), same=same, cross=np.zeros((n, n)),
                  unit='deg', omega=1.0)
    w = rng.uniform(0.5, 3)
    p = oscillator_parameters(net, w)
    a, alpha, delta = net.amplitude[0], net.phase, net.delta
    for i in range(n):
        s = sum(same[i, j] * (a[i] - a[j] * math.cos(alpha[i] - alpha[j])) for j in range(n))
        q6 = 4 / (3 * w ** 2 * a[i] ** 2) + 4 / (3 * w ** 2 * a[i] ** 3 * delta[i]) * s
        om7 = math.sqrt(w ** 2 - w / a[i] * sum(a[j] * same[i, j] * math.sin(alpha[i] - alpha[j])
                                                for j in range(n)))
        assert p.q[i] == pytest.approx(q6, rel=1e-12)
        assert p.Omega[i] == pytest.approx(om7, rel=1e-12)
    assert np.abs(first_harmonic_residual(net, p)).max() < 1e-12


def test_eqs_12_and_13_with_phases_balance_numerically():
    net = hip_knee(0.01, 0.001, 0.1, 0.1, 0.001, 0.02, 0.05, 0.1, 0.05,
                   [20.0, 45.0, 15.0], [10.0, 0.0, -10.0])
    net = replace(net, phase=np.array([0.4, -0.2, 1.1]))
    p = oscillator_parameters(net, 1.7)
    assert np.abs(first_harmonic_residual(net, p)).max() < 1e-12
    assert not np.allclose(p.Omega, [3.4, 1.7, 3.4])  # the phases do shift Ω (eq 13)


def test_unreachable_motion_is_refused_with_a_reason():
    net = load_network()
    strong = replace(net, cross=net.cross * 400)  # the cross term now drives q3 negative
    with pytest.raises(ConfigError, match='theta3.*q = '):
        oscillator_parameters(strong, 1.0, 0)
    with pytest.raises(ConfigError, match='omega'):
        oscillator_parameters(net, float('nan'))
    with pytest.raises(ConfigError, match='omega'):
        oscillator_parameters(net, 0.0)
