"""Phase resetting: the whole network moves along its own orbit; touchdown edges drive it."""

import math

from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import half_of, PatternGenerator
from cpg_gait.core.phase_reset import PhaseReset, touchdown_phase
from cpg_gait.core.simulation import simulate
import numpy as np
import pytest

NET = load_network()
TWO_PI = 2 * math.pi
OMEGA = 4.0
DT = 1e-3


def wrap(angle):
    """Return ``angle`` wrapped to [−π, π)."""
    return (angle + math.pi) % TWO_PI - math.pi


def settled(phase, omega=OMEGA):
    """Return a generator on its limit cycle after a few cycles, at about hip phase ``phase``."""
    gen = PatternGenerator(NET, omega=omega, dt=DT)
    end = (3 + phase / TWO_PI) * TWO_PI / omega
    while gen.t < end:   # in pieces: a gap longer than max_gap would be skipped
        gen.advance_to(min(gen.t + 1.0, end))
    return gen


def orbit(omega=OMEGA, samples=20000):
    """Return (hip phase, half, positions) sampled over one settled hip cycle."""
    gen = settled(0.0, omega)
    t0 = gen.t
    phases, halves, positions = [], [], []
    for k in range(1, samples + 1):
        gen.advance_to(t0 + k * TWO_PI / omega / samples)
        phases.append(gen.phase)
        halves.append(gen.half)
        positions.append(gen.positions)
    return np.array(phases), np.array(halves), np.array(positions)


def table(traj):
    """Return the cycle table of a trajectory."""
    return cycle_table(traj.t, traj.theta, traj.dtheta)


@pytest.fixture(scope='module')
def cycle():
    """One sampled limit cycle at OMEGA."""
    return orbit()


@pytest.mark.parametrize('leg', ['leg_a', 'leg_b'])
def test_a_touchdown_03_rad_early_puts_the_next_phase_on_the_expected_value(leg):
    expected = touchdown_phase(leg)
    gen = settled(expected - 0.3)   # the foot lands while the phase is still 0.3 rad short
    error = wrap(expected - gen.phase)
    assert 0.28 < error < 0.32
    applied = gen.reset_phase(expected, gain=1.0, max_step=1.0)
    assert applied == pytest.approx(error)
    assert abs(wrap(gen.phase - expected)) < 1e-6
    gen.advance_to(gen.t + DT)   # the next message, one tick later
    assert abs(wrap(gen.phase - (expected + OMEGA * DT))) < 0.02


@pytest.mark.parametrize('delta', [0.3, -0.3, 1.0, -1.0, 2.5, -2.5])
def test_the_whole_network_moves_along_its_orbit(cycle, delta):
    phases, halves, positions = cycle
    gen = settled(1.1)
    before = gen.phase
    assert gen.shift_phase(delta) == delta
    assert abs(wrap(gen.phase - before - delta)) < 1e-5
    assert gen.half == half_of(gen.positions[1], gen.velocities[1])
    # the knees went with the hip: the state is the orbit's point at the new hip phase
    nearest = np.argmin(np.abs(np.vectorize(wrap)(phases - gen.phase)))
    assert halves[nearest] == gen.half
    np.testing.assert_allclose(gen.positions, positions[nearest], atol=0.1)


@pytest.mark.parametrize('delta', [0.3, -1.0])
def test_the_next_cycle_keeps_every_half_cycle_amplitude(delta):
    shifted, ref = settled(2.0), settled(2.0)
    shifted.shift_phase(delta)
    duration = 2.5 * TWO_PI / OMEGA
    a = table(simulate(shifted, duration, sample=DT))['amplitude'][0]
    b = table(simulate(ref, duration, sample=DT))['amplitude'][0]
    np.testing.assert_array_less(np.abs(a / b - 1), 0.01)


