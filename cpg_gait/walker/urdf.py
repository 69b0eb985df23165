"""
The walker as a URDF, generated from the installed dm_control model (never hand-copied).

:func:`walker_urdf` reads ``dm_control/suite/walker.xml`` through MuJoCo (the compiled model:
body poses, joint anchors, axes and ranges, geoms, masses) and writes the URDF that
``robot_state_publisher``, RViz and Foxglove take. ``cpg_sim urdf`` (or
``python -m cpg_gait.walker.urdf``) regenerates the shipped ``config/urdf/walker.urdf``.

The tree: the root link is ``torso`` (the body that carries the planar root joints ``rootx``,
``rootz``, ``rooty``; they are not in the URDF: the torso's pose in ``odom`` is the ``/tf`` the
simulation publishes). Every other body is a link named as in the MJCF, joined to its parent
by the revolute joint it carries, named as in the MJCF (so ``joint_states`` names match).

* A link's frame is its joint's frame: the MJCF body frame moved to the joint's anchor
  (``jnt_pos``), axes unchanged. A joint's ``origin`` is the child's link frame in the
  parent's; its ``axis`` is MuJoCo's ``jnt_axis`` (body frame).
* ``limit``: ``lower``/``upper`` are the joint's range [rad]; ``effort`` is its motor's
  gear × control range [N·m]; ``velocity`` is the robot map's velocity limit [rad/s] (the MJCF
  has none).
* Visuals: a URDF has no capsule, so each capsule geom is a cylinder and two spheres, with
  the geom's material colour. Inertials are the bodies' masses and principal inertias.

Numbers are written with 9 significant digits, so that a regeneration
on the same model gives the same file byte for byte.
"""

import argparse
import math
from pathlib import Path
import sys
from xml.sax.saxutils import quoteattr

from cpg_gait.core.network import config_dir
import numpy as np

ROOT_BODY = 'torso'
#: The shipped file, relative to the package's config directory.
URDF_FILE = Path('urdf') / 'walker.urdf'
DIGITS = 9


def default_path():
    """Return the shipped URDF's path (the package's ``config/urdf/walker.urdf``)."""
    return config_dir() / URDF_FILE


def _num(value):
    text = f'{float(value):.{DIGITS}g}'
    return '0' if text in ('-0', '0') else text


def _vec(values):
    return ' '.join(_num(v) for v in values)


def quat_to_matrix(q):
    """Return the rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_rpy(r):
    """Return URDF roll, pitch, yaw [rad] of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r = np.asarray(r, float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.cos(pitch) > 1e-9:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:  # gimbal lock: yaw is arbitrary, put it all into roll
        roll = math.atan2(-r[1, 2], r[1, 1])
        yaw = 0.0
    return roll, pitch, yaw


def _origin(xyz, rotation=None):
    rpy = (0.0, 0.0, 0.0) if rotation is None else matrix_to_rpy(rotation)
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>'


def _rgba(model, g):
    mat = int(model.geom_matid[g])
    return model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]


def _geom_visuals(model, g, offset, mj):
    """Return the URDF <visual> elements of geom ``g`` (its pose minus the link's ``offset``)."""
    name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_GEOM, g) or f'geom{g}'
    kind = int(model.geom_type[g])
    pos = model.geom_pos[g] - offset
    rot = quat_to_matrix(model.geom_quat[g])
    size = model.geom_size[g]
    material = f'<material name={quoteattr(name)}><color rgba="{_vec(_rgba(model, g))}"/>' \
        '</material>'
    shapes = []
    if kind == mj.mjtGeom.mjGEOM_CAPSULE:
        radius, half = size[0], size[1]
        shapes.append((pos, rot, f'<cylinder radius="{_num(radius)}" '
                                 f'length="{_num(2 * half)}"/>', ''))
        for end, suffix in ((-1.0, 'start'), (1.0, 'end')):
            shapes.append((pos + end * half * rot[:, 2], None,
                           f'<sphere radius="{_num(radius)}"/>', suffix))
    elif kind == mj.mjtGeom.mjGEOM_CYLINDER:
        shapes.append((pos, rot, f'<cylinder radius="{_num(size[0])}" '
                                 f'length="{_num(2 * size[1])}"/>', ''))
    elif kind == mj.mjtGeom.mjGEOM_SPHERE:
        shapes.append((pos, None, f'<sphere radius="{_num(size[0])}"/>', ''))
    elif kind == mj.mjtGeom.mjGEOM_BOX:
        shapes.append((pos, rot, f'<box size="{_vec(2 * size)}"/>', ''))
    else:
        raise ValueError(f'geom {name!r}: type {kind} has no URDF visual here')
    return [f'    <visual name={quoteattr(name + ("_" + suffix if suffix else ""))}>\n'
            f'      {_origin(p, r)}\n'
            f'      <geometry>{shape}</geometry>\n      {material}\n    </visual>'
            for p, r, shape, suffix in shapes]


def _inertial(model, b, offset):
    inertia = model.body_inertia[b]
    origin = _origin(model.body_ipos[b] - offset, quat_to_matrix(model.body_iquat[b]))
    return (f'    <inertial>\n      {origin}'
            f'\n      <mass value="{_num(model.body_mass[b])}"/>\n'
            f'      <inertia ixx="{_num(inertia[0])}" ixy="0" ixz="0" iyy="{_num(inertia[1])}" '
            f'iyz="0" izz="{_num(inertia[2])}"/>\n    </inertial>')


