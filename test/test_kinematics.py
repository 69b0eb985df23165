"""Tests of the sagittal leg kinematics (paper Table 3, Figs 12-14)."""

import dataclasses

from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.kinematics import leg_points
from cpg_gait.core.kinematics import LegModel
from cpg_gait.core.kinematics import measured_step_lengths
from cpg_gait.core.kinematics import step_length
from cpg_gait.core.kinematics import walk
import numpy as np
import pytest


def ideal_gait(amplitude_deg=50.0, cycles=2, samples_per_cycle=1000):
    """
    Return ideal Table 2 trajectories ``(wt, theta3, theta9, theta12)`` in radians.

    First half of each hip cycle (0 < wt <= pi): θ3 = 32 - 29 cos 2wt, θ12 = -13 + 10 cos 2wt;
    second half: θ3 = 13 - 10 cos 2wt, θ12 = -32 + 29 cos 2wt; θ9 = A cos wt (degrees).
    """
    wt = np.linspace(0.0, 2.0 * np.pi * cycles, samples_per_cycle * cycles + 1)
    phase = np.mod(wt, 2.0 * np.pi)
    first = ((phase > 0.0) & (phase <= np.pi)) | (wt == 0.0)
    c2 = np.cos(2.0 * wt)
    theta3 = np.where(first, 32.0 - 29.0 * c2, 13.0 - 10.0 * c2)
    theta12 = np.where(first, -13.0 + 10.0 * c2, -32.0 + 29.0 * c2)
    theta9 = amplitude_deg * np.cos(wt)
    return wt, np.radians(theta3), np.radians(theta9), np.radians(theta12)


def stance_runs(stance):
    """Return ``(start, stop)`` slices of the runs of equal stance."""
    edges = np.flatnonzero(np.diff(stance)) + 1
    bounds = np.concatenate(([0], edges, [stance.size]))
    return list(zip(bounds[:-1], bounds[1:]))


def stance_ankle(points):
    """Return the world stance-ankle positions of a walk result, shape (n, 2)."""
    return np.where(points.stance[:, None] == 1, points.ankle_b, points.ankle_a)


def test_default_model_is_table_3_and_frozen():
    """Check the Table 3 lengths and that the model cannot be changed."""
    model = LegModel()
    assert (model.femur, model.tibia, model.foot) == (0.37, 0.37, 0.14)
    assert DEFAULT_MODEL == model
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.femur = 0.5


@pytest.mark.parametrize('kwargs', [
    {'femur': 0.0}, {'tibia': -0.1}, {'foot': -0.01}, {'femur': float('nan')},
    {'foot': float('inf')}])
def test_model_rejects_bad_lengths(kwargs):
    """Reject non-positive, negative or non-finite lengths."""
    with pytest.raises(ValueError):
        LegModel(**kwargs)


@pytest.mark.parametrize('amplitude, expected, precise', [
    (50.0, 0.63, 0.6250), (40.0, 0.51, 0.5058), (30.0, 0.38, 0.3828)])
def test_paper_step_lengths(amplitude, expected, precise):
    """Reproduce the step lengths of Figs 12-14 with the gait preset's double-support knees."""
    length = step_length(np.radians(amplitude))
    assert isinstance(length, float)
    assert abs(round(length, 2) - expected) < 1e-9
    assert abs(length - expected) < 0.005
    assert abs(length - precise) < 5e-5


def test_default_knees_are_table_2_double_support():
    """Check that the defaults equal explicit θ3 = 3 deg and θ12 = -3 deg."""
    amplitude = np.radians(50.0)
    explicit = step_length(amplitude, np.radians(3.0), np.radians(-3.0), LegModel())
    assert step_length(amplitude) == pytest.approx(explicit, abs=1e-15)
    # Flexing the knees shortens the step.
    assert step_length(amplitude, 0.0, 0.0) > explicit