@pytest.mark.parametrize('delta', [0.1, -0.1])
def test_a_shift_leaves_the_state_plain_floats(delta):
    # numpy scalars in the state would make every later step numpy arithmetic, 2-3x slower
    gen = settled(1.0)
    gen.shift_phase(delta)
    assert {type(v) for v in gen.y} == {float}
    gen.advance_to(gen.t + DT)
    assert {type(v) for v in gen.y} == {float}


def test_gain_and_max_step_scale_and_clip_the_shift():
    gen = settled(math.pi - 0.8)
    error = wrap(math.pi - gen.phase)
    assert gen.reset_phase(math.pi, gain=0.5, max_step=1.0) == pytest.approx(0.5 * error)
    gen = settled(math.pi - 2.0)
    assert gen.reset_phase(math.pi, gain=1.0, max_step=1.0) == pytest.approx(1.0)
    gen = settled(math.pi + 2.0)   # late: the shift goes backward
    assert gen.reset_phase(math.pi, gain=1.0, max_step=0.5) == pytest.approx(-0.5)


@pytest.mark.parametrize('bad', [{'gain': -0.1}, {'gain': 1.5}, {'gain': math.nan},
                                 {'max_step': 0.0}, {'max_step': 4.0}, {'max_step': True},
                                 {'target_phase': math.inf}])
def test_bad_reset_arguments_are_refused_by_name(bad):
    gen = settled(0.5)
    y = gen.y
    kwargs = {'target_phase': 0.0, 'gain': 1.0, 'max_step': 1.0, **bad}
    with pytest.raises(ValueError, match=list(bad)[0].replace('gain', 'phase_reset_gain')
                       .replace('max_step', 'max_phase_reset')):
        gen.reset_phase(**kwargs)
    assert gen.y == y


def test_touchdown_edges_reset_the_phase_and_bounces_are_ignored():
    gen = settled(-0.3)   # leg B lands 0.3 rad early
    reset = PhaseReset(gain=1.0, max_step=1.0, spread=False)   # the bare law, at once
    assert reset.contact(gen, 'leg_b', False) is None
    assert reset.contact(gen, 'leg_b', True) == pytest.approx(0.3, abs=0.02)
    assert abs(wrap(gen.phase)) < 1e-6
    assert reset.contact(gen, 'leg_b', True) is None   # still loaded: no edge
    gen.advance_to(gen.t + 0.02)
    reset.contact(gen, 'leg_b', False)
    y = gen.y
    assert reset.contact(gen, 'leg_b', True) is None   # a bounce 0.02 s later
    assert gen.y == y and reset.ignored == 1 and reset.used == 1
    gen.advance_to(gen.t + 0.5 * TWO_PI / OMEGA - 0.1)   # leg A lands 0.08 s = 0.32 rad early
    reset.contact(gen, 'leg_a', False)
    assert reset.contact(gen, 'leg_a', True) == pytest.approx(0.32, abs=0.02)
    assert abs(wrap(gen.phase - math.pi)) < 1e-6 and reset.used == 2


@pytest.mark.parametrize('leg', ['leg_a', 'leg_b'])
def test_a_robots_lag_moves_where_touchdowns_are_expected(leg):
    lag = 0.33   # the walker's feet land this late after the network's double support
    gen = settled(touchdown_phase(leg) + lag)   # a touchdown where this body lands
    reset = PhaseReset(gain=1.0, max_step=1.0, touchdown_lag=lag, spread=False)
    assert abs(reset.touchdown(gen, leg)) < 0.01   # on time: hardly any shift
    gen = settled(touchdown_phase(leg))   # at the network's double support: 0.33 rad early
    assert PhaseReset(gain=1.0, max_step=1.0, touchdown_lag=lag, spread=False) \
        .touchdown(gen, leg) == pytest.approx(lag, abs=0.01)
    assert abs(wrap(gen.phase - touchdown_phase(leg) - lag)) < 1e-6


@pytest.mark.parametrize('lag', [math.nan, 2.0, -2.0, True, '0.3'])
def test_a_bad_lag_is_refused(lag):
    with pytest.raises(ValueError, match='touchdown lag'):
        PhaseReset(gain=1.0, touchdown_lag=lag)


