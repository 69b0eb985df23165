"""How much of a swing clears: the centred span of a clearance profile."""

from cpg_gait.core.swing_clearance import centred_span, MIN_CLEARANCE
import numpy as np
import pytest


def test_centred_span_is_the_part_of_a_swing_that_clears():
    fraction = np.linspace(0.0, 1.0, 1001)
    lift = 0.05 * np.minimum(1.0, np.minimum(fraction, 1.0 - fraction) / 0.1)  # up in a tenth
    assert centred_span(fraction, lift) == pytest.approx(0.96)  # 1 cm up after 2 %
    dipped = np.where(np.abs(fraction - 0.6) < 0.01, 0.005, lift)  # a dip mid-swing
    assert centred_span(fraction, dipped) == pytest.approx(0.18)  # the centre up to it
    assert centred_span(fraction, np.where(np.abs(fraction - 0.5) < 0.01, 0.0, lift)) == 0.0
    assert centred_span(fraction, np.full_like(fraction, MIN_CLEARANCE)) == 1.0
