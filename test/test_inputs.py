"""Unit and property tests of the node's pure input checks (cpg_gait.robot.inputs)."""

import math

from cpg_gait.robot.inputs import check_parameter
from cpg_gait.robot.inputs import check_perturbation_size
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import JOINT_COUNT
from cpg_gait.robot.inputs import MAX_NAME_LENGTH
from cpg_gait.robot.inputs import MAX_PERTURBATION_BYTES
from cpg_gait.robot.inputs import MAX_STRING_LENGTH
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.inputs import parse_perturbation
from cpg_gait.robot.inputs import QUOTE_LENGTH
from cpg_gait.robot.inputs import quoted
from cpg_gait.robot.inputs import SPECS
from hypothesis import example
from hypothesis import given
from hypothesis import settings
from hypothesis import strategies as st
import pytest

JOINTS = ['knee_a', 'hip', 'knee_b']
MAX_POSITION = 0.35
MAX_VELOCITY = 2.0


def parse(names, positions=(), velocities=()):
    return parse_perturbation(names, positions, velocities, JOINTS, MAX_POSITION,
                              MAX_VELOCITY)


# -- parameters ------------------------------------------------------------------------------

def test_every_default_passes_its_own_check():
    assert [spec.name for spec in PARAMETERS] == [
        'omega', 'hip_amplitude', 'publish_rate', 'joint_names', 'network_file',
        'integration_step', 'transition_time', 'perturbation_enabled',
        'max_perturbation_position', 'max_perturbation_velocity', 'robot_file',
        'forward_commands_topic', 'trajectory_topic', 'trajectory_points',
        'trajectory_horizon', 'trajectory_rate', 'start_walking',
        'cmd_vel_enabled', 'cmd_vel_timeout', 'walk_ratio', 'placement_speed_max',
        'phase_reset_gain', 'max_phase_reset', 'phase_reset_spread', 'feedback_entrainment',
        'feedback_hold', 'feedback_gravity', 'feedback_placement_offset',
        'feedback_placement_speed',
        'feedback_speed_integral', 'feedback_liftoff_blend',
        'feedback_placement_fade', 'feedback_earliest_touchdown', 'feedback_timeout']
    for spec in PARAMETERS:
        check_parameter(spec.name, spec.default)


def test_defaults_and_ranges_are_the_documented_ones():
    omega, amplitude, rate = SPECS['omega'], SPECS['hip_amplitude'], SPECS['publish_rate']
    assert (omega.default, omega.low, omega.high, omega.unit) == (1.0, 0.5, 20.0, 'rad/s')
    assert (amplitude.default, amplitude.low, amplitude.high) == (
        0.8727, math.radians(7.0), math.radians(80.0))
    assert math.isclose(amplitude.default, math.radians(50.0), abs_tol=1e-4)
    assert (rate.default, rate.low, rate.high, rate.unit) == (100.0, 1.0, 2000.0, 'Hz')
    assert SPECS['joint_names'].default == JOINTS
    assert SPECS['network_file'].read_only and SPECS['integration_step'].read_only
    assert (SPECS['integration_step'].low, SPECS['integration_step'].high) == (1e-4, 1e-2)
    assert (SPECS['transition_time'].low, SPECS['transition_time'].high) == (0.0, 10.0)
    assert SPECS['max_perturbation_position'].default == 0.35
    assert SPECS['max_perturbation_velocity'].default == 2.0
    assert SPECS['start_walking'].default and SPECS['start_walking'].read_only
    assert not SPECS['cmd_vel_enabled'].default and SPECS['cmd_vel_timeout'].default == 0.5
    assert (SPECS['phase_reset_gain'].default, SPECS['phase_reset_gain'].low,
            SPECS['phase_reset_gain'].high) == (0.0, 0.0, 1.0)
    assert SPECS['max_phase_reset'].default == 1.0
    spread = SPECS['phase_reset_spread']
    assert (spread.default, spread.low, spread.high) == (1.0, 0.05, 1.0)
    for spec in PARAMETERS:
        assert spec.description, spec.name
        if spec.kind == 'double':
            assert spec.unit and spec.low <= spec.default <= spec.high, spec.name


