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
