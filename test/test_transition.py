"""The ramp of a change of gait and the phase-preserving state map."""

from cpg_gait.core.transition import map_state
from cpg_gait.core.transition import Ramp
from cpg_gait.core.transition import smoothstep
import pytest


def test_smoothstep_is_flat_at_both_ends_and_clipped():
    assert smoothstep(-1.0) == 0.0 and smoothstep(2.0) == 1.0
    assert smoothstep(0.5) == 0.5
    eps = 1e-6
    assert smoothstep(eps) / eps < 1e-5              # zero slope where the ramp begins
    assert (1.0 - smoothstep(1.0 - eps)) / eps < 1e-5  # and where it ends


def test_ramp_goes_from_the_first_values_to_the_second():
    ramp = Ramp(start=2.0, duration=1.0, omega=(1.0, 3.0), hip_amplitude=(50.0, 30.0))
    assert ramp.end == 3.0
    assert ramp.at(1.0) == (1.0, 50.0, False)
    assert ramp.at(2.5) == (2.0, 40.0, False)
    assert ramp.at(3.0) == (3.0, 30.0, True)
    assert Ramp(0.0, 0.0, (1.0, 2.0), (None, None)).at(0.0) == (2.0, None, True)


def test_map_state_keeps_phase_and_scales_the_hip_about_its_offset():
    theta, dtheta = map_state([10.0, 20.0, -5.0], [1.0, -4.0, 2.0], omega_ratio=2.0, hip=1,
                              hip_offset=5.0, amplitude_ratio=0.5)
    assert theta == [10.0, 12.5, -5.0]                 # the knees do not move
    assert dtheta == [2.0, -4.0, 4.0]                  # hip: x2 (omega) x0.5 (amplitude)
    same = map_state([1.0, 2.0], [3.0, 4.0], 1.0)
    assert same == ([1.0, 2.0], [3.0, 4.0])
    with pytest.raises(TypeError):
        map_state([1.0], [1.0])


def test_a_ramp_that_replaces_one_under_way_keeps_its_rate_and_never_overshoots():
    # issue 22 item 8: a restarted smoothstep has slope zero, so a target changed every
    # 50 ms never got there
    first = Ramp(0.0, 1.0, (1.0, 3.0), (50.0, 30.0))
    t = 0.3
    w, a, _ = first.at(t)
    rates = first.rates_at(t)
    second = Ramp.continued(first, t, 1.0, (w, 3.1), (a, 29.0))
    assert second.rates == pytest.approx(rates)
    eps = 1e-6
    w1, a1, _ = second.at(t + eps)
    assert (w1 - w) / eps == pytest.approx(rates[0], rel=1e-3)
    assert (a1 - a) / eps == pytest.approx(rates[1], rel=1e-3)
    samples = [second.at(t + k * 1e-3) for k in range(1001)]
    omegas = [s[0] for s in samples]
    assert all(b >= c - 1e-12 for b, c in zip(omegas[1:], omegas)) and max(omegas) <= 3.1
    assert samples[-1][2] and samples[-1][:2] == (3.1, 29.0)
    # a target just ahead: the ramp is shortened instead of carrying ω past it
    near = Ramp.continued(first, t, 1.0, (w, w + 0.01), (a, a))
    assert near.duration < 1.0
    assert max(near.at(t + k * near.duration / 500)[0] for k in range(501)) <= w + 0.01
    # a target behind: the rate is dropped (a kink, as a ramp from rest)
    back = Ramp.continued(first, t, 1.0, (w, 1.0), (a, a))
    assert back.rates[0] == 0.0 and back.duration == 1.0
    assert Ramp.continued(None, t, 1.0, (w, 3.0), (a, a)).rates == (0.0, 0.0)
