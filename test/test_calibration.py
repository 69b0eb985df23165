"""Calibration: q and Ω corrected on the simulated limit cycle, tabled, interpolated."""

import math

from cpg_gait.cli.cpg_sim import main
from cpg_gait.core.calibration import calibrate, errors, measure
from cpg_gait.core.calibration_table import CalibrationTable, Correction, fingerprint, identity
from cpg_gait.core.calibration_table import load_table, table_for, write_table
from cpg_gait.core.harmonic_balance import oscillator_parameters
from cpg_gait.core.network import ConfigError, load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.inputs import SPECS
import numpy as np
import pytest

NET = load_network()
PROMISE = {'hip': 0.005, 'other': 0.01, 'period': 0.005}


class Fixed:
    """The same correction at every gait."""

    def __init__(self, correction):
        self.correction = correction

    def correct(self, params, omega, hip_amplitude):
        return self.correction.apply(params)


def gait_errors(omega, amplitude, correction, dt=2e-3):
    """Return the worst errors of a gait integrated at ``dt`` onto its limit cycle."""
    gen = PatternGenerator(NET, omega=omega, hip_amplitude=amplitude, dt=dt,
                           max_gap=math.inf, correction=correction)
    table = measure(gen, settle=300.0)
    return errors(table, NET.with_hip_amplitude(amplitude), omega, amplitude)


def within(found, promise=PROMISE):
    return all(found[k] <= promise[k] for k in promise)


def test_correction_round_trips_through_its_unknowns():
    rng = np.random.default_rng(3)
    x = rng.normal(0.0, 0.1, 10)
    c = Correction.from_vector(x, 2, 3, 1)
    np.testing.assert_allclose(c.as_vector(1), x, atol=1e-12)
    assert c.q[0, 1] == c.q[1, 1]                       # one q for the hip
    assert np.all(c.Omega[:, 1] == c.Omega[0, 1])       # the hip's Ω sets the period
    params = [oscillator_parameters(NET, 1.0, half) for half in (0, 1)]
    corrected = c.apply(params)
    np.testing.assert_allclose(corrected[1].q, params[1].q * c.q[1])
    np.testing.assert_allclose(corrected[0].Omega, params[0].Omega * c.Omega[0])
    same = identity(NET).apply(params)
    np.testing.assert_array_equal(same[0].q, params[0].q)


def test_calibrating_a_gait_puts_its_limit_cycle_on_target():
    # at A_h = 10° harmonic balance misses the knees by 1.6 % (the promise is 1 %)
    before = gait_errors(1.0, 10.0, None)
    assert before['other'] > 0.012, before
    correction, residual, runs = calibrate(NET, 1.0, 10.0)
    assert runs < 60
    after = gait_errors(1.0, 10.0, Fixed(correction))   # checked at another step
    assert within(after), after


def test_the_preset_has_a_table_covering_the_advertised_range():
    table = table_for(NET)
    assert table is not None and table.fingerprint == fingerprint(NET)
    (w0, w1), (a0, a1) = table.limits
    assert w0 <= SPECS['omega'].low and w1 >= SPECS['omega'].high
    assert a0 <= math.degrees(SPECS['hip_amplitude'].low) * (1 + 1e-9)
    assert a1 >= math.degrees(SPECS['hip_amplitude'].high) * (1 - 1e-9)
    # never narrower than the floor: ω 0.5 … 4 rad/s × A_h 20° … 60°
    assert SPECS['omega'].low <= 0.5 and SPECS['omega'].high >= 4.0
    assert SPECS['hip_amplitude'].low <= math.radians(20.0)
    assert SPECS['hip_amplitude'].high >= math.radians(60.0)


def test_another_network_has_no_table():
    assert table_for(NET.in_unit('rad')) is None
    assert table_for(NET.with_coupling_scale(0.5)) is None
    assert fingerprint(NET.with_hip_amplitude(20.0)) == fingerprint(NET)   # A_h is a gait
    assert PatternGenerator(NET.with_coupling_scale(0.5)).correction is None


@pytest.mark.parametrize('omega, amplitude', [(0.6, 21.0), (2.7, 57.0)])
def test_the_default_generator_hits_its_targets_between_table_points(omega, amplitude):
    assert within(gait_errors(omega, amplitude, 'auto')), (omega, amplitude)


