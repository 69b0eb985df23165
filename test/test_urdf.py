"""
The shipped walker URDF is the MuJoCo model: forward kinematics, limits, regeneration.

The URDF's forward kinematics is done here with numpy from the parsed XML (nothing of the
generator is reused), and compared with MuJoCo's own at random poses of every joint.
"""

import math
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

from cpg_gait.robot.robot_map import load_robot_map
import numpy as np
import pytest

mujoco = pytest.importorskip('mujoco')

SHIPPED = Path(__file__).resolve().parents[1] / 'config' / 'urdf' / 'walker.urdf'
ANCHOR_TOLERANCE = 1e-3  # m


def _rpy(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


def _transform(rotation, translation):
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def _origin(element):
    origin = element.find('origin')
    xyz = [float(v) for v in origin.get('xyz', '0 0 0').split()]
    rpy = [float(v) for v in origin.get('rpy', '0 0 0').split()]
    return _transform(_rpy(*rpy), xyz)


class Urdf:
    """The parsed URDF: its joints (parent, child, origin, axis, limits) and link visuals."""

    def __init__(self, text):
        root = ET.fromstring(text)
        self.links = {link.get('name'): link for link in root.findall('link')}
        self.joints = {}
        for joint in root.findall('joint'):
            limit = joint.find('limit')
            self.joints[joint.get('name')] = {
                'type': joint.get('type'),
                'parent': joint.find('parent').get('link'),
                'child': joint.find('child').get('link'),
                'origin': _origin(joint),
                'axis': np.array([float(v) for v in joint.find('axis').get('xyz').split()]),
                'limit': {k: float(limit.get(k)) for k in ('lower', 'upper', 'effort',
                                                           'velocity')}}
        children = {j['child'] for j in self.joints.values()}
        roots = set(self.links) - children
        assert len(roots) == 1, roots
        self.root = roots.pop()

    def link_poses(self, base, angles):
        """Return {link: 4x4 world pose} with the root at ``base`` and joints at ``angles``."""
        poses = {self.root: base}
        pending = dict(self.joints)
        while pending:
            for name, joint in list(pending.items()):
                if joint['parent'] in poses:
                    rotate = _transform(_axis_angle(joint['axis'], angles.get(name, 0.0)),
                                        np.zeros(3))
                    poses[joint['child']] = poses[joint['parent']] @ joint['origin'] @ rotate
                    del pending[name]
        return poses


@pytest.fixture(scope='module')
def model():
    from cpg_gait.walker.body import load_model
    return load_model()


@pytest.fixture(scope='module')
def urdf():
    return Urdf(SHIPPED.read_text())


def test_the_robot_map_names_the_shipped_urdf():
    assert load_robot_map('walker_boom').urdf.resolve() == SHIPPED.resolve()


def test_joints_are_the_robot_map_joints(urdf):
    robot = load_robot_map('walker_boom')
    assert sorted(urdf.joints) == sorted(robot.joint_names)
    assert all(j['type'] == 'revolute' for j in urdf.joints.values())
    for name, limit in zip(robot.joint_names, robot.velocity_limit):
        assert urdf.joints[name]['limit']['velocity'] == pytest.approx(limit, rel=1e-8)


def test_limits_are_the_mjcf_ranges_and_motor_torques(urdf, model):
    for name, joint in urdf.joints.items():
        j = model.joint(name).id
        assert model.jnt_limited[j]
        low, high = model.jnt_range[j]
        assert joint['limit']['lower'] == pytest.approx(low, abs=1e-8)
        assert joint['limit']['upper'] == pytest.approx(high, abs=1e-8)
        actuator = [a for a in range(model.nu) if model.actuator_trnid[a, 0] == j]
        assert len(actuator) == 1
        torque = model.actuator_gear[actuator[0], 0] * model.actuator_ctrlrange[actuator[0], 1]
        assert joint['limit']['effort'] == pytest.approx(torque)
    # the walker's documented ranges, as a reading check of the above
    assert math.degrees(urdf.joints['left_knee']['limit']['lower']) == pytest.approx(-150.0)


def test_joint_anchors_and_axes_match_mujoco_at_random_poses(urdf, model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(23)
    worst = 0.0
    torso = model.body('torso').id
    for _ in range(200):
        angles = {}
        for name, joint in urdf.joints.items():
            angles[name] = rng.uniform(joint['limit']['lower'], joint['limit']['upper'])
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = angles[name]
        for root, span in (('rootx', 2.0), ('rootz', 0.5), ('rooty', math.pi)):
            data.qpos[model.jnt_qposadr[model.joint(root).id]] = rng.uniform(-span, span)
        mujoco.mj_kinematics(model, data)
        base = _transform(data.xmat[torso].reshape(3, 3), data.xpos[torso])
        poses = urdf.link_poses(base, angles)
        for name, joint in urdf.joints.items():
            j = model.joint(name).id
            pose = poses[joint['child']]
            error = np.linalg.norm(pose[:3, 3] - data.xanchor[j])
            worst = max(worst, error)
            assert error < ANCHOR_TOLERANCE, f'{name}: anchor off by {1e3 * error:.3f} mm'
            np.testing.assert_allclose(pose[:3, :3] @ joint['axis'], data.xaxis[j], atol=1e-6)
            # the child link's frame turns with its MuJoCo body
            body = model.body(joint['child']).id
            np.testing.assert_allclose(pose[:3, :3], data.xmat[body].reshape(3, 3), atol=1e-6)
    print(f'MEASURED worst URDF joint anchor error: {1e3 * worst:.2e} mm')


def test_capsule_visuals_sit_on_the_mujoco_geoms(urdf, model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    angles = {}
    for name, joint in urdf.joints.items():
        angles[name] = rng.uniform(joint['limit']['lower'], joint['limit']['upper'])
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = angles[name]
    mujoco.mj_kinematics(model, data)
    torso = model.body('torso').id
    poses = urdf.link_poses(_transform(data.xmat[torso].reshape(3, 3), data.xpos[torso]),
                            angles)
    drawn = 0
    for link, element in urdf.links.items():
        for visual in element.findall('visual'):
            cylinder = visual.find('geometry/cylinder')
            if cylinder is None:
                continue
            g = model.geom(visual.get('name')).id
            assert model.geom_bodyid[g] == model.body(link).id
            pose = poses[link] @ _origin(visual)
            np.testing.assert_allclose(pose[:3, 3], data.geom_xpos[g], atol=1e-6)
            np.testing.assert_allclose(pose[:3, 2], data.geom_xmat[g].reshape(3, 3)[:, 2],
                                       atol=1e-6)
            assert float(cylinder.get('radius')) == pytest.approx(model.geom_size[g, 0])
            assert float(cylinder.get('length')) == pytest.approx(2 * model.geom_size[g, 1])
            drawn += 1
    body_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    assert drawn == len(body_geoms) == 7


def test_the_shipped_file_is_a_fresh_regeneration(tmp_path):
    out = tmp_path / 'walker.urdf'
    cpg_sim = Path(sys.executable).parent / 'cpg_sim'
    proc = subprocess.run([str(cpg_sim), 'urdf', '--output', str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.read_text() == SHIPPED.read_text(), \
        'config/urdf/walker.urdf is stale: regenerate it with `cpg_sim urdf`'
