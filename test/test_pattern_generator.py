"""The running network: limit cycle, switching, accuracy, starts, changes, perturbations."""

import functools
import math

from cpg_gait.core.analysis import amplitude_recovery, cycle_table, hip_extrema
from cpg_gait.core.harmonic_balance import oscillator_parameters
from cpg_gait.core.network import ConfigError, load_network
from cpg_gait.core.pattern_generator import PatternGenerator, reference_trajectory
from cpg_gait.core.presets import ring_network
from cpg_gait.core.simulation import perturbation, retarget, simulate
import numpy as np
import pytest

NET = load_network()
TWO_PI = 2 * math.pi


def last_cycles(traj, count=3):
    """Return the cycle table of the last ``count`` complete hip cycles."""
    table = cycle_table(traj.t, traj.theta, traj.dtheta)
    return {k: v[-count:] for k, v in table.items()}


def check_on_target(table, omega, hip_amplitude):
    """Assert hip within 1 %, every knee half-cycle amplitude within 3 %, period within 1 %."""
    target = np.abs([NET.amplitudes(half, hip_amplitude) for half in (0, 1)])  # (halves, 3)
    amp = table['amplitude']                                            # (cycles, 2, 3)
    np.testing.assert_array_less(np.abs(table['hip_amplitude'] / hip_amplitude - 1), 0.01)
    for knee in (0, 2):
        np.testing.assert_array_less(np.abs(amp[:, :, knee] / target[:, knee] - 1), 0.03)
    np.testing.assert_array_less(np.abs(table['period'] * omega / TWO_PI - 1), 0.01)
    offsets = table['offset'][:, :, [0, 2]]
    np.testing.assert_array_less(np.abs(offsets - NET.offset[:, [0, 2]]), 0.03 * 29)


PAIRS = [(0.5, 20.0), (1.0, 50.0), (2.0, 35.0), (4.0, 60.0), (3.0, 25.0)]
COARSE_DT = 5e-3  # s: long settling runs, whose question is the model's, not the step's


@pytest.mark.parametrize('omega, hip_amplitude', PAIRS)
def test_limit_cycle_start_is_the_gait_from_the_first_cycle(omega, hip_amplitude):
    gen = PatternGenerator(NET, omega=omega, hip_amplitude=hip_amplitude)
    traj = simulate(gen, 4 * TWO_PI / omega, sample=0.002)
    table = cycle_table(traj.t, traj.theta, traj.dtheta)
    assert len(table['period']) >= 3
    check_on_target(table, omega, hip_amplitude)


@pytest.mark.parametrize('omega, hip_amplitude', PAIRS)
def test_rest_start_finds_the_limit_cycle(omega, hip_amplitude):
    # 300 s: the knees grow at their δ = 0.01 per second, whatever ω; in 5 ms steps (the
    # 1 ms step's accuracy is test_fixed_step_matches_solve_ivp's question, not this one's)
    gen = PatternGenerator(NET, omega=omega, hip_amplitude=hip_amplitude, start='rest',
                           dt=COARSE_DT)
    assert not np.any(gen.positions) and not np.any(gen.velocities)
    traj = simulate(gen, 300.0, sample=0.005)
    early = cycle_table(traj.t[:2000], traj.theta[:2000], traj.dtheta[:2000])
    if early['hip_amplitude'].size:   # the transient really starts off the gait
        assert early['hip_amplitude'][0] < 0.9 * hip_amplitude
    check_on_target(last_cycles(traj), omega, hip_amplitude)


def test_table2_start_reads_table_2_as_initial_values_and_converges():
    gen = PatternGenerator(NET, start='table2', dt=COARSE_DT)
    np.testing.assert_allclose(gen.positions, [-29.0, 50.0, 10.0])
    np.testing.assert_allclose(gen.velocities, 0.0)
    traj = simulate(gen, 150.0, sample=0.005)
    check_on_target(last_cycles(traj), 1.0, 50.0)