def test_gain_zero_is_off():
    gen = settled(1.0)
    reset = PhaseReset()
    y = gen.y
    assert reset.touchdown(gen, 'leg_a') is None
    assert gen.y == y and reset.used == 0


def test_unknown_leg_is_refused_by_name():
    with pytest.raises(ValueError, match='leg_c'):
        PhaseReset(gain=1.0).touchdown(settled(0.0), 'leg_c')


def _at_phase(omega, phase):
    gen = PatternGenerator(NET, omega=omega, dt=DT)
    theta, dtheta = gen.limit_cycle_state(phase)
    gen.set_state(theta, dtheta)
    return gen


@pytest.mark.parametrize('omega', [0.5, 0.55, 0.6, 1.0, 4.0, 20.0])
@pytest.mark.parametrize('leg', ['leg_a', 'leg_b'])
def test_a_touchdown_half_a_cycle_off_never_raises_and_lands_on_its_phase(omega, leg):
    # issue 22 item 1: an error of −π + d (d = 0.002–0.018) raised ValueError (NaN into
    # math.ceil) or ZeroDivisionError at ω 0.5 and 0.6; the residual wrapped about the start
    # turned an overshoot of a hair into a whole turn backward, where the orbit repels
    expected = touchdown_phase(leg)
    for d in (1e-6, 0.002, 0.005, 0.008, 0.012, 0.018, 0.05):
        for error in (-math.pi + d, math.pi - d):
            gen = _at_phase(omega, expected - error)
            applied = gen.reset_phase(expected, gain=1.0, max_step=math.pi)
            assert np.all(np.isfinite(gen.y))
            if applied != 0.0:
                assert abs(wrap(gen.phase - expected)) < 1e-6, (omega, d, error)


@pytest.mark.parametrize('omega', [0.5, 0.6, 4.0])
def test_reset_phase_off_the_limit_cycle_returns_a_finite_state_or_no_shift(omega):
    rng = np.random.default_rng(7)
    for _ in range(40):
        gen = _at_phase(omega, rng.uniform(0.0, TWO_PI))
        center, hold, _ = gen.bounds()
        y = np.array(gen.y, float)
        y[:3] += rng.uniform(-0.5, 0.5, 3) * np.array(hold)
        gen.set_state(y[:3], y[3:])
        before = np.array(gen.y, float)
        applied = gen.reset_phase(rng.uniform(-math.pi, math.pi), gain=1.0,
                                  max_step=math.pi)
        assert np.all(np.isfinite(gen.y))
        if applied == 0.0:
            assert np.array_equal(np.array(gen.y, float), before)


def test_the_switch_search_survives_a_flat_velocity():
    # regula falsi between two equal velocities divided by zero
    from cpg_gait.core.pattern_generator import _secant
    assert _secant(0.0, 1.0, 0.0, 0.0) == 0.5
    assert _secant(0.0, 1.0, 1.0, 1.0) == 0.5
    assert 0.0 <= _secant(0.0, 1.0, -1.0, 1.0) <= 1.0


@pytest.mark.parametrize('omega', [0.5, 0.6, 4.0])
def test_a_spread_touchdown_half_a_cycle_off_keeps_the_state_finite(omega):
    # the node's path (PhaseReset spreads the shift over half a hip cycle): the same errors
    # of −π + d never raise, and the run goes on finite and inside the guard
    for d in (0.002, 0.008, 0.018):
        gen = _at_phase(omega, math.pi - d)
        reset = PhaseReset(gain=1.0, max_step=math.pi)
        reset.touchdown(gen, 'leg_b')
        end = gen.t + TWO_PI / omega
        while gen.t < end:
            gen.advance_to(min(gen.t + 0.01, end))
            assert np.all(np.isfinite(gen.y))
        assert gen.recoveries == 0