def test_the_feedback_terms_are_off_by_default_and_name_the_gains():
    from dataclasses import fields
    from cpg_gait.robot.feedback import FeedbackGains
    from cpg_gait.robot.inputs import FEEDBACK_PARAMETERS
    # every field of the gains is a parameter (the node builds them from these alone)
    assert set(FEEDBACK_PARAMETERS.values()) == {f.name for f in fields(FeedbackGains)}
    gains = FeedbackGains(**{field: SPECS[name].default
                             for name, field in FEEDBACK_PARAMETERS.items()})
    assert gains == FeedbackGains() and not gains.active
    for name in FEEDBACK_PARAMETERS:
        spec = SPECS[name]
        assert spec.kind == 'double' and not spec.read_only and spec.low < spec.high, name
    assert SPECS['feedback_timeout'].positive


@pytest.mark.parametrize('value, words', [
    (math.nan, 'NaN'),
    (math.inf, r'\+inf'),
    (-math.inf, '-inf'),
    (0.0, 'zero'),
    (-2.0, 'negative'),
    (25.0, 'out of range'),
    (0.05, 'out of range'),
    (2, 'floating-point'),
    (True, 'floating-point'),
    ('2.0', 'floating-point'),
    (None, 'floating-point'),
    ([2.0], 'floating-point'),
])
def test_omega_refusals_say_why(value, words):
    with pytest.raises(InputError, match=words):
        check_parameter('omega', value)


@pytest.mark.parametrize('name', [s.name for s in PARAMETERS if s.kind == 'double'])
def test_every_double_refuses_non_finite_and_out_of_range(name):
    spec = SPECS[name]
    check_parameter(name, spec.low)
    check_parameter(name, spec.high)
    below = spec.low - 1.0 if spec.low < 0.0 else -1.0
    for value in (math.nan, math.inf, -math.inf, spec.high * 1.01 + 1e-9, below, 1e308):
        with pytest.raises(InputError) as err:
            check_parameter(name, value)
        assert name in str(err.value)


def test_zero_is_allowed_where_the_range_starts_at_zero():
    check_parameter('transition_time', 0.0)
    check_parameter('max_perturbation_position', 0.0)
    with pytest.raises(InputError, match='zero'):
        check_parameter('publish_rate', 0.0)


@pytest.mark.parametrize('value, words', [
    (['a', 'b'], 'exactly 3'),
    (['a', 'b', 'c', 'd'], 'exactly 3'),
    ([], 'exactly 3'),
    (['a', 'a', 'b'], 'unique'),
    (['a', '', 'b'], 'empty'),
    (['a', '  ', 'b'], 'empty'),
    (['a', 1, 'b'], 'strings'),
    ('abc', 'array'),
    (None, 'no value'),
])
def test_joint_names_refusals(value, words):
    with pytest.raises(InputError, match=words):
        check_parameter('joint_names', value)


@pytest.mark.parametrize('bad, words', [
    ('x' * (MAX_NAME_LENGTH + 1), 'at most 128 characters'),
    ('x' * 1_000_000, 'at most 128 characters'),
    ('\u200b', 'printable.*U\\+200B'),
    ('hip\u200b', 'printable.*U\\+200B'),
    ('\u2060', 'printable.*U\\+2060'),
    ('hip\n', 'printable.*U\\+000A'),
    ('a\tb', 'printable.*U\\+0009'),
    ('\x00', 'printable'),
    ('\u00a0', 'empty'),
])
def test_joint_names_are_bounded_and_printable(bad, words):
    with pytest.raises(InputError, match=words) as refused:
        check_parameter('joint_names', ['knee_a', bad, 'knee_b'])
    # The reason is logged and returned: it quotes the value, never a megabyte of it.
    assert len(str(refused.value)) < 4 * QUOTE_LENGTH


