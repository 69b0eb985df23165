"""The robot map: the walker's joints from the oscillators, limits, the loader's refusals."""

import math

from cpg_gait.core.kinematics import step_length
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.robot_map import available_robot_maps
from cpg_gait.robot.robot_map import LimitError
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.robot.robot_map import MAX_FILE_BYTES
from cpg_gait.robot.robot_map import robot_map_from_dict
import numpy as np
import pytest
import yaml

NET = load_network()
WALKER = load_robot_map('walker_boom')
NAMES = ('right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle')
LEAN = math.radians(10.0)
ANKLE = math.radians(45.0)


def random_states(count=500, seed=1):
    """Return (theta, dtheta) [rad, rad/s] spread over and beyond the gait's range."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-1.2, 1.2, (count, 3))
    dtheta = rng.uniform(-3.0, 3.0, (count, 3))
    return theta, dtheta


def walker_dict():
    with open(WALKER.name) as stream:
        return yaml.safe_load(stream)


# -- the walker map --------------------------------------------------------------------------

def test_walker_names_order_limits_and_legs():
    assert WALKER.joint_names == NAMES
    assert 'walker' in available_robot_maps()
    assert load_robot_map(WALKER.name).joint_names == NAMES  # a path works too
    np.testing.assert_allclose(np.degrees(WALKER.lower), [-20, -150, -45] * 2)
    np.testing.assert_allclose(np.degrees(WALKER.upper), [100, 0, 45] * 2)
    np.testing.assert_allclose(WALKER.velocity_limit, math.radians(573.0))
    assert (WALKER.leg_model.femur, WALKER.leg_model.tibia) == (0.45, 0.50)
    # the walker's step length at A_h = 50 deg: its legs, the paper's double-support knees
    assert step_length(math.radians(50.0), model=WALKER.leg_model) == pytest.approx(
        0.80, abs=0.01)
    assert WALKER.touchdown_lag == pytest.approx(math.radians(19.0))
    assert robot_map_from_dict(bad(lambda d: d.pop('touchdown_lag'))).touchdown_lag == 0.0


def test_walker_map_equations():
    theta, dtheta = random_states()
    theta3, theta9, theta12 = theta.T
    dtheta3, dtheta9, dtheta12 = dtheta.T
    position, velocity = WALKER.evaluate(theta, dtheta)
    single = WALKER.evaluate(theta[0], dtheta[0])  # one sample: the same numbers
    assert single[0].shape == (6,)
    np.testing.assert_array_equal(single[0], position[0])
    np.testing.assert_array_equal(single[1], velocity[0])
    expected = {
        'right_hip': (theta9 / 2 + LEAN, dtheta9 / 2),
        'right_knee': (theta12, dtheta12),
        'left_hip': (-theta9 / 2 + LEAN, -dtheta9 / 2),
        'left_knee': (-theta3, -dtheta3),
    }
    for name, (p, v) in expected.items():
        j = NAMES.index(name)
        np.testing.assert_allclose(position[:, j], p, atol=1e-15)
        np.testing.assert_allclose(velocity[:, j], v, atol=1e-15)
    for side in ('right', 'left'):
        hip, knee, ankle = (NAMES.index(f'{side}_{part}') for part in ('hip', 'knee', 'ankle'))
        level = -(position[:, hip] + position[:, knee])
        free = np.abs(level) < ANKLE
        assert 0.1 < free.mean() < 0.9  # both cases occur
        np.testing.assert_allclose(position[free, ankle], level[free], atol=1e-15)
        np.testing.assert_allclose(velocity[free, ankle],
                                   -(velocity[free, hip] + velocity[free, knee]), atol=1e-15)
        # clipped by design: at the limit, at rest
        np.testing.assert_allclose(position[~free, ankle], np.sign(level[~free]) * ANKLE)
        assert np.all(velocity[~free, ankle] == 0.0)


def test_map_velocities_are_the_derivative_of_the_positions():
    gen = PatternGenerator(NET, omega=2.0)
    t = np.arange(1, 2001) * 1e-3
    states = []
    for now in t:
        gen.advance_to(now)
        states.append(np.concatenate(gen.state_in('rad')))
    states = np.array(states)
    position, velocity = WALKER.evaluate(states[:, :3], states[:, 3:])
    derivative = np.gradient(position, t, axis=0)
    inside = np.all(np.abs(position[:, [2, 5]]) < ANKLE - 0.01, axis=1)
    inside[1:] &= inside[:-1]
    inside[:-1] &= inside[1:]
    assert inside.sum() > 200
    # 1e-3: the knees' acceleration jumps at the half switch (Table 2), 2 rad/s² over 1 ms
    np.testing.assert_allclose(derivative[inside][1:-1], velocity[inside][1:-1], atol=1e-3)


def test_map_saturates_what_the_limits_forbid_and_says_so():
    theta, dtheta = random_states(2000, seed=7)
    dtheta = dtheta * 6.0  # some beyond 10 rad/s
    seen = set()
    for th, dth in zip(theta, dtheta):
        position, velocity, saturated = WALKER.map_checked(th, dth)
        raw, raw_velocity = WALKER.evaluate(th, dth)
        assert np.all(position >= WALKER.lower) and np.all(position <= WALKER.upper)
        assert np.all(np.abs(velocity) <= WALKER.velocity_limit)
        assert np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))
        beyond = {NAMES[j] for j in (0, 1, 3, 4)
                  if not WALKER.lower[j] <= raw[j] <= WALKER.upper[j]
                  or abs(raw_velocity[j]) > WALKER.velocity_limit[j]}
        assert beyond <= set(saturated)
        if not saturated:
            np.testing.assert_array_equal(position, raw)
            np.testing.assert_array_equal(velocity, raw_velocity)
        seen.update(saturated)
        # the feet follow the saturated thighs and knees
        for hip, knee, ankle in ((0, 1, 2), (3, 4, 5)):
            level = -(position[hip] + position[knee])
            assert position[ankle] == pytest.approx(np.clip(level, -ANKLE, ANKLE), abs=1e-15)
        mapped = WALKER.map(th, dth)
        np.testing.assert_array_equal(mapped[0], position)
        np.testing.assert_array_equal(mapped[1], velocity)
    assert set(NAMES) <= seen


def test_the_default_gait_is_within_the_walker_limits():
    gen = PatternGenerator(NET)
    theta, dtheta = gen.target_cycle(unit='rad')
    assert WALKER.first_violation(theta, dtheta) is None
    WALKER.check_gait(gen)
    position, velocity = WALKER.evaluate(theta, dtheta)
    # the rear hip at A_h = 50 deg: -25 deg + the lean
    assert np.degrees(position[:, 0].min()) == pytest.approx(-15.0, abs=1e-6)
    assert np.degrees(position[:, 0].max()) == pytest.approx(35.0, abs=1e-6)


@pytest.mark.parametrize('omega, hip_amplitude_deg, joint, kind', [
    (1.0, 70.0, 'right_hip', 'lower'),     # rear hip at -35 + 10 = -25 deg
    (1.0, 59.5, 'right_hip', 'lower'),     # -19.75 deg: within the 0.5 deg margin
    (8.0, 50.0, 'right_ankle', 'velocity'),
])
def test_gaits_beyond_the_limits_are_refused_naming_the_joint(
        omega, hip_amplitude_deg, joint, kind):
    gen = PatternGenerator(NET)
    amplitude = math.radians(hip_amplitude_deg)
    theta, dtheta = gen.target_cycle(omega, amplitude, unit='rad')
    with pytest.raises(LimitError, match=joint) as refused:
        WALKER.check_gait(gen, omega, amplitude)
    assert 'walker_boom.yaml' in str(refused.value)
    violation = WALKER.first_violation(theta, dtheta, math.radians(0.5), 0.02)
    assert (violation.joint, violation.kind) == (joint, kind)
    assert (gen.target.omega, gen.target.hip_amplitude) == (NET.omega, NET.hip_amplitude)


def test_gaits_inside_the_limits_pass():
    gen = PatternGenerator(NET)
    for omega, amplitude_deg in ((0.1, 10.0), (1.0, 58.9), (6.0, 50.0), (7.0, 30.0)):
        WALKER.check_gait(gen, omega, math.radians(amplitude_deg))


def test_the_real_limit_cycle_stays_within_the_margins():
    """The margins cover the harmonics of the real cycle at the edge of the accepted gaits."""
    for omega, amplitude_deg in ((0.5, 58.9), (1.0, 58.9), (6.8, 50.0)):
        gen = PatternGenerator(NET, omega=omega, hip_amplitude=amplitude_deg)
        WALKER.check_gait(gen)
        period = 2 * math.pi / omega
        t = np.linspace(0.0, 2.0 * period, 4000)[1:]
        worst = []
        for now in t:
            gen.advance_to(now)
            position, velocity, saturated = WALKER.map_checked(*gen.state_in('rad'))
            worst.append(saturated)
        assert not any(worst), (omega, amplitude_deg)


# -- the file and its refusals ---------------------------------------------------------------

def test_a_fixed_joint_and_the_axes_of_a_foot():
    data = {'unit': 'rad', 'leg': {'thigh': 0.4, 'shank': 0.4},
            'joints': [
                {'name': 'hip', 'oscillators': {'theta9': 1.0}, 'limits': [-1, 1],
                 'velocity_limit': 5},
                {'name': 'knee', 'oscillators': {'theta3': 1.0}, 'offset': 0.1,
                 'limits': [-2, 2], 'velocity_limit': 5},
                {'name': 'ankle', 'foot': {'thigh': 'hip', 'knee': 'knee', 'angle': 0.2,
                                           'axes': [1, -1, -1]},
                 'limits': [-1, 1], 'velocity_limit': 5},
                {'name': 'wrist', 'fixed': 0.3, 'limits': [-1, 1], 'velocity_limit': 1}]}
    robot = robot_map_from_dict(data)
    assert robot.kind == ('oscillators', 'oscillators', 'foot', 'fixed')
    assert robot.leg_model.foot == 0.0
    position, velocity = robot.map([0.3, 0.2, -0.5], [0.1, 0.4, 0.2])
    assert position[0] == pytest.approx(0.2) and velocity[0] == pytest.approx(0.4)
    assert position[1] == pytest.approx(0.4) and velocity[1] == pytest.approx(0.1)
    # the foot's pitch s_t hip + s_k knee + s_a ankle = hip - knee - ankle is held at 0.2
    assert position[2] == pytest.approx(-0.4)
    assert position[0] - position[1] - position[2] == pytest.approx(0.2)
    assert velocity[0] - velocity[1] - velocity[2] == pytest.approx(0.0)
    assert (position[3], velocity[3]) == (0.3, 0.0)


def bad(change):
    data = walker_dict()
    change(data)
    return data


def joint(k, **values):
    def change(data):
        data['joints'][k].update(values)
    return change


def drop(k, key):
    def change(data):
        del data['joints'][k][key]
    return change


BAD = [
    (lambda d: d.update(unit='grad'), 'unknown angle unit'),
    (lambda d: d.pop('unit'), "needs 'unit'"),
    (lambda d: d.pop('leg'), "'leg'"),
    (lambda d: d['leg'].update(thigh=-0.45), 'leg.thigh must be within'),
    # issue 22 item 10: 1e300 overflowed SpeedPolicy, 1e-320 gave 'the step length does not
    # grow', each a traceback at the node's start-up
    (lambda d: d['leg'].update(thigh=1e300), 'leg.thigh must be within'),
    (lambda d: d['leg'].update(thigh=1e-320), 'leg.thigh must be within'),
    (lambda d: d['leg'].update(shank=0.0), 'leg.shank must be within'),
    (lambda d: d['leg'].update(foot=1e300), 'leg.foot must be within'),
    (lambda d: d['leg'].update(shank=float('nan')), 'leg.shank must be finite'),
    (lambda d: d['leg'].update(knee=0.1), 'unknown key'),
    (lambda d: d.update(joints=[]), "non-empty list 'joints'"),
    (lambda d: d.update(extra=1), 'unknown key'),
    (joint(0, oscillators={'theta4': 0.5}), "unknown oscillator 'theta4'"),
    (joint(0, oscillators={'theta9': float('inf')}), 'coefficient of theta9 must be finite'),
    (joint(0, oscillators={'theta9': 'half'}), 'must be a number'),
    (joint(0, oscillators={'theta9': True}), 'must be a number'),
    (joint(0, offset=float('nan')), "'right_hip' offset must be finite"),
    (joint(0, limits=[100.0, -20.0]), 'lower < upper'),
    (joint(0, limits=[-20.0]), 'limits must be a list'),
    (joint(0, velocity_limit=0.0), 'velocity_limit must be > 0'),
    (joint(0, velocity_limit=float('-inf')), 'velocity_limit must be finite'),
    (drop(0, 'limits'), 'needs limits'),
    (joint(1, name='right_hip'), "'right_hip' is named twice"),
    (joint(1, name=''), 'non-empty string name'),
    (joint(1, fixed=0.0), 'exactly one of'),
    (drop(1, 'oscillators'), 'exactly one of'),
    (joint(2, foot={'thigh': 'right_hip', 'knee': 'elbow'}), "knee 'elbow' is not a joint"),
    (joint(2, foot={'thigh': 'left_ankle', 'knee': 'right_knee'}), 'not another foot'),
    (joint(2, foot={'thigh': 'right_hip', 'knee': 'right_knee', 'axes': [1, 2, 1]}), 'axes'),
    (joint(2, foot={'thigh': 'right_hip'}), 'foot must be a mapping'),
    (joint(2, offset=1.0), 'offset belongs to an oscillators joint'),
    (lambda d: d['joints'].append({'name': 'w', 'fixed': 50.0, 'limits': [-1, 1],
                                   'velocity_limit': 1}), 'fixed angle 50.0 is outside'),
    (joint(0, colour='red'), 'unknown key'),
    (lambda d: d.update(touchdown_lag=float('nan')), 'touchdown_lag must be finite'),
    (lambda d: d.update(touchdown_lag='late'), 'touchdown_lag must be a number'),
    (lambda d: d.update(touchdown_lag=120.0), 'within a quarter hip cycle'),
    (lambda d: d.update(parameters=[1.0]), 'parameters must map'),
    (lambda d: d.update(parameters={'omega': float('nan')}), 'omega must be a finite'),
    (lambda d: d.update(parameters={'omega': 50.0}), 'out of range'),
    (lambda d: d.update(parameters={'feedback_gravity': 2.0}), 'feedback_gravity'),
    (lambda d: d.update(parameters={'robot_file': 'other'}), "'robot_file' is not"),
    (lambda d: d.update(parameters={'colour': 1.0}), "'colour' is not a cpg_node"),
    (lambda d: d.update(parameters={'start_walking': 'yes'}), 'must be a boolean'),
]


@pytest.mark.parametrize('change, words', BAD)
def test_bad_maps_are_refused_naming_the_value(change, words):
    with pytest.raises(ConfigError, match=words.replace('(', r'\(')):
        robot_map_from_dict(bad(change))


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match=r"no robot map 'android' .*available: \[.*walker"):
        load_robot_map('android')
    with pytest.raises(ConfigError, match='cannot read robot map'):
        load_robot_map(str(tmp_path / 'missing.yaml'))
    broken = tmp_path / 'broken.yaml'
    broken.write_text('joints: [\n')
    with pytest.raises(ConfigError, match='not valid YAML at line'):
        load_robot_map(str(broken))
    large = tmp_path / 'large.yaml'
    large.write_text('#' * (MAX_FILE_BYTES + 1))
    with pytest.raises(ConfigError, match='larger than'):
        load_robot_map(str(large))
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'\xff\xfe\x00')
    with pytest.raises(ConfigError, match='not UTF-8'):
        load_robot_map(str(binary))
    nan = tmp_path / 'nan.yaml'
    nan.write_text(open(WALKER.name).read().replace('offset: 10.0', 'offset: .nan', 1))
    with pytest.raises(ConfigError, match=r"nan.yaml.*'right_hip' offset must be finite"):
        load_robot_map(str(nan))
    for name in ('', None, 3):
        with pytest.raises(ConfigError, match='a name or a path'):
            load_robot_map(name)


def test_oscillator_names_come_from_the_network():
    with pytest.raises(ConfigError, match="unknown oscillator 'theta9'"):
        load_robot_map('walker', oscillators=('a', 'b', 'c'))


# -- the signs, on the model itself ------------------------------------------------------------

def walker_model():
    """Return mujoco and dm_control's walker model (the test skips without them)."""
    mujoco = pytest.importorskip('mujoco')
    import importlib.util
    from pathlib import Path
    spec = importlib.util.find_spec('dm_control')  # its files only: no rendering set-up
    if spec is None:
        pytest.skip('dm_control is not installed')
    path = Path(spec.origin).parent / 'suite' / 'walker.xml'
    return mujoco, mujoco.MjModel.from_xml_path(str(path))


