"""
How much of a swing clears the ground: the one measure for simulated cycles and the body.

A swing foot should clear the ground by ``MIN_CLEARANCE``, but no foot does over its whole
swing: every swing starts and ends with the foot on the ground, so a foot that moves
continuously spends part of it below 1 cm, lifting off and landing. In the half-cycle model,
where the legs change roles at an instant and clearance is taken against the stance foot, this
shows as a change of sign: the clearance just after the change is minus the clearance just
before (the same two feet, swing and stance swapped), so they cannot both be ≥ 1 cm.
:func:`centred_span` therefore says how much of a swing, centred, does clear. The walking
preset's cycles (:mod:`cpg_gait.walker.walk_preset`) and the walker's measured swings
(:mod:`cpg_gait.walker.body`) are both given it.
"""

import numpy as np

MIN_CLEARANCE = 0.01  # m


def centred_span(fraction, gap):
    """
    Return the largest centred part of a swing (a fraction) over which ``gap`` is ≥ 1 cm.

    ``fraction`` places each sample in its swing (0 at its start, 1 at its end), ``gap`` is its
    clearance [m]. The span is 1 − 2w for the smallest excluded window w at each end (in steps
    of 0.01) at which the clearance is at least ``MIN_CLEARANCE``, 0 if none.
    """
    fraction, gap = np.asarray(fraction, float), np.asarray(gap, float)
    for w in np.arange(0, 51) / 100.0:
        inside = (fraction >= w) & (fraction <= 1.0 - w)
        if inside.any() and gap[inside].min() >= MIN_CLEARANCE:
            return round(float(1.0 - 2.0 * w), 2)
    return 0.0