def test_joint_names_at_the_bounds_are_accepted():
    check_parameter('joint_names', ['x' * MAX_NAME_LENGTH, 'hüfte', 'knie b'])


def test_quoted_values_are_cut_with_their_length():
    assert quoted('abc') == "'abc'"
    text = quoted('y' * 1_000_000)
    assert text.startswith("'yyy") and text.endswith('... (1000000 characters)')
    assert len(text) < 2 * QUOTE_LENGTH
    assert len(quoted(['z' * 1000] * 3)) < 2 * QUOTE_LENGTH


def test_string_parameters_are_bounded():
    check_parameter('network_file', '/' + 'd' * (MAX_STRING_LENGTH - 1))
    for bad in ('/' + 'd' * MAX_STRING_LENGTH, '/tmp/a\0b'):
        with pytest.raises(InputError, match='at most 4096 characters without NUL') as refused:
            check_parameter('network_file', bad)
        assert len(str(refused.value)) < 4 * QUOTE_LENGTH


def test_perturbation_size_limit():
    check_perturbation_size(0)
    check_perturbation_size(MAX_PERTURBATION_BYTES)
    for size in (MAX_PERTURBATION_BYTES + 1, 800_044):
        with pytest.raises(InputError, match=f'{size} bytes, more than the 4096'):
            check_perturbation_size(size)


def test_robot_output_parameters():
    for name in ('robot_file', 'forward_commands_topic', 'trajectory_topic',
                 'trajectory_points', 'trajectory_horizon', 'trajectory_rate'):
        assert SPECS[name].read_only, name
    assert SPECS['robot_file'].default == ''
    assert (SPECS['trajectory_horizon'].default, SPECS['trajectory_rate'].default) == (0.1, 50.0)
    points = SPECS['trajectory_points']
    assert (points.kind, points.default, points.low, points.high) == ('integer', 10, 2, 1000)
    check_parameter('trajectory_points', 2)
    check_parameter('trajectory_points', 1000)


@pytest.mark.parametrize('value, words', [
    (1, 'out of range'),
    (1001, 'out of range'),
    (-5, 'out of range'),
    (10.0, 'must be an integer, got the float'),
    (True, 'must be an integer, got the bool'),
    ('10', 'must be an integer'),
    (None, 'must be an integer'),
])
def test_integer_refusals(value, words):
    with pytest.raises(InputError, match=words) as err:
        check_parameter('trajectory_points', value)
    assert 'trajectory_points' in str(err.value)


def test_other_kinds_and_unknown_names():
    check_parameter('joint_names', ('x', 'y', 'z'))
    check_parameter('perturbation_enabled', False)
    check_parameter('network_file', '/tmp/net.yaml')
    with pytest.raises(InputError, match='boolean'):
        check_parameter('perturbation_enabled', 1)
    with pytest.raises(InputError, match='string'):
        check_parameter('network_file', 3.0)
    with pytest.raises(InputError, match='unknown parameter'):
        check_parameter('use_sim_time', True)


# -- perturbations ---------------------------------------------------------------------------

def test_valid_perturbations():
    assert parse([]) == []
    assert parse(['knee_b'], [], [0.35]) == [(2, 0.0, 0.35)]
    assert parse(['hip', 'knee_a'], [0.1, -0.2], []) == [(1, 0.1, 0.0), (0, -0.2, 0.0)]
    assert parse(JOINTS, [0.35, -0.35, 0.0], [2.0, -2.0, 5e-324]) == [
        (0, 0.35, 2.0), (1, -0.35, -2.0), (2, 0.0, 5e-324)]
    kicks = parse_perturbation(['b'], [0.5], [], ['a', 'b', 'c'], 1.0, 0.0)
    assert kicks == [(1, 0.5, 0.0)]