@pytest.mark.parametrize('model', [LegModel(), LegModel(femur=0.45, tibia=0.3, foot=0.2)])
def test_straight_leg_step_length(model):
    """With straight knees the step is 2 (femur + tibia) sin(A_h / 2)."""
    amplitude = np.radians(np.array([5.0, 20.0, 30.0, 40.0, 50.0, 80.0]))
    expected = 2.0 * (model.femur + model.tibia) * np.sin(amplitude / 2.0)
    np.testing.assert_allclose(step_length(amplitude, 0.0, 0.0, model), expected, atol=1e-12)
    assert abs(step_length(np.radians(50.0), 0.0, 0.0) - 2 * 0.74 * np.sin(np.radians(25.0))) \
        < 1e-12


def test_step_length_increases_with_hip_amplitude():
    """Check that a larger hip amplitude gives a longer step."""
    amplitude = np.radians(np.linspace(1.0, 90.0, 300))
    lengths = step_length(amplitude)
    assert lengths.shape == amplitude.shape
    assert np.all(np.diff(lengths) > 0.0)


def test_step_length_symmetric_in_hip_sign():
    """With θ12 = -θ3 the step is the same whichever leg is ahead."""
    amplitude = np.radians(np.array([10.0, 30.0, 50.0]))
    np.testing.assert_allclose(step_length(-amplitude), step_length(amplitude), atol=1e-12)
    knee = np.radians(12.0)
    np.testing.assert_allclose(step_length(-amplitude, knee, -knee),
                               step_length(amplitude, knee, -knee), atol=1e-12)


def test_swapping_legs():
    """Check that (θ3, θ9, θ12) -> (-θ12, -θ9, -θ3) exchanges leg A and leg B exactly."""
    rng = np.random.default_rng(3)
    theta3, theta9, theta12 = rng.uniform(-1.5, 1.5, size=(3, 200))
    points = leg_points(theta3, theta9, theta12)
    swapped = leg_points(-theta12, -theta9, -theta3)
    for a, b in (('knee', 'knee'), ('ankle', 'ankle'), ('toe', 'toe')):
        np.testing.assert_allclose(swapped.as_dict()[a + '_a'], points.as_dict()[b + '_b'],
                                   atol=1e-12)
        np.testing.assert_allclose(swapped.as_dict()[a + '_b'], points.as_dict()[b + '_a'],
                                   atol=1e-12)


def test_hip_sign_mirrors_x():
    """Negating θ9 mirrors the knees in x; with straight knees also the ankles."""
    theta9 = np.radians(np.linspace(-60.0, 60.0, 25))
    rng = np.random.default_rng(5)
    theta3, theta12 = rng.uniform(-1.0, 1.0, size=(2, theta9.size))
    mirror = np.array([-1.0, 1.0])
    points = leg_points(theta3, theta9, theta12)
    flipped = leg_points(theta3, -theta9, theta12)
    np.testing.assert_allclose(flipped.knee_a, points.knee_a * mirror, atol=1e-12)
    np.testing.assert_allclose(flipped.knee_b, points.knee_b * mirror, atol=1e-12)
    straight = leg_points(0.0, theta9, 0.0)
    straight_flipped = leg_points(0.0, -theta9, 0.0)
    np.testing.assert_allclose(straight_flipped.ankle_a, straight.ankle_a * mirror, atol=1e-12)
    np.testing.assert_allclose(straight.ankle_b, straight.ankle_a * mirror, atol=1e-12)


def test_segment_lengths_preserved():
    """Check femur, tibia and foot lengths for random angles."""
    rng = np.random.default_rng(7)
    theta3, theta9, theta12 = rng.uniform(-np.pi, np.pi, size=(3, 1000))
    points = leg_points(theta3, theta9, theta12)
    assert points.knee_a.shape == (1000, 2)
    np.testing.assert_array_equal(points.hip, np.zeros((1000, 2)))
    for leg in ('a', 'b'):
        named = points.as_dict()
        knee, ankle, toe = (named[f'{name}_{leg}'] for name in ('knee', 'ankle', 'toe'))
        np.testing.assert_allclose(np.linalg.norm(knee - points.hip, axis=-1), 0.37)
        np.testing.assert_allclose(np.linalg.norm(ankle - knee, axis=-1), 0.37)
        np.testing.assert_allclose(np.linalg.norm(toe - ankle, axis=-1), 0.14)