def test_harmonic_balance_stays_available():
    hb = PatternGenerator(NET, omega=0.6, hip_amplitude=21.0, correction=None)
    calibrated = PatternGenerator(NET, omega=0.6, hip_amplitude=21.0)
    for half in (0, 1):
        paper = oscillator_parameters(NET.with_hip_amplitude(21.0), 0.6, half)
        np.testing.assert_array_equal(hb.parameters[half].q, paper.q)
        np.testing.assert_array_equal(hb.parameters[half].Omega, paper.Omega)
        assert np.any(calibrated.parameters[half].q != paper.q)


def test_gaits_outside_the_table_are_refused_with_the_range():
    table = table_for(NET)
    (w0, w1), (a0, a1) = table.limits
    with pytest.raises(ConfigError, match='outside .* where the gait is calibrated'):
        PatternGenerator(NET, omega=w0 * 0.9)
    gen = PatternGenerator(NET)
    with pytest.raises(ConfigError, match=f'hip amplitude .* outside \\[{a0:g}, {a1:g}\\]'):
        gen.resolve(hip_amplitude=a0 * 0.9)
    with pytest.raises(ConfigError, match='omega'):
        gen.set_target(omega=w1 * 1.1)
    assert (gen.target.omega, gen.target.hip_amplitude) == (1.0, 50.0)
    PatternGenerator(NET, omega=w0 * 0.9, correction=None)   # the paper's own: no table


def test_table_interpolates_in_log_and_checks_its_grid(tmp_path):
    q = np.ones((2, 2, 2, 3))
    q[1, 1] = 4.0
    table = CalibrationTable('abc', [1.0, 4.0], [10.0, 40.0], 'deg', q, np.ones_like(q))
    np.testing.assert_allclose(table.correction(4.0, 40.0).q, 4.0)
    np.testing.assert_allclose(table.correction(1.0, 40.0).q, 1.0)
    np.testing.assert_allclose(table.correction(2.0, 20.0).q, 4.0 ** 0.25)   # log midpoint
    with pytest.raises(ConfigError, match='omega 5 rad/s is outside'):
        table.check(5.0, 20.0)
    path = tmp_path / 'table.yaml'
    write_table(table, path)
    again = load_table(path)
    np.testing.assert_allclose(again.q, table.q)
    assert again.fingerprint == 'abc' and again.limits == table.limits
    path.write_text('fingerprint: abc\nomega: [1, 2]\n')
    with pytest.raises(ConfigError, match='lacks'):
        load_table(path)
    with pytest.raises(ConfigError, match='increasing'):
        CalibrationTable('abc', [4.0, 1.0], [10.0, 40.0], 'deg', q, q)


def test_a_ramp_takes_the_table_at_every_update():
    gen = PatternGenerator(NET, omega=1.0, hip_amplitude=50.0, transition_time=1.0)
    gen.set_target(omega=2.0, hip_amplitude=30.0)
    gen.advance_to(0.5)
    assert 1.0 < gen.omega < 2.0 and 30.0 < gen.hip_amplitude < 50.0
    mid = table_for(NET)
    paper = [oscillator_parameters(NET.with_hip_amplitude(gen.hip_amplitude), gen.omega, h)
             for h in (0, 1)]
    expected = mid.correct(paper, gen.omega, gen.hip_amplitude)
    for half in (0, 1):
        np.testing.assert_allclose(gen.parameters[half].q, expected[half].q, rtol=1e-12)
        np.testing.assert_allclose(gen.parameters[half].Omega, expected[half].Omega,
                                   rtol=1e-12)


def test_cpg_sim_writes_a_table_and_runs_the_paper_harmonic_balance(tmp_path, capsys):
    out = tmp_path / 'cal.yaml'
    assert main(['calibrate', str(out), '--omega', '2', '3', '--hip-amplitude', '50',
                 '56']) == 0
    table = load_table(out)
    assert table.fingerprint == fingerprint(NET) and table.q.shape == (2, 2, 2, 3)
    csv = tmp_path / 'hb.csv'
    assert main(['simulate', '--harmonic-balance', '--duration', '2', '--csv', str(csv)]) == 0
    capsys.readouterr()
    low = SPECS['omega'].low
    assert main(['simulate', '--omega', str(low * 0.9), '--csv', str(csv)]) == 2
    assert f'omega must be >= {low:g}' in capsys.readouterr().err