def pose(mujoco, model, theta):
    """Set the walker's joints from the map at ``theta`` (rad); return its data."""
    data = mujoco.MjData(model)
    position, _ = WALKER.map(np.asarray(theta, float), np.zeros(3))
    for name, value in zip(WALKER.joint_names, position):
        data.joint(name).qpos[0] = value
    mujoco.mj_kinematics(model, data)
    return data, position


def test_signs_on_the_mujoco_walker():
    mujoco, model = walker_model()
    # hip at +40 deg (leg B, the right leg, ahead), knees flexed as in mid-gait
    theta = np.radians([30.0, 40.0, -20.0])  # ankles at -10 and +40 deg: both in use
    data, position = pose(mujoco, model, theta)
    right_foot = data.body('right_foot').xpos
    left_foot = data.body('left_foot').xpos
    assert right_foot[0] > left_foot[0] + 0.2  # θ9 > 0 puts the right (B) leg ahead
    # knee flexion: the shank folds backwards, the ankle lies behind the straight-leg line
    straight, _ = pose(mujoco, model, np.radians([0.0, 40.0, 0.0]))
    for side in ('right', 'left'):
        assert data.body(f'{side}_foot').xpos[0] < straight.body(f'{side}_foot').xpos[0] - 0.1
    # level feet: the foot frames keep the torso's orientation (ankles not clipped here)
    assert np.all(np.abs(position[[2, 5]]) < ANKLE)
    torso = data.body('torso').xmat.reshape(3, 3)
    for side in ('right', 'left'):
        foot = data.body(f'{side}_foot').xmat.reshape(3, 3)
        np.testing.assert_allclose(foot, torso, atol=1e-9)