@pytest.mark.parametrize('names, positions, velocities, words', [
    (['knee_b'], [math.nan], [], 'NaN'),
    (['knee_b'], [], [math.inf], r'\+inf'),
    (['knee_b'], [], [-math.inf], '-inf'),
    (['knee_b'], [0.1, 0.2], [], '2 values for 1 names'),
    (['knee_a', 'knee_b'], [], [0.1], '1 values for 2 names'),
    ([], [0.1], [], '1 values for 0 names'),
    (['ankle'], [], [0.1], 'unknown joint'),
    (['knee_a', 'knee_a'], [], [0.1, 0.1], 'twice'),
    (['knee_a', 'hip', 'knee_b', 'x'], [], [], '4 names for 3 joints'),
    (['knee_b'], [0.36], [], 'beyond the limit'),
    (['knee_b'], [], [-2.5], 'beyond the limit'),
    (['knee_b'], [], [1e308], 'beyond the limit'),
    (['knee_b'], ['0.1'], [], 'numbers'),
    ([3], [], [], 'strings'),
])
def test_refused_perturbations(names, positions, velocities, words):
    with pytest.raises(InputError, match=words):
        parse(names, positions, velocities)


def test_refused_whole_not_clamped():
    # One bad value refuses the whole message, including the good kicks.
    with pytest.raises(InputError, match='not clamped'):
        parse(['knee_a', 'knee_b'], [], [0.1, 2.01])


def test_non_array_fields():
    with pytest.raises(InputError, match='array'):
        parse(None)
    with pytest.raises(InputError, match='array'):
        parse(['knee_b'], 0.1)
    with pytest.raises(InputError, match='too large'):
        parse(['knee_b'], [10 ** 400])


FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 5e-324, -5e-324, 1e308, -1e308, 0.0,
                     -0.0, MAX_POSITION, -MAX_POSITION, MAX_VELOCITY, -MAX_VELOCITY,
                     math.nextafter(MAX_POSITION, 1.0), math.nextafter(MAX_VELOCITY, 9.0)]))
NAMES = st.lists(st.one_of(st.sampled_from(JOINTS), st.text(max_size=6)), max_size=5)


@settings(max_examples=400, deadline=None)
@given(names=NAMES, positions=st.lists(FLOATS, max_size=5),
       velocities=st.lists(FLOATS, max_size=5),
       max_position=st.floats(0.0, 1.0), max_velocity=st.floats(0.0, 10.0))
@example(names=['knee_b'], positions=[], velocities=[0.35], max_position=0.35,
         max_velocity=2.0)
@example(names=['hip'], positions=[math.nan], velocities=[], max_position=0.35,
         max_velocity=2.0)
def test_any_message_gives_valid_kicks_or_an_input_error(names, positions, velocities,
                                                         max_position, max_velocity):
    try:
        kicks = parse_perturbation(names, positions, velocities, JOINTS, max_position,
                                   max_velocity)
    except InputError as err:
        assert str(err)
        return
    assert len(kicks) == len(names) <= JOINT_COUNT
    assert len(set(names)) == len(names)
    assert [JOINTS[i] for i, _, _ in kicks] == names
    for (_, delta_theta, delta_theta_dot), p, v in zip(
            kicks, positions or [0.0] * len(names), velocities or [0.0] * len(names)):
        assert isinstance(delta_theta, float) and isinstance(delta_theta_dot, float)
        assert math.isfinite(delta_theta) and math.isfinite(delta_theta_dot)
        assert abs(delta_theta) <= max_position and abs(delta_theta_dot) <= max_velocity
        assert (delta_theta, delta_theta_dot) == (p, v)  # passed on unchanged, never clamped


@settings(max_examples=300, deadline=None)
@given(value=st.one_of(FLOATS, st.integers(), st.booleans(), st.text(max_size=4),
                       st.none()),
       name=st.sampled_from([s.name for s in PARAMETERS if s.kind == 'double']))
def test_any_double_parameter_is_finite_in_range_or_refused(name, value):
    spec = SPECS[name]
    try:
        check_parameter(name, value)
    except InputError as err:
        assert name in str(err)
        return
    assert isinstance(value, float) and math.isfinite(value)
    assert spec.low <= value <= spec.high