def test_foot_perpendicular_to_shank_and_forward():
    """Check that the foot is at a right angle to the shank, turned forward (counter-clockwise)."""
    rng = np.random.default_rng(11)
    theta3, theta9, theta12 = rng.uniform(-np.pi, np.pi, size=(3, 500))
    points = leg_points(theta3, theta9, theta12)
    for knee, ankle, toe in ((points.knee_a, points.ankle_a, points.toe_a),
                             (points.knee_b, points.ankle_b, points.toe_b)):
        shank = ankle - knee
        foot = toe - ankle
        np.testing.assert_allclose(np.sum(shank * foot, axis=-1), 0.0, atol=1e-12)
        cross = shank[:, 0] * foot[:, 1] - shank[:, 1] * foot[:, 0]
        np.testing.assert_allclose(cross, 0.37 * 0.14)


def test_known_poses():
    """Check standing straight, scalar shapes and a pose with a horizontal shank."""
    standing = leg_points(0.0, 0.0, 0.0)
    assert standing.ankle_a.shape == (2,)
    np.testing.assert_allclose(standing.knee_a, [0.0, -0.37], atol=1e-12)
    np.testing.assert_allclose(standing.ankle_b, [0.0, -0.74], atol=1e-12)
    np.testing.assert_allclose(standing.toe_a, [0.14, -0.74], atol=1e-12)
    # θ9 = 60 deg: thigh A at -30 deg; θ3 = 60 deg flexes shank A to -90 deg (pointing back).
    # θ12 = -60 deg: shank B at 30 - 60 = -30 deg.
    pose = leg_points(np.radians(60.0), np.radians(60.0), np.radians(-60.0))
    knee_a = 0.37 * np.array([-0.5, -np.sqrt(3.0) / 2.0])
    np.testing.assert_allclose(pose.knee_a, knee_a, atol=1e-12)
    np.testing.assert_allclose(pose.ankle_a, knee_a + [-0.37, 0.0], atol=1e-12)
    np.testing.assert_allclose(pose.toe_a, knee_a + [-0.37, -0.14], atol=1e-12)
    knee_b = 0.37 * np.array([0.5, -np.sqrt(3.0) / 2.0])
    np.testing.assert_allclose(pose.ankle_b, knee_b + 0.37 * np.array([-0.5, -np.sqrt(3) / 2]),
                               atol=1e-12)
    grid = leg_points(np.zeros((3, 1)), np.zeros((1, 4)), 0.0)
    assert grid.toe_b.shape == (3, 4, 2)


