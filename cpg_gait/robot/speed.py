"""
Walking speed: v = step_length(A_h) · ω/π, and a speed command split into (ω, A_h).

Two steps per hip cycle of 2π/ω make the cadence c = ω/π steps/s; with the step length L at
double support (:func:`cpg_gait.core.kinematics.step_length`, the legs of a
:class:`~cpg_gait.core.kinematics.LegModel`) the speed is v = L · c.

A speed alone does not fix the pair (L, c). :class:`SpeedPolicy` follows human walking, which
keeps the *walk ratio* L / c nearly constant over its speeds (about 0.0065 m per step/min,
Sekiya & Nagasaki 1998), scaled to the robot's legs by Froude similarity: in units of the leg
length ℓ and of the time sqrt(ℓ/g) the ratio is the dimensionless ``walk_ratio``
r = (L/ℓ) / (c·sqrt(ℓ/g)), 1.43 for a human (0.39 m·s at ℓ = 0.9 m). So::

    L / c = r · ℓ^1.5 / sqrt(g),   L = sqrt(v · L/c),   c = sqrt(v / (L/c))

and where L or c would leave the allowed ranges of A_h or ω the one at its bound stays there
and the other takes the rest of the speed. Speeds beyond what the ranges reach are clamped.

A walker whose speed does not follow the kinematic model (one that walks free on its
feedback: docs/feedback.md) holds its gait instead and lets foot placement hold the speed:
with ``placement_max`` > 0, :meth:`SpeedPolicy.split` keeps ω and A_h and the speed, clamped
to ``placement_max``, is the placement terms' v_ref.
"""

import math

from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.kinematics import step_length
from cpg_gait.robot.inputs import SPECS
import numpy as np

#: Dimensionless walk ratio (L/ℓ) / (c·sqrt(ℓ/g)) of human walking: 0.39 m·s at ℓ = 0.9 m.
WALK_RATIO = SPECS['walk_ratio'].default
#: Gravity [m/s²] of the Froude scaling.
GRAVITY = 9.81
#: Ranges of ω [rad/s] and A_h [rad]: those of the node's parameters.
OMEGA_RANGE = (SPECS['omega'].low, SPECS['omega'].high)
HIP_AMPLITUDE_RANGE = (SPECS['hip_amplitude'].low, SPECS['hip_amplitude'].high)
_GRID = 4001  # samples of step_length over the A_h range, for its inverse


def speed(omega, hip_amplitude, model=DEFAULT_MODEL):
    """Return the walking speed [m/s] of ω [rad/s] and A_h [rad]: step_length · ω/π."""
    return step_length(hip_amplitude, model=model) * omega / math.pi


class SpeedPolicy:
    """
    Split a walking speed into (ω, A_h) at a constant Froude-scaled walk ratio.

    Parameters
    ----------
    walk_ratio: the dimensionless walk ratio r (see the module docstring), > 0.
    model: the legs (:class:`~cpg_gait.core.kinematics.LegModel`); ℓ = femur + tibia.
    omega_range: allowed (lowest, highest) ω [rad/s].
    hip_amplitude_range: allowed (lowest, highest) A_h [rad], e.g. within the joint limits.
    placement_max: > 0: the gait stays and foot placement holds speeds up to this [m/s]
        (the node's ``placement_speed_max``); 0: the walk ratio splits them.

    """

    def __init__(self, walk_ratio=WALK_RATIO, model=DEFAULT_MODEL, omega_range=OMEGA_RANGE,
                 hip_amplitude_range=HIP_AMPLITUDE_RANGE, placement_max=0.0):
        if isinstance(placement_max, bool) or not isinstance(placement_max, (int, float)) \
                or not (math.isfinite(placement_max) and placement_max >= 0):
            raise ValueError(f'placement_max must be a finite number >= 0, got '
                             f'{placement_max!r}')
        self.placement_max = float(placement_max)
        if isinstance(walk_ratio, bool) or not isinstance(walk_ratio, (int, float)) \
                or not (math.isfinite(walk_ratio) and walk_ratio > 0):
            raise ValueError(f'walk_ratio must be a finite number > 0, got {walk_ratio!r}')
        for name, (low, high) in (('omega_range', omega_range),
                                  ('hip_amplitude_range', hip_amplitude_range)):
            if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
                raise ValueError(f'{name} must be 0 < low < high, got {(low, high)!r}')
        self.walk_ratio = float(walk_ratio)
        self.model = model
        self.omega_range = (float(omega_range[0]), float(omega_range[1]))
        self.hip_amplitude_range = (float(hip_amplitude_range[0]),
                                    float(hip_amplitude_range[1]))
        leg = model.femur + model.tibia
        #: step length per cadence L/c [m·s] for these legs
        self.step_per_cadence = self.walk_ratio * leg ** 1.5 / math.sqrt(GRAVITY)
        self._amplitudes = np.linspace(*self.hip_amplitude_range, _GRID)
        self._lengths = np.asarray(step_length(self._amplitudes, model=model), float)
        if not np.all(np.diff(self._lengths) > 0):
            raise ValueError('the step length does not grow with A_h over hip_amplitude_range')
        low, high = self.omega_range
        self.reachable = (float(self._lengths[0]) * low / math.pi,
                          float(self._lengths[-1]) * high / math.pi)

    def hip_amplitude_for(self, length):
        """Return the A_h [rad] whose step length is ``length`` [m] (clamped to the range)."""
        return float(np.interp(length, self._lengths, self._amplitudes))

    def split(self, v):
        """
        Return (ω [rad/s], A_h [rad], v_used [m/s]) for the speed ``v`` > 0 [m/s].

        ``v_used`` is ``v`` clamped to :attr:`reachable`; a caller warns when it differs.
        Held by placement (``placement_max`` > 0): (None, None, v clamped to it), the gait
        unchanged. Raises ValueError for a non-finite, zero or negative speed.
        """
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f'speed must be a finite number, got {v!r}')
        if v <= 0:
            raise ValueError(f'speed must be > 0 m/s to walk, got {v!r}')
        if self.placement_max:
            return None, None, min(float(v), self.placement_max)
        v = min(max(float(v), self.reachable[0]), self.reachable[1])
        (w_low, w_high), (l_low, l_high) = self.omega_range, self._lengths[[0, -1]]
        length = math.sqrt(v * self.step_per_cadence)
        length = min(max(length, l_low), l_high)
        omega = math.pi * v / length
        if not w_low <= omega <= w_high:
            omega = min(max(omega, w_low), w_high)
            length = math.pi * v / omega
        return omega, self.hip_amplitude_for(length), v

    def speed(self, omega, hip_amplitude):
        """Return the speed [m/s] of ω [rad/s] and A_h [rad] with these legs."""
        return speed(omega, hip_amplitude, self.model)