def network_standing_at(hip_stand):
    from cpg_gait.core.network import default_network_path, network_from_dict
    data = yaml.safe_load(default_network_path().read_text())
    for osc, value in zip(data['oscillators'], (3.0, hip_stand, -3.0)):
        osc['stand'] = value
    return network_from_dict(data)


def test_a_standing_posture_beyond_the_limits_is_refused_naming_the_joint():
    # issue 22 item 11: a hip stand of 80 deg puts left_hip at -30 deg against -20 deg; it
    # was accepted and published saturated, with a WARN every second calling it a transient
    gen = PatternGenerator(network_standing_at(80.0))
    with pytest.raises(LimitError, match=r'standing posture: left_hip would reach -30\.00 deg'):
        WALKER.check_gait(gen)
    WALKER.check_gait(PatternGenerator(network_standing_at(20.0)))  # within: accepted
    with pytest.raises(LimitError, match='right_hip'):
        WALKER.check_posture(np.radians([3.0, 250.0, -3.0]))


# -- the map's parameters: the node's defaults for its robot ---------------------------------

def test_the_free_walker_names_its_network_gait_and_feedback():
    robot = load_robot_map('walker')
    assert robot.joint_names == WALKER.joint_names
    assert np.array_equal(robot.lower, WALKER.lower) and np.array_equal(robot.upper, WALKER.upper)
    named = robot.parameters
    assert named['network_file'].endswith('config/hip_knee_free.yaml')
    load_network(named['network_file'])
    assert {'omega', 'hip_amplitude', 'phase_reset_gain', 'feedback_hold',
            'feedback_gravity'} <= set(named)
    assert all(isinstance(v, float) for k, v in named.items() if k != 'network_file')
    assert WALKER.parameters == {'phase_reset_spread': 0.25}


def test_map_parameters_are_checked_as_the_node_checks_them(tmp_path):
    data = walker_dict()
    data['parameters'] = {'omega': 4, 'network_file': 'nets/free.yaml'}
    robot = robot_map_from_dict(data, base=tmp_path)
    assert robot.parameters['omega'] == 4.0   # an integer taken for a double
    assert robot.parameters['network_file'] == str(tmp_path / 'nets' / 'free.yaml')