def test_switches_happen_on_the_hip_phase_and_keep_the_state_continuous():
    # harmonic balance alone: its period is not 2π/ω, so a clock-driven switch would drift
    gen = PatternGenerator(NET, omega=1.0, correction=None)
    halves, times, hip_v, y_before, y_after = [], [], [], [], []
    h = 0.001
    for k in range(1, int(40 * TWO_PI / h)):
        before = gen.half
        y0 = gen.y  # a tuple: the state is replaced, never changed in place
        gen.advance_to(k * h)
        if gen.half != before:
            halves.append(gen.half)
            times.append(gen.t)
            hip_v.append(gen.y[4])
            y_before.append(y0)
            y_after.append(gen.y)
    halves = np.array(halves)
    assert len(halves) >= 79
    assert np.all(halves[1:] != halves[:-1])          # strictly alternating
    # each switch sits at a hip extremum (θ̇9 = 0 up to one step of a ~50 deg/s² curve)
    assert np.max(np.abs(hip_v)) < 0.06
    # ... and the extremum times do not drift against the true period, as ωt would
    periods = np.diff(times)[1::2] + np.diff(times)[::2][:len(np.diff(times)[1::2])]
    assert abs(np.mean(periods) - TWO_PI) > 2e-3      # the real period is not 2π/ω ...
    clock_switch_error = len(periods) * abs(np.mean(periods) - TWO_PI)
    assert clock_switch_error > 0.1                   # ... a clock would be 0.1 s off by now
    # continuity: the step across a switch moves angles and velocities no more than any step
    jumps = np.abs(np.array(y_after) - np.array(y_before))
    assert np.all(jumps[:, :3] < 0.1)                 # deg in 1 ms (max speed ~60 deg/s)
    assert np.all(jumps[:, 3:] < 0.15)                # deg/s in 1 ms (max accel ~120 deg/s²)


def test_fixed_step_matches_solve_ivp_within_a_hundredth_of_a_degree():
    gen = PatternGenerator(NET, dt=1e-3, start='table2')   # off the cycle: a harder case
    y0 = np.array(gen.y)
    t_eval = np.arange(0.0, 10 * TWO_PI, 0.05)
    traj = simulate(gen, t_eval[-1], sample=0.05)
    t_ref, y_ref = reference_trajectory(NET, y0, (0.0, t_eval[-1] + 1e-9), t_eval=t_eval)
    assert len(t_ref) == len(traj.t)
    err = np.abs(traj.theta - y_ref[:, :3]).max()
    assert err < 0.01, err


def test_advance_to_lands_exactly_with_bounded_substeps():
    gen = PatternGenerator(NET, dt=1e-3, max_gap=0.1)
    assert gen.advance_to(0.0105) == 11
    assert gen.t == 0.0105
    assert gen.advance_to(0.0105) == 0           # no time, no step
    assert gen.advance_to(0.01) == 0             # never backwards
    positions = gen.positions
    assert gen.advance_to(10.0) == 100           # a stall: bounded work, the rest skipped
    assert gen.t == 10.0
    assert gen.skipped_time == pytest.approx(10.0 - 0.0105 - 0.1)
    assert np.abs(gen.positions - positions).max() < 10.0   # resumed where it was (0.1 s on)


def test_a_rate_law_is_taken_before_every_substep_at_its_state():
    def law(t, h):
        seen.append((round(t, 9), round(h, 9), gen.phase))
        gen.warp.gate = 0.0 if gen.phase > 1.0 else 1.0   # hold the network beyond 1 rad

    gen = PatternGenerator(NET, omega=4.0, dt=1e-3)
    gen.reset('limit-cycle', phase=0.98)
    seen = []
    assert gen.advance_to(0.0105, law) == 11
    assert [t for t, _, _ in seen] == [round(k * 0.0105 / 11, 9) for k in range(11)]
    assert {h for _, h, _ in seen} == {round(0.0105 / 11, 9)}
    assert seen[0][2] == pytest.approx(0.98, abs=1e-6)
    assert [p for _, _, p in seen] == sorted(p for _, _, p in seen)
    held = gen.phase
    assert 1.0 < held < 1.0 + 4.0 * 1e-3   # one sub-step past 1 rad, not the call's end
    gen.advance_to(0.05, law)
    assert gen.phase == held and gen.t == 0.05


def test_a_large_ring_runs_on_its_limit_cycle():
    net = ring_network(300)
    gen = PatternGenerator(net, omega=2.0)
    assert gen.dynamics.vectorised
    traj = simulate(gen, 3 * math.pi, sample=0.01)
    hips = traj.theta[:, net.multiple == 1]
    assert np.all(np.abs(np.abs(hips).max(axis=0) / 50 - 1) < 0.02)


# -- units ---------------------------------------------------------------------------------


