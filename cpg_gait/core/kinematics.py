"""
Sagittal-plane (2D) leg kinematics of the paper's biped locomotor model.

Forward kinematics of the two legs of Pina Filho & Dutra's 2D biped model (Fig. 9), with the
segment lengths of Table 3, used to turn the CPG's hip and knee angles into stick-figure points,
to compute the step length at double support and to draw the gait of Figs 12-14.

Plain numpy, no ROS.

Conventions
-----------
* Every angle of this module's API is in RADIANS (the caller converts from degrees).
* Hip frame: origin at the hip, x forward, y up. Segment directions are measured from the
  downward vertical, positive = forward (counter-clockwise when x points right): a segment at
  angle ``phi`` points along ``(sin(phi), -cos(phi))``.
* ``theta9`` (paper θ9, ``hip_angle``) is the angle between the two thighs. ``theta9 > 0``
  means leg B is ahead of leg A. Thigh A points at ``-theta9 / 2``, thigh B at
  ``+theta9 / 2``.
* ``theta3`` (paper θ3) is leg A's knee angle and ``theta12`` (paper θ12) leg B's, both relative
  to the thigh, in the paper's signs: the knee flexion of leg A is ``theta3`` and that of leg B
  is ``-theta12`` (the paper's θ12 is negative when flexed, Table 2 offsets -13/-32, while θ3
  is positive when flexed, offsets 32/13). Flexion folds the shank backwards:
  ``shank angle = thigh angle - flexion``.
* The foot is rigidly at a right angle to the shank and points forward (toe = ankle +
  foot * (cos(shank), sin(shank))); the 2D model has no ankle oscillator, so the ankle angle is
  not modelled.
* Leg A is the leg of knee θ3, leg B the leg of knee θ12; ``stance`` is 0 for leg A and 1 for
  leg B.
* World frame (:func:`walk`): x forward, y up, ground at ``y = 0`` at the height of the stance
  ANKLE (not of the toe; the toe of a flexed stance leg may be slightly below or above ground).
"""

from dataclasses import dataclass
from dataclasses import fields

from cpg_gait.core.analysis import turning_points
import numpy as np

#: Paper θ3 at double support of the gait preset: θ3o + A3 = 32 - 29 = 3 degrees (Table 2).
DOUBLE_SUPPORT_KNEE_A = float(np.radians(3.0))
#: Paper θ12 at double support of the gait preset: θ12o + A12 = -13 + 10 = -3 degrees.
DOUBLE_SUPPORT_KNEE_B = float(np.radians(-3.0))

_POINT_NAMES = ('hip', 'knee_a', 'ankle_a', 'toe_a', 'knee_b', 'ankle_b', 'toe_b')
_STANCE_RULES = ('lowest', 'hip')


#: The range of a leg segment's length [m]: from a toy's to ten times a human's. Beyond it the
#: arithmetic of the speed policy and the step length breaks down (overflow, denormals).
MIN_SEGMENT_M = 0.01
MAX_SEGMENT_M = 10.0