def walker_urdf(model=None, velocity_limits=None):
    """
    Return the walker's URDF (a string) from the MuJoCo model.

    Parameters
    ----------
    model : mujoco.MjModel, optional
        The walker model (default: :func:`cpg_gait.walker.body.load_model`, the installed
        dm_control ``suite/walker.xml``).
    velocity_limits : dict, optional
        Joint name -> velocity limit [rad/s] (default: the robot map ``walker``'s).

    """
    import mujoco as mj
    if model is None:
        from cpg_gait.walker.body import load_model
        model = load_model()
    if velocity_limits is None:
        from cpg_gait.robot.robot_map import load_robot_map
        robot = load_robot_map('walker')
        velocity_limits = dict(zip(robot.joint_names, robot.velocity_limit.tolist()))
    root = model.body(ROOT_BODY).id
    bodies = [b for b in range(model.nbody) if _descends(model, b, root)]
    actuator_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    link_offset = {root: np.zeros(3)}  # link frame origin in its body frame (the joint anchor)
    links, joints = [], []
    for b in bodies:
        name = model.body(b).name
        if b != root:
            count, first = int(model.body_jntnum[b]), int(model.body_jntadr[b])
            if count != 1 or model.jnt_type[first] != mj.mjtJoint.mjJNT_HINGE:
                raise ValueError(f'body {name!r}: a URDF link needs exactly one hinge joint')
            link_offset[b] = model.jnt_pos[first].copy()
        offset = link_offset[b]
        parts = [_inertial(model, b, offset)]
        for g in range(model.ngeom):
            if model.geom_bodyid[g] == b:
                parts.extend(_geom_visuals(model, g, offset, mj))
        links.append(f'  <link name={quoteattr(name)}>\n' + '\n'.join(parts) + '\n  </link>')
        if b == root:
            continue
        j = int(model.body_jntadr[b])
        parent = int(model.body_parentid[b])
        rotation = quat_to_matrix(model.body_quat[b])
        xyz = model.body_pos[b] + rotation @ model.jnt_pos[j] - link_offset[parent]
        axis = model.jnt_axis[j] / np.linalg.norm(model.jnt_axis[j])
        jname = model.joint(j).name
        low, high = model.jnt_range[j] if model.jnt_limited[j] else (-math.pi, math.pi)
        effort = (model.actuator_gear[actuator_of[j], 0]
                  * np.abs(model.actuator_ctrlrange[actuator_of[j]]).max()
                  if j in actuator_of else 0.0)
        if jname not in velocity_limits:
            raise ValueError(f'joint {jname!r} has no velocity limit')
        joints.append(
            f'  <joint name={quoteattr(jname)} type="revolute">\n'
            f'    <parent link={quoteattr(model.body(parent).name)}/>\n'
            f'    <child link={quoteattr(name)}/>\n'
            f'    {_origin(xyz, rotation)}\n'
            f'    <axis xyz="{_vec(axis)}"/>\n'
            f'    <limit lower="{_num(low)}" upper="{_num(high)}" effort="{_num(effort)}" '
            f'velocity="{_num(velocity_limits[jname])}"/>\n'
            f'  </joint>')
    return ('<?xml version="1.0"?>\n'
            '<!-- Generated from dm_control/suite/walker.xml by `cpg_sim urdf`'
            ' (cpg_gait/walker/urdf.py): do not edit, regenerate. -->\n'
            '<robot name="walker">\n' + '\n'.join(links + joints) + '\n</robot>\n')


def _descends(model, b, root):
    while b != root:
        if b == 0:
            return False
        b = int(model.body_parentid[b])
    return True


class LinkTransforms:
    """
    The URDF's joint transforms at a state of the model, as robot_state_publisher sends them.

    ``LinkTransforms(model)(qpos)`` returns a list of (parent link, child link, translation
    (3,), quaternion (w, x, y, z)): each child's link frame in its parent's, from the joint
    origins of :func:`walker_urdf` and the joint angles in ``qpos`` (not from MuJoCo's
    ``xpos``, which after ``mj_step`` is the pose at the step's start).
    """

    def __init__(self, model):
        root = model.body(ROOT_BODY).id
        self._joints = []
        for b in range(model.nbody):
            if b == root or not _descends(model, b, root):
                continue
            j = int(model.body_jntadr[b])
            parent = int(model.body_parentid[b])
            rotation = quat_to_matrix(model.body_quat[b])
            offset = model.jnt_pos[int(model.body_jntadr[parent])] if parent != root \
                else np.zeros(3)
            xyz = model.body_pos[b] + rotation @ model.jnt_pos[j] - offset
            axis = model.jnt_axis[j] / np.linalg.norm(model.jnt_axis[j])
            self._joints.append((model.body(parent).name, model.body(b).name,
                                 int(model.jnt_qposadr[j]), xyz.copy(),
                                 np.asarray(model.body_quat[b], float) /
                                 np.linalg.norm(model.body_quat[b]), axis))

    def __call__(self, qpos):
        """Return the transforms at the joint positions ``qpos`` (MuJoCo's vector)."""
        out = []
        for parent, child, address, xyz, origin, axis in self._joints:
            half = 0.5 * float(qpos[address])
            turn = np.concatenate(([math.cos(half)], math.sin(half) * axis))
            out.append((parent, child, xyz, _quat_product(origin, turn)))
        return out


def _quat_product(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def write_urdf(path=None):
    """Write the walker's URDF to ``path`` (default: the shipped file); return the path."""
    path = Path(path) if path is not None else default_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(walker_urdf())
    return path


def main(argv=None):
    """Write the URDF (``--output``, default the shipped file); return 0."""
    parser = argparse.ArgumentParser(prog='python -m cpg_gait.walker.urdf',
                                     description='write the walker URDF from the MJCF')
    parser.add_argument('--output', default=None, help=f'default: config/{URDF_FILE}')
    args = parser.parse_args(argv)
    print(f'wrote {write_urdf(args.output)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