def test_units_are_part_of_the_model():
    deg, rad = NET, NET.in_unit('rad')
    k2 = (180 / math.pi) ** 2
    p_deg, p_rad = (oscillator_parameters(n, 1.0) for n in (deg, rad))
    assert p_rad.q[1] == pytest.approx(p_deg.q[1] * k2, rel=1e-12)   # hip: pure 1/A² term
    assert abs(p_rad.q[0] / (p_deg.q[0] * k2) - 1) > 0.01             # knees: cross term
    # the same Table 1 numbers integrated in radians are a (slightly) different gait
    runs = []
    for net in (deg, rad):
        # both from harmonic balance: the rad network has no calibration table
        traj = simulate(PatternGenerator(net, correction=None), 20 * TWO_PI,
                        sample=0.01).in_unit('deg')
        runs.append(traj.theta)
    diff = np.abs(runs[0] - runs[1]).max()
    assert 0.02 < diff < 3.0, diff


def test_states_given_in_rad_are_converted_into_the_network_unit():
    # states given in rad are converted into the network's degrees, never used raw
    gen = PatternGenerator(NET)
    gen.set_state(np.radians([3.0, 50.0, -3.0]), np.zeros(3), unit='rad')
    np.testing.assert_allclose(gen.positions, [3.0, 50.0, -3.0])
    theta, dtheta = gen.state_in('rad')
    np.testing.assert_allclose(theta, np.radians([3.0, 50.0, -3.0]))
    gen.perturb(NET.index(12), 0.0, 0.35, unit='rad')
    assert gen.velocities[2] == pytest.approx(math.degrees(0.35))
    gen.set_target(hip_amplitude=math.radians(30.0), unit='rad')
    assert gen.target.hip_amplitude == pytest.approx(30.0)


# -- online changes ------------------------------------------------------------------------


def omega_step(preserve_phase, phase):
    t_change = (3 + phase) * TWO_PI
    gen = PatternGenerator(NET, preserve_phase=preserve_phase, dt=COARSE_DT)
    traj = simulate(gen, t_change + 8 * math.pi, sample=COARSE_DT,
                    events=[(t_change, retarget(omega=2.0))])
    times, peaks = hip_extrema(traj.t, traj.theta[:, 1], traj.dtheta[:, 1])
    peaks = np.abs(peaks)
    after = times > t_change
    bad = np.nonzero(after & (np.abs(peaks / 50.0 - 1) > 0.02))[0]
    settle_cycles = (times[bad[-1]] - t_change) / math.pi if bad.size else 0.0
    step = np.abs(np.diff(traj.theta, axis=0)).max()
    return peaks[after].min() / 50.0, settle_cycles, step


@pytest.mark.parametrize('phase', np.linspace(0, 0.9375, 16))
def test_omega_step_at_any_phase_keeps_the_hip_amplitude(phase):
    low, settle, step = omega_step(True, phase)
    assert low >= 0.95
    assert settle <= 2.0
    assert step < 1.25   # deg per 5 ms (the fastest joint moves ≤ 0.6 at ω = 2): no jump


def test_naive_omega_step_collapses_the_hip():
    low, settle, _ = omega_step(False, 0.25)
    assert low < 0.6
    assert settle > 5


@pytest.mark.parametrize('new_amplitude', [30.0, 60.0, 20.0, 40.0])
@pytest.mark.parametrize('phase', [0.0, 0.3, 0.6])
def test_hip_amplitude_change_settles_in_three_cycles_without_overshoot(new_amplitude, phase):
    t_change = (3 + phase) * TWO_PI
    gen = PatternGenerator(NET, dt=COARSE_DT)
    traj = simulate(gen, t_change + 6 * TWO_PI, sample=COARSE_DT,
                    events=[(t_change, retarget(hip_amplitude=new_amplitude))])
    times, peaks = hip_extrema(traj.t, traj.theta[:, 1], traj.dtheta[:, 1])
    peaks = np.abs(peaks)
    after = times > t_change
    bad = np.nonzero(after & (np.abs(peaks / new_amplitude - 1) > 0.02))[0]
    settle = (times[bad[-1]] - t_change) / TWO_PI if bad.size else 0.0
    assert settle <= 3.0
    high, low = max(50.0, new_amplitude), min(50.0, new_amplitude)
    assert peaks[after].max() <= 1.05 * high
    assert peaks[after].min() >= low / 1.05
    assert np.abs(np.diff(traj.theta, axis=0)).max() < 0.6   # deg per 5 ms (fastest: ≤ 0.3)
    check_on_target(last_cycles(traj, 2), 1.0, new_amplitude)