@pytest.mark.parametrize('rule', ['lowest', 'hip'])
def test_walk_keeps_stance_ankle_fixed_on_ground(rule):
    """The stance ankle stays at y = 0 and does not slide while it is stance."""
    wt, theta3, theta9, theta12 = ideal_gait()
    points = walk(wt, theta3, theta9, theta12, stance=rule)
    assert points.hip.shape == (wt.size, 2)
    np.testing.assert_array_equal(points.t, wt)
    ankle = stance_ankle(points)
    np.testing.assert_allclose(ankle[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(ankle[0], [0.0, 0.0], atol=1e-12)
    runs = stance_runs(points.stance)
    assert len(runs) >= 4
    for start, stop in runs:
        assert np.ptp(ankle[start:stop, 0]) < 1e-9
    # The world points are the hip-frame points translated by the hip.
    local = leg_points(theta3, theta9, theta12)
    np.testing.assert_allclose(points.toe_a - points.hip, local.toe_a, atol=1e-12)
    np.testing.assert_allclose(points.knee_b - points.hip, local.knee_b, atol=1e-12)


def test_walk_lowest_rule():
    """Check that the default stance is the lowest ankle, so no ankle goes below the ground."""
    wt, theta3, theta9, theta12 = ideal_gait()
    points = walk(wt, theta3, theta9, theta12)
    local = leg_points(theta3, theta9, theta12)
    lowest = (local.ankle_b[:, 1] < local.ankle_a[:, 1]).astype(int)
    np.testing.assert_array_equal(points.stance, lowest)
    assert points.stance[0] == 1  # leg B ahead at wt = 0 lands with the lower ankle.
    assert min(points.ankle_a[:, 1].min(), points.ankle_b[:, 1].min()) > -1e-12
    # With the ideal Table 2 trajectories the swing ankle gets lower than the stance ankle in
    # late swing: stance switches near |θ9| = 27 deg and the hip gains only ~0.345 m per cycle
    # (0.3396 m at this sampling: the swing ankle's motion over the switching sample counts).
    switches = np.flatnonzero(np.diff(points.stance)) + 1
    assert switches.size == 4
    np.testing.assert_allclose(np.abs(np.degrees(theta9[switches])), 26.92, atol=0.2)
    x = points.hip[:, 0]
    per_cycle = np.array([x[1000] - x[0], x[2000] - x[1000]])
    np.testing.assert_allclose(per_cycle, 0.345, atol=0.01)


@pytest.mark.parametrize('amplitude', [50.0, 40.0, 30.0])
def test_walk_hip_rule_advances_two_steps_per_cycle(amplitude):
    """Check that with stance switching at the hip extrema the hip gains two steps per cycle."""
    wt, theta3, theta9, theta12 = ideal_gait(amplitude)
    points = walk(wt, theta3, theta9, theta12, stance='hip')
    step = step_length(np.radians(amplitude))
    # Stance switches just after each extremum of θ9 (samples 500, 1000, 1500).
    np.testing.assert_array_equal(np.flatnonzero(np.diff(points.stance)) + 1, [501, 1001, 1501])
    assert points.stance[0] == 1
    x = points.hip[:, 0]
    half_cycles = x[::500]
    assert np.all(np.diff(half_cycles) > 0.9 * step)
    if amplitude >= 40.0:
        # Monotonic; at 30 deg the extending stance knee pulls the hip back near the extrema.
        assert np.all(np.diff(x) >= -1e-12)
    per_cycle = np.array([x[1000] - x[0], x[2000] - x[1000]])
    np.testing.assert_allclose(per_cycle, 2.0 * step, atol=1e-3)
    np.testing.assert_allclose(x[-1] - x[0], 4.0 * step, atol=2e-3)
    # Successive footprints are one step apart.
    ankle = stance_ankle(points)
    footprints = [ankle[start, 0] for start, _ in stance_runs(points.stance)]
    np.testing.assert_allclose(np.diff(footprints), step, atol=1e-3)


def test_walk_explicit_stance_and_validation():
    """Check an explicit stance array and the argument checks."""
    wt, theta3, theta9, theta12 = ideal_gait(cycles=1)
    by_rule = walk(wt, theta3, theta9, theta12, stance='hip')
    explicit = walk(wt, theta3, theta9, theta12, stance=by_rule.stance.tolist())
    np.testing.assert_allclose(explicit.hip, by_rule.hip, atol=1e-15)
    with pytest.raises(ValueError):
        walk(wt, theta3, theta9, theta12, stance='fastest')
    with pytest.raises(ValueError):
        walk(wt, theta3, theta9, theta12, stance=np.full(wt.size, 2))
    with pytest.raises(ValueError):
        walk(wt, theta3, theta9, theta12, stance=np.zeros(wt.size - 1))
    with pytest.raises(ValueError):
        walk(np.zeros((2, 3)), 0.0, 0.0, 0.0)
    single = walk([0.0], [0.1], [0.3], [-0.1])
    assert single.stance.tolist() == [1]
    np.testing.assert_allclose(single.ankle_b, [[0.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize('amplitude', [50.0, 40.0, 30.0])
def test_measured_step_lengths_of_ideal_gait(amplitude):
    """Measure one step per hip extremum, equal to the double-support step length."""
    wt, theta3, theta9, theta12 = ideal_gait(amplitude, cycles=3)
    lengths = measured_step_lengths(theta3, theta9, theta12)
    assert lengths.shape == (5,)
    np.testing.assert_allclose(lengths, step_length(np.radians(amplitude)), atol=1e-6)
    if amplitude == 50.0:
        np.testing.assert_allclose(lengths, 0.625, atol=5e-4)


def test_no_turning_point_no_step():
    """A monotonic hip angle has no double support: no step length."""
    assert measured_step_lengths([0.0, 0.1], [0.0, 0.2], [0.0, 0.0]).shape == (0,)
