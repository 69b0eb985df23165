"""
A spread phase reset: no joint outruns 1.5× its walking speed, and the phase gets there.

Each case runs two generators side by side from the same settled state: one takes a touchdown
at a phase error (spread, the default), the other runs on unshifted. The warped one's joints
are sampled at 1 kHz and their finite-difference speeds compared with each joint's largest
speed over an unperturbed cycle; half a hip cycle later its phase must lead the unshifted
twin's by the scheduled shift.
"""

import math

from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.phase_reset import PhaseReset, touchdown_phase
from cpg_gait.core.phase_warp import (check_spread, excess_rate, MAX_EXCESS, MIN_EXCESS, moved,
                                      PhaseWarp, warp_duration, warp_limits)
import numpy as np
import pytest

NET = load_network()
TWO_PI = 2 * math.pi
DT = 1e-3
RULE = 1.5   # the walk/stand rule: no joint faster than 1.5× its largest walking speed


def wrap(angle):
    return (angle + math.pi) % TWO_PI - math.pi


def settled(omega, phase):
    gen = PatternGenerator(NET, omega=omega, dt=DT)
    end = (3 + phase / TWO_PI) * TWO_PI / omega
    while gen.t < end:
        gen.advance_to(min(gen.t + 1.0, end))
    return gen


def largest_speeds(omega):
    """Each joint's largest |finite-difference speed| over two unperturbed cycles."""
    gen = settled(omega, 0.0)
    positions = [gen.positions]
    for _ in range(int(2 * TWO_PI / omega / DT)):
        gen.advance_to(gen.t + DT)
        positions.append(gen.positions)
    return np.abs(np.diff(np.array(positions), axis=0)).max(axis=0) / DT


@pytest.mark.parametrize('omega', [0.5, 0.6, 1.0, 4.0])
@pytest.mark.parametrize('error', [-math.pi + 0.002, -math.pi + 0.018, -2.0, -0.6, 0.3, 0.6,
                                   1.2, math.pi - 0.008])
def test_a_touchdown_at_any_error_keeps_every_joint_within_the_rule(omega, error):
    leg = 'leg_b'
    gen = settled(omega, touchdown_phase(leg) - error)   # lands `error` early
    twin = settled(omega, touchdown_phase(leg) - error)
    limit = RULE * largest_speeds(omega)
    actual = wrap(touchdown_phase(leg) - gen.phase)   # `error` to within the settling
    shift = PhaseReset(gain=1.0, max_step=math.pi).touchdown(gen, leg)
    low, high = warp_limits()
    assert low <= shift <= high
    assert shift == pytest.approx(min(max(actual, low), high))
    half_cycle = math.pi / omega
    previous = np.array(gen.positions)
    worst = 0.0
    for k in range(1, int(half_cycle / DT) + 2):
        gen.advance_to(gen.t + DT)
        twin.advance_to(twin.t + DT)
        now = np.array(gen.positions)
        assert np.all(np.isfinite(now))
        worst = max(worst, float(np.max(np.abs(now - previous) / DT / limit)))
        previous = now
    assert worst <= 1.0, f'a joint reached {worst * RULE:.2f}× its walking speed'
    # half a hip cycle on, the phase leads its unshifted twin by the shift: the warp is one of
    # time (δ/F), and at low ω the hip's phase runs unevenly along its orbit (7 % at ω 0.5)
    assert abs(wrap(gen.phase - twin.phase - shift)) < 0.02 + 0.1 * abs(shift)
    assert not gen.warp and gen.recoveries == 0


@pytest.mark.parametrize('omega', [0.6, 4.0])
@pytest.mark.parametrize('error', [-2.0, -0.4, 0.1, 0.6])
def test_a_short_spread_arrives_sooner_and_keeps_the_rule(omega, error):
    leg, spread = 'leg_b', 0.05
    gen = settled(omega, touchdown_phase(leg) - error)
    twin = settled(omega, touchdown_phase(leg) - error)
    limit = RULE * largest_speeds(omega)
    shift = PhaseReset(gain=1.0, max_step=math.pi, spread=spread).touchdown(gen, leg)
    duration = warp_duration(shift, omega, spread)
    half_cycle = math.pi / omega
    # the band's shortest warp, or spread × half a cycle, never more than half a cycle
    peak = MAX_EXCESS if shift > 0 else -MIN_EXCESS
    assert duration == pytest.approx(min(half_cycle, max(spread * half_cycle,
                                                         2 * abs(shift) / (omega * peak))))
    if abs(shift) < 0.5:
        assert duration < 0.8 * half_cycle
    previous = np.array(gen.positions)
    worst = 0.0
    for _ in range(int(duration / DT) + 2):
        gen.advance_to(gen.t + DT)
        twin.advance_to(twin.t + DT)
        now = np.array(gen.positions)
        worst = max(worst, float(np.max(np.abs(now - previous) / DT / limit)))
        previous = now
    assert worst <= 1.0, f'a joint reached {worst * RULE:.2f}× its walking speed'
    # the warp is over by its own end, and the phase leads its twin by the shift
    assert not gen.warp
    assert abs(wrap(gen.phase - twin.phase - shift)) < 0.02 + 0.1 * abs(shift)