def test_an_invalid_target_is_refused_and_changes_nothing():
    gen = PatternGenerator(NET)
    gen.advance_to(1.0)
    before = (gen.target, gen.omega, gen.hip_amplitude, tuple(gen.y))
    for kwargs in ({'omega': float('nan')}, {'omega': 0.0}, {'omega': -1.0},
                   {'hip_amplitude': float('inf')}, {'hip_amplitude': -5.0},
                   {'omega': 'fast'}):
        with pytest.raises(ConfigError):
            gen.set_target(**kwargs)
    assert (gen.target, gen.omega, gen.hip_amplitude, tuple(gen.y)) == before


# -- perturbations -------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def unperturbed_run(scale):
    """Return (t, θ, θ̇) of the unkicked network, coupling scaled by ``scale``."""
    ref = simulate(PatternGenerator(NET.with_coupling_scale(scale), dt=COARSE_DT), 16 * TWO_PI,
                   sample=0.01)
    return ref.t, ref.theta, ref.dtheta


def recovery_cycles(scale, joint, phase):
    """Return hip cycles after the kick until every half-cycle amplitude is within 5 %."""
    t_kick = (3 + phase) * TWO_PI
    kicked = simulate(PatternGenerator(NET.with_coupling_scale(scale), dt=COARSE_DT), 16 * TWO_PI,
                      sample=0.01,
                      events=[(t_kick, perturbation(NET.index(joint), 0.0, 0.35, unit='rad'))])
    t, theta, dtheta = unperturbed_run(scale)
    np.testing.assert_array_equal(kicked.t, t)
    seconds = amplitude_recovery(t, (kicked.theta, kicked.dtheta), (theta, dtheta), t_kick)
    assert seconds > 0, 'the kick must be visible'
    return seconds / TWO_PI


KICKS = [(3, 0.3), (3, 0.65), (3, 0.9), (12, 0.05), (12, 0.45), (12, 0.8)]


@pytest.mark.parametrize('joint, phase', KICKS)
def test_coupled_network_absorbs_a_knee_kick_within_three_cycles(joint, phase):
    assert recovery_cycles(1.0, joint, phase) <= 3.0


def test_uncoupled_network_takes_more_than_ten_cycles():
    cycles = [recovery_cycles(0.0, joint, phase) for joint, phase in KICKS]
    assert recovery_cycles(0.0, 3, 0.3) > 10    # the simulator's demonstration kick
    assert np.median(cycles) > 10


# -- guard ---------------------------------------------------------------------------------


def test_guard_replaces_a_non_finite_state_by_the_limit_cycle():
    gen = PatternGenerator(NET)
    gen.advance_to(2.0)
    phase = gen.phase
    y = list(gen.y)
    y[0] = float('nan')
    gen.y = tuple(y)
    gen.advance_to(2.01)
    assert gen.recoveries == 1
    assert np.all(np.isfinite(gen.y))
    theta, _ = gen.limit_cycle_state(gen.phase)
    np.testing.assert_allclose(gen.positions, theta, atol=1e-9)
    assert abs(gen.phase - phase) < 0.05
    y = list(gen.y)
    y[4] += 1e6   # hip velocity far outside the bounds: caught on the next advance
    gen.y = tuple(y)
    gen.advance_to(2.02)
    assert gen.recoveries == 2
    assert np.all(np.array(gen.swings()) <= gen.bounds()[2])


def test_a_zero_length_advance_still_guards():
    """A re-base advances by nothing: the state it leaves must still pass the guard."""
    gen = PatternGenerator(NET)
    gen.advance_to(1.0)
    y = list(gen.y)
    y[1] += 500.0   # 500 deg on the hip
    gen.y = tuple(y)
    gen.advance_to(1.0)
    assert gen.recoveries == 1
    assert np.all(np.array(gen.swings()) <= gen.bounds()[2])