@dataclass(frozen=True)
class LegModel:
    """
    Segment lengths of one leg in metres (paper Table 3); both legs are equal.

    Attributes
    ----------
    femur : float
        Hip-to-knee length (thigh).
    tibia : float
        Knee-to-ankle length (shank).
    foot : float
        Ankle-to-toe length, at a right angle to the shank.

    """

    femur: float = 0.37
    tibia: float = 0.37
    foot: float = 0.14

    def __post_init__(self):
        """Check the lengths: femur and tibia in [1 cm, 10 m], foot 0 or up to 10 m."""
        for name in ('femur', 'tibia', 'foot'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or not np.isfinite(value):
                raise ValueError(f'{name} must be a finite number [m], got {value!r}')
            low = 0.0 if name == 'foot' else MIN_SEGMENT_M
            if not low <= value <= MAX_SEGMENT_M:
                # 1e300 m overflowed the speed policy, 1e-320 m gave no step length at all
                raise ValueError(f'{name} must be within [{low:g}, {MAX_SEGMENT_M:g}] m, '
                                 f'got {value!r}')


#: The paper's model (Table 3): femur 0.37 m, tibia 0.37 m, foot 0.14 m.
DEFAULT_MODEL = LegModel()


@dataclass(frozen=True, eq=False)
class LegPoints:
    """
    Stick-figure points of both legs, each an array of shape ``(..., 2)`` holding ``(x, y)``.

    Leg A is the leg of knee θ3, leg B the leg of knee θ12.
    """

    hip: np.ndarray
    knee_a: np.ndarray
    ankle_a: np.ndarray
    toe_a: np.ndarray
    knee_b: np.ndarray
    ankle_b: np.ndarray
    toe_b: np.ndarray

    def as_dict(self):
        """Return the fields as a plain ``dict`` (name -> array)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, eq=False)
class WalkPoints(LegPoints):
    """
    World-frame stick-figure points of a gait (see :func:`walk`).

    Besides the points of :class:`LegPoints` (shape ``(n, 2)``) it holds the sample times ``t``
    (shape ``(n,)``) and ``stance`` (shape ``(n,)``, int: 0 = leg A, 1 = leg B).
    """

    t: np.ndarray
    stance: np.ndarray


def _direction(angle):
    """Return the unit vectors ``(sin, -cos)`` of segment angles, shape ``(..., 2)``."""
    return np.stack((np.sin(angle), -np.cos(angle)), axis=-1)


def _angles(*angles):
    """Return the angles as float arrays broadcast to a common shape."""
    return np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in angles))


def leg_points(theta3, theta9, theta12, model=DEFAULT_MODEL):
    """
    Return the hip-frame points of both legs for knee θ3, hip θ9 and knee θ12.

    Parameters
    ----------
    theta3 : array_like
        Paper θ3, leg A's knee angle [rad] (flexion = ``theta3``).
    theta9 : array_like
        Paper θ9, angle between the thighs [rad], positive when leg B is ahead.
    theta12 : array_like
        Paper θ12, leg B's knee angle [rad] (flexion = ``-theta12``).
    model : LegModel
        Segment lengths.

    Returns
    -------
    LegPoints
        Points with shape ``broadcast_shape + (2,)``; ``hip`` is all zeros.

    """
    theta3, theta9, theta12 = _angles(theta3, theta9, theta12)
    thigh_a = -0.5 * theta9
    thigh_b = 0.5 * theta9
    shank_a = thigh_a - theta3
    shank_b = thigh_b + theta12
    knee_a = model.femur * _direction(thigh_a)
    knee_b = model.femur * _direction(thigh_b)
    ankle_a = knee_a + model.tibia * _direction(shank_a)
    ankle_b = knee_b + model.tibia * _direction(shank_b)
    # The foot direction is the shank direction turned +90 degrees: (cos, sin), forward.
    toe_a = ankle_a + model.foot * np.stack((np.cos(shank_a), np.sin(shank_a)), axis=-1)
    toe_b = ankle_b + model.foot * np.stack((np.cos(shank_b), np.sin(shank_b)), axis=-1)
    return LegPoints(
        hip=np.zeros_like(knee_a),
        knee_a=knee_a, ankle_a=ankle_a, toe_a=toe_a,
        knee_b=knee_b, ankle_b=ankle_b, toe_b=toe_b)


def step_length(hip_amplitude, knee_a=DOUBLE_SUPPORT_KNEE_A, knee_b=DOUBLE_SUPPORT_KNEE_B,
                model=DEFAULT_MODEL):
    """
    Return the horizontal ankle-to-ankle distance at double support [m].

    The legs are evaluated at the hip extreme ``theta9 = hip_amplitude`` (leg B ahead when the
    amplitude is positive) with the knee angles of double support. The defaults are those of
    the gait preset (Table 2 at ``omega t = 0``: θ3 = 3 deg, θ12 = -3 deg), which give
    0.6250 m, 0.5058 m and 0.3828 m for amplitudes of 50, 40 and 30 degrees (the paper: 0.63,
    0.50 and 0.38 m). With straight legs (both knees 0) it is
    ``2 * (femur + tibia) * sin(hip_amplitude / 2)``.

    Parameters
    ----------
    hip_amplitude : array_like
        Hip amplitude A_h = θ9 at the extreme [rad].
    knee_a : array_like
        Paper θ3 at double support [rad] (positive = flexed).
    knee_b : array_like
        Paper θ12 at double support [rad] (negative = flexed).
    model : LegModel
        Segment lengths.

    Returns
    -------
    numpy.ndarray or float
        Non-negative distance, broadcast shape of the inputs (a float for scalar inputs).

    """
    points = leg_points(knee_a, hip_amplitude, knee_b, model)
    distance = np.abs(points.ankle_b[..., 0] - points.ankle_a[..., 0])
    return distance if distance.ndim else float(distance)


def measured_step_lengths(theta3, theta9, theta12, model=DEFAULT_MODEL):
    """
    Return the ankle-to-ankle horizontal distances at every extremum of θ9 [m].

    The turning points of the hip angle (:func:`~cpg_gait.core.analysis.turning_points`) are the
    double-support instants of the gait; at each one the legs of the given sample are
    evaluated, so this checks the step length of simulated (e.g. CPG-integrated) trajectories.

    Parameters
    ----------
    theta3 : array_like
        1-D samples of paper θ3 [rad].
    theta9 : array_like
        1-D samples of paper θ9 [rad].
    theta12 : array_like
        1-D samples of paper θ12 [rad].
    model : LegModel
        Segment lengths.

    Returns
    -------
    numpy.ndarray
        One non-negative distance per extremum, in time order (empty if there is none).

    """
    theta3, theta9, theta12 = _angles(theta3, theta9, theta12)
    if theta9.ndim != 1:
        raise ValueError('the angle samples must be 1-D')
    index = turning_points(theta9)
    points = leg_points(theta3[index], theta9[index], theta12[index], model)
    return np.abs(points.ankle_b[:, 0] - points.ankle_a[:, 0])


def _fill_ties(stance):
    """Return ``stance`` with each -1 replaced by the previous decided value (first: 0)."""
    stance = stance.copy()
    if stance[0] < 0:
        stance[0] = 0
    decided = np.where(stance >= 0, np.arange(stance.size), 0)
    return stance[np.maximum.accumulate(decided)]


def _stance_of(rule, theta9, ankle_a_y, ankle_b_y):
    """Return the stance leg per sample (0 = A, 1 = B) for a rule name or an explicit array."""
    n = theta9.size
    lowest = np.where(ankle_b_y < ankle_a_y, 1, np.where(ankle_a_y < ankle_b_y, 0, -1))
    if isinstance(rule, str):
        if rule not in _STANCE_RULES:
            raise ValueError(f'stance must be one of {_STANCE_RULES} or an array, got {rule!r}')
        if rule == 'lowest':
            return _fill_ties(lowest)
        # 'hip': leg B is stance while theta9 decreases (thigh B swings back), A while it rises.
        change = np.diff(theta9)
        change = np.concatenate((change[:1], change)) if n > 1 else np.zeros(1)
        stance = np.where(change < 0, 1, np.where(change > 0, 0, -1))
        if stance[0] < 0:
            stance[0] = lowest[0]
        return _fill_ties(stance)
    stance = np.asarray(rule)
    if stance.shape != (n,):
        raise ValueError(f'stance must have shape ({n},), got {stance.shape}')
    if not np.all((stance == 0) | (stance == 1)):
        raise ValueError('stance values must be 0 (leg A) or 1 (leg B)')
    return stance.astype(int)


def walk(t, theta3, theta9, theta12, model=DEFAULT_MODEL, stance='lowest'):
    """
    Return world-frame stick-figure points of a gait, with the stance foot kept on the ground.

    At sample ``k`` the stance leg is chosen by ``stance``:

    * ``'lowest'`` (default): the leg whose ankle is lowest in the hip frame (ties keep the
      previous stance; a tie at the first sample picks leg A).
    * ``'hip'``: the leg whose thigh rotates backwards, i.e. leg B while θ9 decreases and leg A
      while θ9 increases (change from sample ``k - 1`` to ``k``); the stance then switches at
      the extrema of θ9 (double support), as in the paper's figures.
    * an int array of shape ``(n,)`` with 0 (leg A) or 1 (leg B) per sample.

    The hip height puts the stance ankle at ``y = 0``. The hip's x advances so that the stance
    ankle does not move while it is stance::

        x_hip[k] = x_hip[k - 1] - (ankle_x[k] - ankle_x[k - 1])

    with ``ankle_x`` the hip-frame x of the stance ankle of sample ``k``; at a stance change the
    new stance ankle stays wherever it is. The first stance ankle is at world ``x = 0``.

    Note: with the ideal Table 2 trajectories the swing ankle is lower than the stance ankle in
    the late swing, so ``'lowest'`` switches stance early (near θ9 = ±27 deg for A_h = 50 deg)
    and the hip advances only about 0.34 m per hip cycle; ``'hip'`` gives two step lengths per
    cycle (about 1.25 m, monotonic for A_h >= 40 deg) with the swing ankle dipping up to about
    5 cm below ground. With ``'lowest'`` the result depends slightly on the sampling, since the
    new stance ankle's (swing) motion over the switching sample moves the hip.

    Parameters
    ----------
    t : array_like
        1-D sample times (only carried into the result).
    theta3 : array_like
        1-D samples of paper θ3 [rad].
    theta9 : array_like
        1-D samples of paper θ9 [rad].
    theta12 : array_like
        1-D samples of paper θ12 [rad].
    model : LegModel
        Segment lengths.
    stance : str or array_like
        ``'lowest'``, ``'hip'`` or an explicit per-sample stance array.

    Returns
    -------
    WalkPoints
        World points of shape ``(n, 2)``, ``t`` and ``stance`` of shape ``(n,)``.

    """
    t, theta3, theta9, theta12 = _angles(t, theta3, theta9, theta12)
    if t.ndim != 1 or t.size == 0:
        raise ValueError('t and the angle samples must be 1-D and not empty')
    local = leg_points(theta3, theta9, theta12, model)
    legs = _stance_of(stance, theta9, local.ankle_a[:, 1], local.ankle_b[:, 1])
    on_b = legs == 1
    ankle = np.where(on_b[:, None], local.ankle_b, local.ankle_a)
    # Hip-frame x of sample k's stance ankle at samples k - 1 and k.
    previous_x = np.where(on_b[1:], local.ankle_b[:-1, 0], local.ankle_a[:-1, 0])
    advance = -(ankle[1:, 0] - previous_x)
    hip_x = -ankle[0, 0] + np.concatenate(([0.0], np.cumsum(advance)))
    hip = np.stack((hip_x, -ankle[:, 1]), axis=-1)
    world = {name: value + hip for name, value in local.as_dict().items()}
    world['hip'] = hip
    return WalkPoints(t=t, stance=legs, **world)