def test_the_duration_of_a_warp():
    half = math.pi / 4.0
    assert warp_duration(0.1, 4.0) == pytest.approx(half)           # spread 1: the half cycle
    assert warp_duration(0.1, 4.0, 0.25) == pytest.approx(0.25 * half)   # the floor
    # the band: an advance of 0.5 rad needs 2·0.5 / (4·0.45) s at the largest excess
    assert warp_duration(0.5, 4.0, 0.05) == pytest.approx(1.0 / (4.0 * MAX_EXCESS))
    assert warp_duration(-0.5, 4.0, 0.05) == pytest.approx(1.0 / (4.0 * -MIN_EXCESS))
    high = warp_limits()[1]
    assert warp_duration(high, 4.0, 0.05) == pytest.approx(half)   # never beyond half a cycle
    warp = PhaseWarp()
    warp.add(0.0, 0.5, 4.0, spread=0.05)
    peak = warp.rate(0.5 * warp_duration(0.5, 4.0, 0.05))
    assert peak == pytest.approx(1.0 + MAX_EXCESS)


@pytest.mark.parametrize('bad', [0.0, -0.5, 1.5, math.nan, '0.5', None])
def test_a_spread_outside_0_1_is_refused(bad):
    for make in (check_spread, lambda s: PhaseReset(gain=0.5, spread=s),
                 lambda s: PhaseWarp().add(0.0, 0.1, 4.0, s)):
        with pytest.raises(ValueError, match='phase_reset_spread'):
            make(bad)
    # a bool is no share; PhaseReset takes True (the half cycle) and False (at once)
    with pytest.raises(ValueError, match='phase_reset_spread'):
        check_spread(True)
    assert PhaseReset(spread=True).spread is True and PhaseReset(spread=False).spread is False


def test_a_second_touchdown_counts_the_shift_still_under_way():
    gen = settled(4.0, -0.4)
    first = gen.reset_phase(0.0, spread=True)
    assert first == pytest.approx(0.4, abs=0.01)
    # at once again, the same target: nothing more to do, the warp already carries it
    assert gen.reset_phase(0.0, spread=True) == pytest.approx(0.0, abs=1e-9)


def test_the_warp_starts_and_ends_at_the_clock_rate():
    warp = PhaseWarp()
    frequency = 4.0
    delta = warp.add(10.0, 0.5, frequency)
    duration = math.pi / frequency
    assert warp.rate(10.0) == 1.0 and warp.rate(10.0 + duration) == pytest.approx(1.0)
    assert warp.rate(10.0 + 0.5 * duration) == pytest.approx(1.0 + 2 * delta / math.pi)
    assert moved(10.0 + duration, 10.0, duration, delta) == pytest.approx(delta)
    # the excess integrates to δ/F (checked numerically, not by the closed form)
    s = np.linspace(10.0, 10.0 + duration, 20001)
    u = np.array([excess_rate(x, 10.0, duration, delta, frequency) for x in s])
    assert np.trapezoid(u, s) * frequency == pytest.approx(delta, rel=1e-6)
    assert warp.remaining(10.0 + 0.5 * duration) == pytest.approx(0.5 * delta)
    warp.expire(10.0 + duration)
    assert not warp


def test_overlapping_warps_stay_in_the_band():
    warp = PhaseWarp()
    for k in range(5):
        warp.add(0.01 * k, 10.0, 4.0)   # each clipped to the largest advance
    assert all(1.0 <= warp.rate(t) <= 1.0 + MAX_EXCESS for t in np.linspace(0, 1, 101))


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_a_non_finite_shift_is_refused(bad):
    with pytest.raises(ValueError, match='finite'):
        PhaseWarp().add(0.0, bad, 4.0)