def test_a_kick_the_guard_cannot_hold_is_refused_whole():
    gen = PatternGenerator(NET)
    gen.advance_to(1.0)
    before = gen.y
    with pytest.raises(ValueError, match='theta9 would swing'):
        gen.perturb(1, 0.0, 5.0, unit='rad')
    assert gen.y == before
    with pytest.raises(ValueError, match='finite'):
        gen.perturb(1, float('nan'), 0.0)
    assert gen.y == before


def test_soak_keeps_the_limit_cycle():
    """After settling, 3·10⁵ steps at 1 ms (300 s, 48 cycles) move the amplitudes < 0.1 %."""
    gen = PatternGenerator(NET, dt=1e-3, max_gap=math.inf)
    gen.advance_to(30 * TWO_PI)      # from the harmonic-balance target onto the true cycle
    first = simulate(gen, 2.2 * TWO_PI, sample=0.005)
    gen.advance_to(gen.t + 300.0)    # 3·10⁵ steps in one call
    assert gen.skipped_time == 0 and gen.recoveries == 0
    last = simulate(gen, 2.2 * TWO_PI, sample=0.005)
    a = cycle_table(first.t, first.theta, first.dtheta)
    b = cycle_table(last.t, last.theta, last.dtheta)
    drift = np.abs(b['amplitude'][-1] / a['amplitude'][-1] - 1)
    assert drift.max() < 1e-3, drift
    assert abs(b['hip_amplitude'][-1] / a['hip_amplitude'][-1] - 1) < 1e-3


# -- the target solution and the look-ahead ---------------------------------------------------

def test_target_cycle_is_the_limit_cycle_state_sampled():
    gen = PatternGenerator(NET, omega=2.0, hip_amplitude=40.0)
    theta, dtheta = gen.target_cycle(samples=64)
    for k, phase in enumerate(np.arange(64) * TWO_PI / 64):
        expected = gen.limit_cycle_state(phase)
        np.testing.assert_allclose(theta[k], expected[0], atol=1e-12)
        np.testing.assert_allclose(dtheta[k], expected[1], atol=1e-12)
    # another gait, in rad, without touching the generator
    theta, dtheta = gen.target_cycle(4.0, math.radians(30.0), unit='rad')
    assert np.degrees(theta[:, 1].max()) == pytest.approx(30.0)
    assert np.degrees(dtheta[:, 1].max()) == pytest.approx(4.0 * 30.0, rel=1e-3)
    assert (gen.target.omega, gen.target.hip_amplitude) == (2.0, 40.0) and gen.omega == 2.0


def ticked(gen, t_end, tick=1e-3):
    """Advance ``gen`` to ``t_end`` in ticks of ``tick`` s, as the node's timer does."""
    while gen.t < t_end - 1e-12:
        gen.advance_to(min(t_end, gen.t + tick))


@pytest.mark.parametrize('omega', [0.5, 3.0, 20.0])
@pytest.mark.parametrize('change', [False, True])
def test_predict_is_the_generator_own_future(change, omega):
    """
    The look-ahead is what 1 ms ticks give: within 1e-8 rad on a gait, close through a ramp.

    It steps at PREDICT_RATE_STEP over the fastest rate (5 ms at omega 0.5) and, through a
    ramp, re-resolves the gait every PREDICT_RAMP_UPDATE instead of every RAMP_UPDATE.
    """
    gen = PatternGenerator(NET, omega=omega)
    gen.advance_to(1.234)
    if change:  # through a ramp and, at omega 3, a half switch
        gen.set_target(omega=min(20.0, 1.5 * omega), hip_amplitude=40.0)
    before = (gen.y, gen.t, gen.half, gen.omega, gen.hip_amplitude, gen.in_transition)
    offsets = np.linspace(0.0, 0.5, 11)
    theta, dtheta = gen.predict(offsets, unit='rad')
    assert (gen.y, gen.t, gen.half, gen.omega, gen.hip_amplitude, gen.in_transition) == before
    np.testing.assert_allclose(theta[0], gen.state_in('rad')[0], atol=0)
    t0 = gen.t
    # rad, rad/s; measured 6e-3 rad and 0.076 rad/s through the ramp, 2e-9 rad without
    tolerance = (0.015, 0.15) if change else (1e-8, 1e-7)
    for k, offset in enumerate(offsets):
        ticked(gen, t0 + offset)
        position, velocity = gen.state_in('rad')
        np.testing.assert_allclose(theta[k], position, atol=tolerance[0])
        np.testing.assert_allclose(dtheta[k], velocity, atol=tolerance[1])
