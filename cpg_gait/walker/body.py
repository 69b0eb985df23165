"""
The physical client: the references drive dm_control's planar walker in MuJoCo.

:class:`WalkerSim` is the body: the walker model loaded from the installed dm_control package
(``dm_control/suite/walker.xml`` with its ``./common`` includes, never copied), its timestep
set to 1 ms so that one physics step is one CPG step at 1 kHz, and a PD joint controller whose
gains are data (``config/walker_controller.yaml``) and whose torques are clipped to the
model's actuator limits (gear × control range). Three modes:

* ``hung``: the torso fixed in the air, the feet off the ground (tracking alone);
* ``boom``: the torso's pitch held by a servo on the root hinge ``rooty``, height and forward
  motion free (as planar bipeds are tested on a boom);
* ``free``: nothing held; the stance hip adds a torso-balancing term (a client term, not the
  CPG's).

:func:`run_walk` steps the pattern generator, the robot map ``walker`` and the body together in
one process and measures the run (:class:`WalkResult`, the keys of ``cpg_sim walk --json``).
Angles are radians here; the network is integrated in its own unit and read in radians.
"""

from dataclasses import dataclass
import importlib.util
import math
from pathlib import Path
import random
import time

from cpg_gait.core.files import shown
from cpg_gait.core.network import config_dir, ConfigError, unit_factor
from cpg_gait.core.network import parse_yaml, read_bounded
from cpg_gait.core.swing_clearance import centred_span, MIN_CLEARANCE
from cpg_gait.robot.feedback import FeedbackRefused
import numpy as np

MODES = ('hung', 'boom', 'free')
TIMESTEP = 1e-3  # s: one MuJoCo step per CPG step
JOINT_KINDS = ('hip', 'knee', 'ankle')
LEGS = {'leg_b': 'right', 'leg_a': 'left'}  # leg B (θ9 > 0 puts it ahead) is the right leg
HUNG_ARMATURE = 1e7  # kg (kg·m² for the hinge) on the hung walker's root joints
FALL_PITCH = math.radians(60.0)
#: Largest phase shift per touchdown [rad]: a shift jumps the references (0.1 rad moves a
#: knee by up to 5 deg at once); larger ones threw the boom walk.
MAX_PHASE_STEP = 0.1
RECORD_INTERVAL = 0.01  # s between recorded samples (plot, tracking)


def _index(addresses):
    """Return a slice for contiguous increasing addresses (indexing by it is a view), else them."""
    a = np.asarray(addresses, int)
    if a.size and np.array_equal(a, np.arange(a[0], a[0] + a.size)):
        return slice(int(a[0]), int(a[0]) + a.size)
    return a


def model_path():
    """Return the path of ``suite/walker.xml`` in the installed dm_control package."""
    spec = importlib.util.find_spec('dm_control')
    if spec is None or not spec.submodule_search_locations:
        raise ConfigError('dm_control is not installed: pip install .[walker]')
    path = Path(list(spec.submodule_search_locations)[0]) / 'suite' / 'walker.xml'
    if not path.is_file():
        raise ConfigError(f'no walker model at {path}')
    return path


def import_mujoco():
    """Return the ``mujoco`` module, or raise ConfigError saying how to install it."""
    try:
        import mujoco
    except ImportError as err:
        raise ConfigError(f'mujoco is not installed ({err.msg}): pip install .[walker]') \
            from None
    return mujoco


def load_model(timestep=TIMESTEP):
    """Return the walker's ``mujoco.MjModel`` with its timestep set to ``timestep`` [s]."""
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_path(str(model_path()))
    model.opt.timestep = float(timestep)
    return model


@dataclass(frozen=True)
class ControllerConfig:
    """
    The walker's joint controller (see ``config/walker_controller.yaml``); radians inside.

    Attributes
    ----------
    gains: {'hip'|'knee'|'ankle': (kp [N·m/rad], kd [N·m·s/rad])}.
    bias_feedforward: add MuJoCo's bias forces on joints of unloaded legs.
    stance_feedforward: add, on the hip and knee of loaded legs, the static torques that
        hold the body's weight at the ankle (shared by the feet's measured normal forces).
    torso_pitch: the pitch target [rad] (+ forward).
    boom, balance: (kp, kd) of the boom's pitch servo and of the free-mode torso term.
    stance_ankle: free mode: the stance ankle's target [rad] (None: its reference).
    loaded_force: normal force [N] above which a foot becomes loaded.
    unloaded_force: normal force [N] below which a loaded foot is unloaded again...
    unload_time: ...after this long [s].
    scuff_force: contact force [N] above which a swinging foot scuffs.
    hung_height: height [m] of the hung torso above standing.

    """

    gains: dict
    bias_feedforward: bool
    stance_feedforward: bool
    torso_pitch: float
    boom: tuple
    balance: tuple
    loaded_force: float
    unloaded_force: float
    unload_time: float
    scuff_force: float
    hung_height: float
    stance_ankle: float = None


#: Largest controller file read [bytes]; the package's is 3 kB.
MAX_CONTROLLER_BYTES = 64 * 1024
#: Bounds of the controller's numbers: far beyond any walker, short of where the physics
#: breaks (a hung torso 1e308 m up tracked with a 79 deg RMS error; gains of 1e308 overflow
#: the torques to inf - inf = NaN).
MAX_GAIN = 1e6
MAX_FORCE_N = 1e5
MAX_TIME_S = 10.0
MAX_HUNG_HEIGHT_M = 2.0
MAX_TORSO_PITCH_DEG = 45.0
CONTROLLER_KEYS = ('gains', 'bias_feedforward', 'stance_feedforward', 'torso_pitch_deg',
                   'boom', 'balance', 'stance_ankle_deg', 'loaded_force_n', 'unloaded_force_n',
                   'unload_time_s',
                   'scuff_force_n', 'hung_height_m')


def _real(value, what, low, high):
    """Return ``value`` as a float in [low, high], or raise ConfigError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{what} must be a number, got {shown(value)}')
    value = float(value)
    if not (math.isfinite(value) and low <= value <= high):
        raise ConfigError(f'{what} must be a finite number in [{low:g}, {high:g}], '
                          f'got {shown(value)}')
    return value


def _pd(data, name):
    if not isinstance(data, dict) or set(data) != {'kp', 'kd'}:
        raise ConfigError(f'{name} needs numbers kp and kd, got {shown(data)}')
    return (_real(data['kp'], f'{name}: kp', 0.0, MAX_GAIN),
            _real(data['kd'], f'{name}: kd', 0.0, MAX_GAIN))


def _positive(data, key, path, high=MAX_FORCE_N):
    if key not in data:
        raise ConfigError(f'{path}: {key} must be a number, got nothing')
    return _real(data[key], f'{path}: {key}', 0.0, high)


def _flag(data, key, path):
    value = data.get(key, False)
    if not isinstance(value, bool):
        raise ConfigError(f'{path}: {key} must be true or false, got {shown(value)}')
    return value


#: The package's controller file of each mode: the free walker's gains are its own.
CONTROLLER_FILES = {'hung': 'walker_controller.yaml', 'boom': 'walker_controller.yaml',
                    'free': 'walker_controller_free.yaml'}


def load_controller(path=None, mode='boom'):
    """
    Read the controller file (when None, the package's file for ``mode``).

    A bounded read of a regular file (a FIFO or ``/dev/zero`` is refused at once), YAML of a
    bounded size, and every value checked for its type and range: anything else raises
    ConfigError naming the file and the value.
    """
    if path is None and mode not in CONTROLLER_FILES:
        raise ConfigError(f'mode must be one of {", ".join(MODES)}, got {mode!r}')
    path = Path(path) if path is not None else config_dir() / CONTROLLER_FILES[mode]
    text = read_bounded(path, MAX_CONTROLLER_BYTES, 'controller file')
    return controller_from_dict(parse_yaml(text, 'controller file', path),
                                shown(str(path), 300))


def controller_from_dict(data, where='controller'):
    """Return the ControllerConfig of a parsed controller file; ConfigError naming ``where``."""
    if not isinstance(data, dict):
        raise ConfigError(f'{where}: expected a mapping')
    unknown = set(data) - set(CONTROLLER_KEYS)
    if unknown:
        raise ConfigError(f'{where}: unknown key(s) {shown(sorted(map(str, unknown)))} '
                          f'(expected {", ".join(CONTROLLER_KEYS)})')
    gains = data.get('gains')
    if not isinstance(gains, dict):
        raise ConfigError(f'{where}: gains must map {", ".join(JOINT_KINDS)} to '
                          f'{{kp, kd}}, got {shown(gains)}')
    missing = set(JOINT_KINDS) - set(gains)
    if missing:
        raise ConfigError(f'{where}: gains missing for {sorted(missing)}')
    extra = set(gains) - set(JOINT_KINDS)
    if extra:
        raise ConfigError(f'{where}: gains for unknown joint kinds '
                          f'{shown(sorted(map(str, extra)))} (expected {", ".join(JOINT_KINDS)})')
    pitch = _real(data.get('torso_pitch_deg', 0.0), f'{where}: torso_pitch_deg',
                  -MAX_TORSO_PITCH_DEG, MAX_TORSO_PITCH_DEG)
    ankle = data.get('stance_ankle_deg')
    if ankle is not None:
        ankle = math.radians(_real(ankle, f'{where}: stance_ankle_deg', -45.0, 45.0))
    loaded = _positive(data, 'loaded_force_n', where)
    unloaded = _positive(data, 'unloaded_force_n', where)
    if not unloaded <= loaded:
        raise ConfigError(f'{where}: unloaded_force_n ({unloaded:g} N) must not exceed '
                          f'loaded_force_n ({loaded:g} N)')
    return ControllerConfig(
        gains={k: _pd(gains[k], f'{where}: gains.{k}') for k in JOINT_KINDS},
        bias_feedforward=_flag(data, 'bias_feedforward', where),
        stance_feedforward=_flag(data, 'stance_feedforward', where),
        torso_pitch=math.radians(pitch),
        boom=_pd(data.get('boom'), f'{where}: boom'),
        balance=_pd(data.get('balance'), f'{where}: balance'),
        loaded_force=loaded,
        unloaded_force=unloaded,
        unload_time=_positive(data, 'unload_time_s', where, MAX_TIME_S),
        scuff_force=_positive(data, 'scuff_force_n', where),
        hung_height=_positive(data, 'hung_height_m', where, MAX_HUNG_HEIGHT_M),
        stance_ankle=ankle)


class WalkerSim:
    """
    The walker body: MuJoCo model, PD joint controller at the actuator limits, a mode.

    Parameters
    ----------
    robot: the robot map (:func:`~cpg_gait.robot.robot_map.load_robot_map` ``('walker')``): its
        ``joint_names`` order is the order of every joint array here.
    controller: a :class:`ControllerConfig`.
    mode: ``'hung'``, ``'boom'`` or ``'free'``.

    """

    def __init__(self, robot, controller, mode='boom'):
        mujoco = import_mujoco()
        if mode not in MODES:
            raise ConfigError(f'mode must be one of {", ".join(MODES)}, got {mode!r}')
        self._mj = mujoco
        self.robot = robot
        self.controller = controller
        self.mode = mode
        self.model = model = load_model()
        if mode == 'hung':  # a root too heavy to move: the legs swing as on a fixed base
            for n in ('rootx', 'rootz', 'rooty'):
                model.dof_armature[model.jnt_dofadr[model.joint(n).id]] = HUNG_ARMATURE
        self.data = mujoco.MjData(model)
        names = robot.joint_names
        try:
            joints = [model.joint(n).id for n in names]
        except KeyError as err:
            raise ConfigError(f'robot map joint not in the walker model: {err}') from None
        self._qadr = np.array([model.jnt_qposadr[j] for j in joints])
        self._vadr = np.array([model.jnt_dofadr[j] for j in joints])
        actuator_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
        self._act = np.array([actuator_of[j] for j in joints])
        gear = model.actuator_gear[self._act, 0]
        self._gear = gear
        # the hot path indexes by slices where the addresses are contiguous (the walker's are)
        self._q, self._v, self._u = (_index(a) for a in (self._qadr, self._vadr, self._act))
        self._full_m = np.zeros((model.nv, model.nv))
        self._jac = np.zeros((3, model.nv))
        self.weight = float(model.body_mass.sum() * np.linalg.norm(model.opt.gravity))
        self._joint_block = ((self._v, self._v) if isinstance(self._v, slice)
                             else np.ix_(self._vadr, self._vadr))
        self.torque_limit = gear * model.actuator_ctrlrange[self._act, 1]
        self._torque_floor = -self.torque_limit
        kinds = [n.rsplit('_', 1)[-1] for n in names]
        self.kp = np.array([controller.gains[k][0] for k in kinds])
        self.kd = np.array([controller.gains[k][1] for k in kinds])
        self._ankles = np.array([k == 'ankle' for k in kinds])
        self._ankle_index = [j for j, k in enumerate(kinds) if k == 'ankle']
        self._ankle_range = [(float(robot.lower[j]), float(robot.upper[j]))
                             for j in self._ankle_index]
        self._hips = {side: names.index(f'{side}_hip') for side in ('right', 'left')}
        self._ankle_of = {side: names.index(f'{side}_ankle') for side in ('right', 'left')}
        self._side_joints = {
            side: _index([j for j, n in enumerate(names) if n.split('_', 1)[0] == side])
            for side in ('right', 'left')}
        self._root = {}
        for n in ('rootx', 'rootz', 'rooty'):
            j = model.joint(n).id
            self._root[n] = (int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]))
        self._torso = model.body('torso').id
        self._floor = model.geom('floor').id
        self._floor_z = float(model.geom_pos[self._floor, 2])  # a plane fixed to the world
        self._foot_geom = {side: model.geom(f'{side}_foot').id for side in ('right', 'left')}
        self._foot_size = {side: tuple(float(v) for v in model.geom_size[g, :2])  # radius, half
                           for side, g in self._foot_geom.items()}
        self._foot_body = {side: model.body(f'{side}_foot').id for side in ('right', 'left')}
        self._ankle_joint = {side: model.joint(f'{side}_ankle').id for side in ('right', 'left')}
        self._carrying = {}  # side: (its hip and knee in map order, their dofs)
        for side in ('right', 'left'):
            legs = [j for j, n in enumerate(names)
                    if n.split('_', 1)[0] == side and not n.endswith('ankle')]
            self._carrying[side] = (_index(legs), _index(self._vadr[legs]))
        self._geom_side = {}
        for side in ('right', 'left'):
            for part in ('thigh', 'leg', 'foot'):
                self._geom_side[model.geom(f'{side}_{part}').id] = (side, part)
        self._force = np.zeros(6)
        self._foot_jac = np.zeros((6, model.nv))
        self._loaded = {'right': False, 'left': False}
        self._light = {'right': 0.0, 'left': 0.0}  # s a loaded foot has been below unloaded
        self._hold = None
        self.push_force = 0.0
        self.forces = {'right': 0.0, 'left': 0.0}
        self.leg_contacts = {'right': 0.0, 'left': 0.0}
        self.last_torque = np.zeros(len(names))
        self.last_saturated = np.zeros(len(names), bool)
        self.root_torque = 0.0

    # -- state -----------------------------------------------------------------------------

    @property
    def t(self):
        """Return the simulated time [s]."""
        return float(self.data.time)

    @property
    def positions(self):
        """Return the joint angles [rad] in map order."""
        return self.data.qpos[self._q].copy()

    @property
    def velocities(self):
        """Return the joint velocities [rad/s] in map order."""
        return self.data.qvel[self._v].copy()

    def torso(self):
        """Return (x [m], z [m], pitch [rad], ẋ, ż, pitch rate) of the torso in the plane."""
        v = self.data.qvel
        (_, xv), (_, zv), (_, pv) = (self._root[n] for n in ('rootx', 'rootz', 'rooty'))
        return self.pose() + (float(v[xv]), float(v[zv]), float(v[pv]))

    def pose(self):
        """Return (x [m], z [m], pitch [rad]) of the torso in the plane."""
        q = self.data.qpos
        return (float(q[self._root['rootx'][0]]), float(self.data.xpos[self._torso, 2]),
                float(q[self._root['rooty'][0]]))

    def standing_height(self):
        """Return the torso's height [m] standing on straight legs (the model's zero pose)."""
        return float(self.model.body_pos[self._torso, 2])

    def foot_lowest(self, side):
        """Return the lowest point's height [m] of a foot capsule."""
        g = self._foot_geom[side]
        radius, half = self._foot_size[side]
        # the capsule's axis is its frame's z: its world z part is the rotation matrix's [2, 2]
        return float(self.data.geom_xpos[g, 2]) - abs(float(self.data.geom_xmat[g, 8])) * half \
            - radius

    def foot_speed(self, side):
        """Return the horizontal speed [m/s] of a foot's body (its centre)."""
        return abs(self._foot_velocities(side)[0])

    def slip_speed(self, side):
        """
        Return the horizontal speed [m/s] of a foot's points at the floor's height.

        The sole sliding on the floor: a foot that rolls over its toe moves its centre
        (:meth:`foot_speed`) but not the point it stands on. In the plane (rotation about y
        only) every point of the foot at one height moves at the same horizontal speed, so
        this is the speed of the contact point wherever on the sole it is.
        """
        return abs(self._foot_velocities(side)[1])

    def _foot_velocities(self, side):
        """Return the horizontal velocity [m/s] of a foot's centre and of its sole at the floor."""
        data, body = self.data, self._foot_body[side]
        # from qvel, not mj_objectVelocity: its cvel is the step's start, 1 ms old after mj_step
        jac = self._foot_jac  # translation rows, then rotation rows, at the foot's centre
        self._mj.mj_jacBody(self.model, data, jac[:3], jac[3:], body)
        vel = (jac @ data.qvel).tolist()
        # v_p = v_o + ω × (p − o): its x part adds ω_y·(z_p − z_o) for a point p at the floor
        return vel[0], vel[0] + vel[4] * (self._floor_z - float(data.xpos[body, 2]))

    def reset(self, positions):
        """
        Put the joints at ``positions`` [rad], at rest, and the body at its mode's start.

        hung: the torso fixed ``hung_height`` above standing; boom and free: the torso at
        the pitch target and lowered until the lowest foot touches the floor.
        """
        mj = self._mj
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[self._qadr] = positions
        pitch = self.controller.torso_pitch if self.mode == 'boom' else 0.0
        self.data.qpos[self._root['rooty'][0]] = pitch
        mj.mj_forward(self.model, self.data)
        if self.mode == 'hung':
            self.data.qpos[self._root['rootz'][0]] = self.controller.hung_height
        else:
            low = min(self.foot_lowest(s) for s in ('right', 'left'))
            self.data.qpos[self._root['rootz'][0]] -= low - 1e-4
        mj.mj_forward(self.model, self.data)
        self._hold = self.data.qpos[[self._root[n][0] for n in ('rootx', 'rootz', 'rooty')]]
        self._hold = self._hold.copy()
        self._sense_contacts()

    # -- control ---------------------------------------------------------------------------

    def command_for(self, positions):
        """
        Return the map's positions with the ankles corrected for the torso pitch target.

        On the boom only: hung there is no pitch, and free the references come with the
        thighs to gravity already (:mod:`cpg_gait.robot.feedback`, the gravity term).
        """
        out = list(positions)  # element by element: numpy scalars cost more at two ankles
        if self.mode == 'boom':
            pitch = self.controller.torso_pitch
            for j, (low, high) in zip(self._ankle_index, self._ankle_range):
                out[j] = min(max(out[j] + pitch, low), high)
        return np.array(out, float)

    def torques(self, q_ref, dq_ref, ddq_ref=None):
        """
        Return the clipped joint torques [N·m] for the references (map order).

        PD on q_ref [rad], dq_ref [rad/s]; with ``bias_feedforward``, the joints of unloaded
        legs (all when hung) add MuJoCo's bias force and, given ``ddq_ref`` [rad/s²], the
        joints' mass matrix (root held still) times it; with ``stance_feedforward`` (boom,
        free), the loaded legs add :meth:`stance_torques`.
        """
        data = self.data
        tau = (self.kp * (q_ref - data.qpos[self._q])
               + self.kd * (dq_ref - data.qvel[self._v]))
        loaded = self._loaded
        hung = self.mode == 'hung'
        if self.controller.bias_feedforward and (hung or not all(loaded.values())):
            bias = data.qfrc_bias[self._v]
            if ddq_ref is not None:
                self._mj.mj_fullM(self.model, data, self._full_m)
                bias = bias + self._full_m[self._joint_block] @ ddq_ref
            if hung:
                tau += bias
            else:
                for side, joints in self._side_joints.items():
                    if not loaded[side]:
                        tau[joints] += bias[joints]
        if self.controller.stance_feedforward and not hung and any(loaded.values()):
            tau += self.stance_torques()
        if self.mode == 'free':
            self._stance_torques(tau)
        self.last_saturated = np.abs(tau) >= self.torque_limit
        # np.clip's own overhead is most of a step's controller at six joints
        self.last_torque = np.minimum(np.maximum(tau, self._torque_floor), self.torque_limit)
        return self.last_torque

    def _stance_torques(self, tau):
        """
        Free mode: the stance leg's hip holds the torso, its ankle pushes (the client's own).

        As a robot's low-level controller would, from its own contact sensing: the loaded leg
        with the larger normal force is the stance leg. Its hip's torque is the torso's PD
        less the swing hip's (clipped) torque, whose reaction the torso takes as well
        (SIMBICON's τ_stance = τ_torso − τ_swing); with ``stance_ankle``, its ankle is held at
        that angle instead of its reference.
        """
        stance = max(self.forces, key=self.forces.get)
        if not self._loaded[stance]:
            return
        _, _, pitch, _, _, rate = self.torso()
        kp, kd = self.controller.balance
        swing = 'left' if stance == 'right' else 'right'
        limit = self.torque_limit[self._hips[swing]]
        tau_swing = min(max(tau[self._hips[swing]], -limit), limit)
        tau[self._hips[stance]] = (kp * (self.controller.torso_pitch - pitch) - kd * rate
                                   - tau_swing)
        if self.controller.stance_ankle is not None:
            j = self._ankle_of[stance]
            kp_a, kd_a = self.kp[j], self.kd[j]
            q, v = self.data.qpos[self._qadr[j]], self.data.qvel[self._vadr[j]]
            tau[j] = kp_a * (self.controller.stance_ankle - q) - kd_a * v

    def stance_torques(self):
        """
        Return the static torques [N·m] (map order) of the loaded legs' hips and knees.

        Each loaded leg carries the body's weight times its share of the feet's normal
        forces, as an upward force at its ankle: its hip and knee get −Jᵀ·F (J: the ankle's
        vertical Jacobian over the leg's joints) plus their own gravity bias. The ankle gets
        none (the sole, flat on the floor, carries the rest).
        """
        out = np.zeros(len(self._vadr))
        total = self.forces['right'] + self.forces['left']
        if total <= 0.0:
            return out
        data, mj = self.data, self._mj
        for side, (joints, dofs) in self._carrying.items():
            if not self._loaded[side]:
                continue
            point = data.xanchor[self._ankle_joint[side]]
            mj.mj_jac(self.model, data, self._jac, None, point, self._foot_body[side])
            load = self.weight * self.forces[side] / total
            out[joints] = data.qfrc_bias[dofs] - self._jac[2, dofs] * load
        return out

    def step(self, q_ref, dq_ref, ddq_ref=None):
        """Apply the PD torques for the references, the mode's hold and any push; step 1 ms."""
        data = self.data
        data.ctrl[self._u] = self.torques(q_ref, dq_ref, ddq_ref) / self._gear
        data.xfrc_applied[self._torso, 0] = self.push_force
        if self.mode == 'boom':  # the only applied joint force: the rest stays zero
            q, v = self._root['rooty']
            kp, kd = self.controller.boom
            self.root_torque = (kp * (self.controller.torso_pitch - data.qpos[q])
                                - kd * data.qvel[v])
            data.qfrc_applied[v] = self.root_torque
        self._mj.mj_step(self.model, data)
        if self.mode == 'hung':
            for k, n in enumerate(('rootx', 'rootz', 'rooty')):
                q, v = self._root[n]
                data.qpos[q] = self._hold[k]
                data.qvel[v] = 0.0
        self._sense_contacts()

    def _sense_contacts(self):
        """Sum the floor's normal forces on each foot and on each leg's other segments."""
        forces = {'right': 0.0, 'left': 0.0}
        legs = {'right': 0.0, 'left': 0.0}
        data, floor = self.data, self._floor
        for i, (g1, g2) in enumerate(data.contact.geom.tolist()):  # one read, not one per field
            other = g2 if g1 == floor else g1 if g2 == floor else None
            if other is None or other not in self._geom_side:
                continue
            self._mj.mj_contactForce(self.model, data, i, self._force)
            side, part = self._geom_side[other]
            if part == 'foot':
                forces[side] += abs(self._force[0])
            else:
                legs[side] += abs(self._force[0])
        self.forces, self.leg_contacts = forces, legs
        c = self.controller
        for side, force in forces.items():
            if not self._loaded[side]:
                self._loaded[side] = force >= c.loaded_force
                self._light[side] = 0.0
            elif force < c.unloaded_force:
                self._light[side] += self.model.opt.timestep
                self._loaded[side] = self._light[side] < c.unload_time
            else:
                self._light[side] = 0.0

    def loaded(self, leg):
        """
        Return True while a leg ('leg_a' or 'leg_b') is loaded.

        With hysteresis against contact chatter: loaded from ``loaded_force`` up, unloaded
        once below ``unloaded_force`` for ``unload_time``.
        """
        return self._loaded[LEGS[leg]]


@dataclass
class WalkResult:
    """
    What a run measured (the JSON keys of ``cpg_sim walk``) and its recorded samples.

    ``summary()`` gives exactly the JSON keys; ``record`` holds, every 10 ms, time, torso
    state, body points (for the pose strip) and joint references and measurements [rad].
    Beyond the keys: touchdowns used by phase resetting, the boom's RMS torque [N·m], the
    median speed of a loaded foot's centre [m/s] (slip, rolling included), and the swing
    foot's height above the floor over each swing of the second half as the feet measure it
    (from the foot going light to its next loaded edge): the worst swing's centred part over
    which the foot is at least 1 cm up (a fraction of the swing), the fraction of all swing
    time it is, and how many swings there were (a foot set down hard mid-swing splits one
    swing into two); None and 0 when no swing was measured (hung, or too short a run).
    """

    mode: str
    duration_s: float
    fell: bool
    fall_time_s: object
    distance_m: float
    speed_mps: float
    predicted_speed_mps: float
    tracking_rms_deg: dict
    torque_saturation_fraction: dict
    swing_scuff_fraction: float
    stance_slip_mps: float
    real_time_factor: float
    record: dict = None
    phase_resets: int = 0
    boom_torque_rms: float = 0.0
    stance_foot_speed_mps: float = 0.0
    swing_clear_span: object = None
    swing_clear_fraction: object = None
    swing_count: int = 0

    KEYS = ('mode', 'duration_s', 'fell', 'fall_time_s', 'distance_m', 'speed_mps',
            'predicted_speed_mps', 'tracking_rms_deg', 'torque_saturation_fraction',
            'swing_scuff_fraction', 'stance_slip_mps', 'real_time_factor')

    def summary(self):
        """Return the run's figures as a dict with exactly the keys of ``--json``."""
        return {k: getattr(self, k) for k in self.KEYS}


def predicted_speed(network, robot, omega, hip_amplitude_deg):
    """Return step length × ω/π [m/s] with the robot's legs and the preset's double support."""
    from cpg_gait.core.kinematics import step_length
    factor = unit_factor(network.unit, 'rad')
    knees = network.offset[0] + network.amplitude[0]  # Table 2's first row at φ9 = 0
    knee_a = knees[network.index('theta3')] * factor
    knee_b = knees[network.index('theta12')] * factor
    step = step_length(math.radians(hip_amplitude_deg), knee_a, knee_b, robot.leg_model)
    return step * omega / math.pi


def _body_points(sim):
    """Return the x, z [m] of hip, knees, ankles and toes (right then left) and torso top."""
    d = sim.data
    m = sim.model
    pts = [d.xpos[sim._torso] + d.xmat[sim._torso].reshape(3, 3)[:, 2] * 0.3,
           d.xpos[sim._torso] - d.xmat[sim._torso].reshape(3, 3)[:, 2] * 0.3]
    for side in ('right', 'left'):
        for body in (f'{side}_leg', f'{side}_foot'):
            b = m.body(body).id
            jnt = m.body_jntadr[b]
            pts.append(d.xanchor[jnt].copy())
        g = sim._foot_geom[side]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        half = m.geom_size[g, 1]
        pts.append(d.geom_xpos[g] - axis * half)
        pts.append(d.geom_xpos[g] + axis * half)
    return np.array(pts)[:, [0, 2]]


@dataclass(frozen=True)
class Link:
    """
    How the generator's side and the body's side of a walk talk (:func:`run_walk`).

    ``command_period`` [s] is the generator's tick (cpg_node's ``1/publish_rate``): it
    advances, takes what has arrived and sends its references; ``state_period`` [s] is the
    body's joints, IMU and odometry (walker_sim's ``1/state_rate``; contacts go on every
    change and with the states); ``latency`` [s] delays every message, both ways. Each is a
    whole number of 1 ms steps. ``jitter``: None (every tick on time) or a seed: each tick
    comes a random whole number of ms late, drawn from :data:`DDS_TICK_LATENESS`, as the
    node's timer on a simulated clock fires over DDS; the commands carry their ticks' times
    and the client takes the interval between two of them, as walker_sim does.
    """

    command_period: float = 0.01
    state_period: float = 0.005
    latency: float = 0.001
    jitter: int | None = None

    def steps(self, seconds):
        """Return ``seconds`` in whole physics steps."""
        return int(round(seconds / TIMESTEP))


#: One process at 1 kHz in lockstep: every step the body senses, the generator advances.
IDEAL = Link(TIMESTEP, TIMESTEP, 0.0)
#: The DDS loop of ``cpg_node`` and ``walker_sim`` with their default rates.
DDS = Link()
LINKS = {'ideal': IDEAL, 'dds': DDS}
#: How late cpg_node's ticks came over real DDS, on walker_sim's simulated clock at real time:
#: how many ticks came 0, 1, ... 9 ms after their due time, in a free walk of 67 s (the 6584
#: ticks after its first second, 2 to 28 ms apart) with the node timing its own ticks. 47 %
#: were late; bench_free_dds.py, which records the commands' stamps from outside, found 7-26 %
#: in each of six runs: this is the link of a busier machine.
DDS_TICK_LATENESS = (3460, 1203, 1670, 118, 54, 13, 15, 23, 21, 7)


def parse_link(text):
    """
    Return the Link a text names: ``ideal``, ``dds``, ``dds:MS``, ``dds~S`` or ``dds:MS~S``.

    ``dds:MS`` is the DDS link with MS ms of latency, a whole number from 0 to 100; ``~S``
    makes each of its ticks late by a whole number of ms drawn (independently, seed S, a
    whole number from 0 to 10⁶) from :data:`DDS_TICK_LATENESS`, as a node's ticks on a
    simulated clock over DDS come late.
    """
    spec, tilde, seed = str(text).partition('~')
    name, colon, latency = spec.partition(':')
    if name not in LINKS or ((colon or tilde) and name != 'dds'):
        raise ConfigError('a link is ideal, dds, dds:MS, dds~S or dds:MS~S (MS: latency '
                          f'[ms], S: a seed of tick jitter), got {text!r}')
    jitter = None
    if tilde:
        jitter = _whole(seed, 10**6, f'the jitter seed of {text!r}')
    if not colon:
        return LINKS[name] if jitter is None else Link(jitter=jitter)
    ms = _whole(latency, 100, f'the latency of {text!r}')
    return Link(DDS.command_period, DDS.state_period, ms * TIMESTEP, jitter)


def _whole(text, largest, what):
    """Return the whole number ``text`` spells in ASCII digits, at most ``largest``."""
    value = int(text) if text.isascii() and text.isdigit() else -1
    if not 0 <= value <= largest:
        raise ConfigError(f'{what} must be a whole number in [0, {largest}]')
    return value


class CommandHold:
    """
    The joint controller's last command and the acceleration its velocities imply.

    The client's (``walker_sim``'s and :func:`run_walk`'s): a command holds until the next;
    the change of its velocities over the time between two commands is the acceleration the
    swing leg's inverse dynamics takes, until the command is older than two such intervals
    (the sender has stopped: a robot then holds its last command without acceleration).
    """

    def __init__(self, q, dq):
        self.q = q
        self.dq = np.asarray(dq, float)
        self._ddq = np.zeros_like(self.dq)
        self._zero = np.zeros_like(self.dq)
        self._t, self._interval = None, None

    def receive(self, q, dq, interval, t):
        """Take a command at time ``t`` [s], ``interval`` [s] after the one before (0: none)."""
        dq = np.asarray(dq, float)
        self._ddq = (dq - self.dq) / interval if interval > 0 else self._zero
        self.q, self.dq = q, dq
        self._t, self._interval = t, interval

    def acceleration(self, t):
        """Return the acceleration [rad/s²] to use at ``t`` [s]."""
        if self._t is None or self._interval <= 0 or t - self._t > 2.0 * self._interval:
            return self._zero
        return self._ddq


class _Wire:
    """Messages in flight one way: each arrives ``delay`` steps after it was sent."""

    def __init__(self, delay):
        self.delay = delay
        self._queue = []

    def send(self, k, message):
        self._queue.append((k + self.delay, message))

    def receive(self, k):
        """Return the messages due at step ``k``, oldest first."""
        due = 0
        while due < len(self._queue) and self._queue[due][0] <= k:
            due += 1
        out = [m for _, m in self._queue[:due]]
        del self._queue[:due]
        return out


class _Loop:
    """
    One step of a walk (:func:`run_walk`): the body, the generator and the link between them.

    The body's side steps 1 ms on its held command (walker_sim's), sends its states every
    state period and its contacts on a change and with the states. The generator's side
    (cpg_node's) takes the states as they arrive; on its tick it advances (a contact between
    ticks advances it to the contact, as the node's touchdown callback does), takes the
    contacts and sends references, which the body holds once they arrive.
    """

    def __init__(self, skill, robot, sim, link, ramp_at, target):
        self.skill, self.robot, self.sim = skill, robot, sim
        self._ramp_at, self._target = ramp_at, target
        self._names = list(robot.joint_names)
        self._tick = link.steps(link.command_period)
        self._state = link.steps(link.state_period)
        self._interval = self._tick * TIMESTEP
        self._jitter = None if link.jitter is None else random.Random(link.jitter)
        self._due = self._next_tick = self._tick   # the next tick's due and actual step
        self._last_sent = None                     # the step of the last command received
        delay = link.steps(link.latency)
        self._up, self._down = _Wire(delay), _Wire(delay)
        self.references = _references(skill, robot)
        self.hold = CommandHold(sim.command_for(self.references[0]), self.references[1])
        sim.reset(self.hold.q)
        self._sent = dict.fromkeys(LEGS)
        self.settled_feet = 0.0

    def step(self, k, t, stand_first):
        """Run step ``k`` (time ``t`` [s] at its end); walk from standing at ``stand_first``."""
        skill, sim, hold = self.skill, self.sim, self.hold
        tick = k == self._next_tick
        if tick:
            self._due += self._tick
            self._next_tick = self._due + self._lateness()
        if tick and stand_first is not None and t >= stand_first and not skill.requested:
            skill.walk(True)
        sim.step(hold.q, hold.dq, hold.acceleration(t - TIMESTEP))
        self._send_body(k, t)
        arrived = self._up.receive(k)
        for message in arrived:
            if message[0] == 'state':
                _take_state(skill.feedback, self._names, *message[1:])
        if tick:
            self._advance(t)
        for message in arrived:
            if message[0] == 'contact':
                self._contact(tick, t, *message[1:])
        if tick:
            self.references = _references(skill, self.robot)
            self._down.send(k, (k, self.references))
        for sent, (q_ref, dq_ref) in self._down.receive(k):
            interval = self._interval if self._last_sent is None \
                else (sent - self._last_sent) * TIMESTEP   # the stamps' (walker_sim's)
            self._last_sent = sent
            hold.receive(sim.command_for(q_ref), dq_ref, interval, t)

    def _lateness(self):
        """Return how many steps late the next tick comes (0 without jitter)."""
        if self._jitter is None:
            return 0
        late, = self._jitter.choices(range(len(DDS_TICK_LATENESS)), DDS_TICK_LATENESS)
        return min(late, self._tick - 1)   # never at or beyond the tick after it

    def _send_body(self, k, t):
        sim = self.sim
        states = k % self._state == 0
        if states and self.skill.feedback is not None:
            _, _, pitch, vx, _, rate = sim.torso()
            self._up.send(k, ('state', t, sim.positions.tolist(), sim.velocities.tolist(),
                              pitch, rate, vx))
        for leg in LEGS:
            loaded = sim.loaded(leg)
            if states or loaded != self._sent[leg]:
                self._sent[leg] = loaded
                self._up.send(k, ('contact', leg, loaded))

    def _advance(self, t):
        skill = self.skill
        skill.advance_to(t)
        if self._ramp_at is not None and t >= self._ramp_at:
            omega, amplitude = self._target
            skill.gen.set_target(omega=omega, hip_amplitude=amplitude)
            self._ramp_at = None

    def _contact(self, tick, t, leg, loaded):
        skill = self.skill
        if not tick:
            skill.advance_to(t)
        if t >= self.settled_feet:
            skill.contact(leg, loaded, t)
        else:
            skill.phase_reset.edge(leg, loaded)


def _take_state(feedback, names, t, positions, velocities, pitch, rate, vx):
    """
    Feed the body's joints, torso pitch and forward speed to the feedback (as the node's).

    As the node takes them: the pitch within ±π, as an IMU's orientation gives it (the root
    hinge's angle is not wrapped: a tumbling body passes π), and a refused sample (a joint
    beyond the velocity an input may have) dropped and counted, not raised.
    """
    for feed, args in ((feedback.joints, (t, names, positions, velocities)),
                       (feedback.imu, (t, math.remainder(pitch, 2.0 * math.pi), rate)),
                       (feedback.odom, (t, vx))):
        try:
            feed(*args)
        except FeedbackRefused:
            feedback.refused += 1


def run_walk(network, robot, controller, mode='boom', omega=3.0, hip_amplitude_deg=40.0,
             duration=10.0, pushes=(), phase_reset_gain=0.0, max_phase_step=MAX_PHASE_STEP,
             record=True, start_speed=0.0, start_gait=None, feedback=None, speed=None,
             start_phase=0.0, observer=None, stand_first=None, link=None,
             placement_speed_max=0.0, phase_reset_spread=1.0):
    """
    Step the CPG, the robot map and the walker together at 1 kHz; return a WalkResult.

    The references come from a :class:`~cpg_gait.robot.skill.GaitSkill`, as the node's do:
    with ``feedback``, the body's joints, pitch and speed go into it every step through the
    same :class:`~cpg_gait.robot.feedback.SensoryFeedback` the node feeds from its topics.

    Parameters
    ----------
    network : Network
        The network (degrees or radians), e.g. the walking preset.
    robot : RobotMap
        The robot map of the walker.
    controller : ControllerConfig
        The joint controller's gains and targets.
    mode : str
        ``'hung'``, ``'boom'`` or ``'free'``.
    omega : float
        Hip frequency [rad/s].
    hip_amplitude_deg : float
        A_h [deg].
    duration : float
        Simulated time [s].
    pushes : sequence
        (start [s], force [N] forward on the torso, duration [s]) triples.
    phase_reset_gain : float
        Touchdown phase resetting (0: off): a loaded edge of leg B moves the phase toward 0,
        of leg A toward π, each plus the robot map's ``touchdown_lag``, spread over at most
        half a hip cycle.
    max_phase_step : float
        Largest phase shift per touchdown [rad].
    phase_reset_spread : float
        Shortest spread of a touchdown's shift, a share of half a hip cycle (node parameter
        ``phase_reset_spread``).
    record : bool
        Keep samples every 10 ms (for the plot).
    start_speed : float
        Forward speed [m/s] of the whole body at the start (0: from rest).
    start_gait : tuple or None
        (ω [rad/s], A_h [deg]) to start with, ramped to ``omega``, ``hip_amplitude_deg``
        over the second and third cycles of the start gait (None: start at the gait).
    feedback : FeedbackGains or None
        The sensory feedback's gains (None: none, open loop).
    speed : float or None
        A commanded speed [m/s] through the skill's speed policy (as ``cmd_vel``): it sets ω
        and A_h (ramped from ``omega``, ``hip_amplitude_deg``) and the placement's v_ref.
    placement_speed_max : float
        The node's ``placement_speed_max``: > 0 keeps the gait under a ``speed`` and holds
        it by foot placement (:class:`~cpg_gait.robot.speed.SpeedPolicy`).
    start_phase : float
        Hip phase [rad] of the start on the limit cycle.
    stand_first : float or None
        Start at rest in the standing posture and walk (``GaitSkill.walk(True)``, the node's
        ``~/walk``: the posture blends into the gait) after this long [s]; None: start on the
        gait's limit cycle.
    observer : callable or None
        Called as ``observer(k, t, sim, q_ref, dq_ref)`` at the start (k = 0, t = 0) and after
        every step k (t = k ms): the body after the step and the robot map's commands for
        the next one (what ``cpg_node`` would publish on ``joint_commands`` at t). E.g. a
        bag recorder (``cpg_sim walk --bag``).
    link : Link or None
        The link between the generator and the body: None (:data:`IDEAL`) steps both at
        1 kHz in lockstep; :data:`DDS` runs them as ``cpg_node`` and ``walker_sim`` do over
        DDS (references at the node's 100 Hz, states at the simulation's 200 Hz, each
        message a millisecond late), the same code otherwise.

    """
    from cpg_gait.core.phase_reset import PhaseReset
    reset = PhaseReset(phase_reset_gain, max_phase_step, touchdown_lag=robot.touchdown_lag,
                       spread=phase_reset_spread)
    skill, ramp_at = _start_skill(network, robot, omega, hip_amplitude_deg, start_gait,
                                  start_phase, reset, feedback,
                                  (speed, placement_speed_max), walking=stand_first is None)
    sim = WalkerSim(robot, controller, mode)
    loop = _Loop(skill, robot, sim, link or IDEAL, ramp_at, (omega, hip_amplitude_deg
                                                             * unit_factor('deg', network.unit)))
    if mode != 'hung':
        sim.data.qvel[sim._root['rootx'][1]] = float(start_speed)
    standing = sim.standing_height()
    x0 = sim.pose()[0]
    if observer is not None:
        observer(0, 0.0, sim, *loop.references)
    steps = int(round(duration / TIMESTEP))
    metrics = _WalkMetrics(len(robot.joint_names), clearance_from=0.5 * duration)
    settle = min(2.0 * math.pi / omega, 0.5 * duration)
    recorder = _Recorder(record)
    fell, fall_time = False, None
    half_x, half_step = None, steps // 2
    wall = time.perf_counter()
    pushes = [(float(a), float(f), float(d)) for a, f, d in pushes]
    # open loop, the body settles on its feet before touchdowns count
    loop.settled_feet = 0.0 if skill.feedback is not None else math.pi / omega
    for k in range(1, steps + 1):
        t = k * TIMESTEP
        if pushes:
            sim.push_force = sum(f for a, f, d in pushes if a <= t < a + d)
        loop.step(k, t, stand_first)
        if observer is not None:
            observer(k, t, sim, *loop.references)
        x, z, pitch = sim.pose()
        if not fell and mode != 'hung' and (z < 0.5 * standing or abs(pitch) > FALL_PITCH):
            fell, fall_time = True, t
        if k == half_step:
            half_x = x
        if t >= settle:
            metrics.add(sim, skill.gen.phase, loop.hold.q, controller.scuff_force)
        recorder.add(k, t, sim, (x, z, pitch), loop.hold.q, skill.gen.phase)
    wall = time.perf_counter() - wall
    x_end = sim.pose()[0]
    half_time = duration - half_step * TIMESTEP
    gen = skill.gen
    return WalkResult(
        mode=mode, duration_s=float(duration), fell=bool(fell),
        fall_time_s=None if fall_time is None else round(float(fall_time), 3),
        distance_m=float(x_end - x0),
        speed_mps=float((x_end - half_x) / half_time) if half_time > 0 else 0.0,
        predicted_speed_mps=float(predicted_speed(network, robot, gen.target.omega,
                                                  gen.target.hip_amplitude
                                                  * unit_factor(network.unit, 'deg'))),
        **metrics.figures(robot.joint_names),
        real_time_factor=float(duration / wall),
        record=recorder.arrays(),
        phase_resets=skill.phase_reset.used)


def run_walk_with_map(network, robot, controller, mode='free', duration=10.0, **kwargs):
    """
    Run :func:`run_walk` with the gait, phase resetting and feedback the robot map names.

    The map's ``parameters`` (cpg_node's, in its units) give ω, A_h, the phase reset and the
    feedback gains, each defaulting to the node's own default; ``kwargs`` go to
    :func:`run_walk` and win over the map.
    """
    from cpg_gait.robot.feedback import FeedbackGains
    from cpg_gait.robot.inputs import SPECS
    values = {name: spec.default for name, spec in SPECS.items()}
    values.update(robot.parameters)
    settings = {'omega': values['omega'],
                'hip_amplitude_deg': math.degrees(values['hip_amplitude']),
                'phase_reset_gain': values['phase_reset_gain'],
                'max_phase_step': values['max_phase_reset'],
                'phase_reset_spread': values['phase_reset_spread'],
                'feedback': FeedbackGains.from_parameters(values),
                'placement_speed_max': values['placement_speed_max']}
    settings.update(kwargs)
    return run_walk(network, robot, controller, mode=mode, duration=duration, **settings)


class _Recorder:
    """Samples every RECORD_INTERVAL of a walk, for the plot and the tracking figures."""

    KEYS = ('t', 'torso', 'points', 'q_ref', 'q', 'phase', 'loaded')

    def __init__(self, on):
        self.on = on
        self.every = int(round(RECORD_INTERVAL / TIMESTEP))
        self.rec = {k: [] for k in self.KEYS}

    def add(self, k, t, sim, torso, q_cmd, phase):
        if not self.on or k % self.every:
            return
        for key, value in zip(self.KEYS, (t, torso, _body_points(sim), q_cmd, sim.positions,
                                          phase, (sim.loaded('leg_b'), sim.loaded('leg_a')))):
            self.rec[key].append(value)

    def arrays(self):
        return {k: np.array(v) for k, v in self.rec.items()} if self.on else None


def _references(skill, robot):
    """
    Return the robot map's positions (a list) and velocities (an array) of the skill's output.

    Through the map's list path: at six joints numpy's per-call overhead costs more than the
    arithmetic.
    """
    theta, dtheta = skill.output_in('rad')
    position, velocity, _ = skill.joint_commands(robot, theta, dtheta)
    return position, np.array(velocity)


def _start_skill(network, robot, omega, hip_amplitude_deg, start_gait, start_phase,
                 phase_reset, feedback, speed, walking=True):
    """
    Return the walk's GaitSkill and when to ramp it to the gait (None: no ramp).

    ``phase_reset`` is its PhaseReset; ``speed`` is (the commanded speed or None,
    ``placement_speed_max``).
    """
    speed, placement_max = speed
    from cpg_gait.robot.feedback import SensoryFeedback
    from cpg_gait.robot.skill import GaitSkill
    from cpg_gait.robot.speed import SpeedPolicy
    to_unit = unit_factor('deg', network.unit)
    gen, ramp_at = _start_generator(network, omega, hip_amplitude_deg, to_unit, start_gait)
    robot.check_gait(gen, omega, math.radians(hip_amplitude_deg))  # as the node does
    if start_phase:
        gen.reset('limit-cycle', phase=float(start_phase))
    fb = SensoryFeedback(robot, feedback) if feedback is not None and feedback.active else None
    skill = GaitSkill(gen, walking=walking,
                      phase_reset=phase_reset,
                      feedback=fb, speed_policy=SpeedPolicy(model=robot.leg_model,
                                                            placement_max=placement_max),
                      gait_check=robot.check_gait)
    if speed is not None:
        skill.command_speed(float(speed))
    return skill, ramp_at


def _start_generator(network, omega, hip_amplitude_deg, to_unit, start_gait):
    """Return the walk's PatternGenerator and when to ramp it to the gait (None: no ramp)."""
    from cpg_gait.core.pattern_generator import PatternGenerator
    first = (omega, hip_amplitude_deg) if start_gait is None else start_gait
    period = 2.0 * math.pi / first[0]
    gen = PatternGenerator(network, omega=first[0], hip_amplitude=first[1] * to_unit,
                           dt=TIMESTEP, max_gap=math.inf, transition_time=2.0 * period)
    return gen, (period if start_gait is not None else None)


class _WalkMetrics:
    """
    What a walk measures after it settles: tracking, saturation, scuffing, slip, boom, clearance.

    Scuffing is counted over the middle half of the swing as the network assigns it (leg A
    swings while 0 < φ9 < π). Clearance follows the feet instead: a swing runs from the step a
    foot goes light (below the controller's unloaded force, on its way to unloading) to its next
    loaded edge, and its clear span is the centred part of it over which the foot is at least
    ``MIN_CLEARANCE`` above the floor (:func:`cpg_gait.core.swing_clearance.centred_span`, the
    measure the walking preset's cycles are given). Only swings that start from
    ``clearance_from`` [s] on count (the steady walk: ``run_walk`` passes the second half, as
    for the speed).
    """

    def __init__(self, joints, clearance_from=0.0):
        self.err_sq, self.saturated, self.count = np.zeros(joints), np.zeros(joints), 0
        self.scuff, self.mid_swing, self.boom_sq = 0, 0, 0.0
        self.slips, self.foot_speeds = [], []
        self.clearance_from = float(clearance_from)
        self.worst_span, self.swings, self.clear_samples, self.swing_samples = 1.0, 0, 0, 0
        self._heights = {'right': None, 'left': None}  # None: no swing seen from its start
        self._unloaded = {'right': False, 'left': False}  # since the foot was last firm

    def add(self, sim, phase, q_cmd, scuff_force):
        """Add one step of ``sim`` at gait phase ``phase`` [rad] with command ``q_cmd``."""
        self.err_sq += (q_cmd - sim.data.qpos[sim._q]) ** 2
        self.count += 1
        self.saturated += sim.last_saturated
        self.boom_sq += sim.root_torque ** 2
        if sim.mode == 'hung':
            return
        fraction = (phase % math.pi) / math.pi
        swing = 'left' if math.sin(phase) > 0 else 'right'  # leg A swings in half 0
        stance = 'right' if swing == 'left' else 'left'
        if 0.25 <= fraction <= 0.75:
            self.mid_swing += 1
            self.scuff += sim.forces[swing] + sim.leg_contacts[swing] > scuff_force
        for side in ('right', 'left'):
            self._follow_swing(sim, side)
        if sim._loaded[stance]:
            centre, sole = sim._foot_velocities(stance)
            if sim.forces[stance] > 0.0:  # loaded but lifting: no sole on the floor to slip
                self.slips.append(abs(sole))
            self.foot_speeds.append(abs(centre))

    def _follow_swing(self, sim, side):
        """Collect a foot's heights over its swing; score the swing at its loaded edge."""
        heights = self._heights[side]
        if not sim._loaded[side] or sim._light[side] > 0.0:  # swinging, or going light
            if heights is not None:
                heights.append(sim.foot_lowest(side) - sim._floor_z)
            self._unloaded[side] = not sim._loaded[side]
            return
        if self._unloaded[side] and heights and len(heights) > 1:  # a loaded edge ends a swing
            n = len(heights)
            span = centred_span(np.arange(n) / (n - 1.0), heights)
            self.worst_span = min(self.worst_span, span)
            self.swings += 1
            self.clear_samples += sum(h >= MIN_CLEARANCE for h in heights)
            self.swing_samples += n
        self._unloaded[side] = False  # firm again: a light spell without unloading ends here
        self._heights[side] = [] if sim.t >= self.clearance_from else None

    def figures(self, names):
        """Return the WalkResult fields these measures give, per joint name where per joint."""
        count = max(self.count, 1)
        rms = np.degrees(np.sqrt(self.err_sq / count))
        return {
            'tracking_rms_deg': {nm: float(v) for nm, v in zip(names, rms)},
            'torque_saturation_fraction': {nm: float(v) for nm, v in
                                           zip(names, self.saturated / count)},
            'swing_scuff_fraction': (float(self.scuff / self.mid_swing) if self.mid_swing
                                     else 0.0),
            'stance_slip_mps': float(np.median(self.slips)) if self.slips else 0.0,
            'stance_foot_speed_mps': (float(np.median(self.foot_speeds)) if self.foot_speeds
                                      else 0.0),
            'boom_torque_rms': float(math.sqrt(self.boom_sq / count)),
            'swing_clear_span': float(self.worst_span) if self.swings else None,
            'swing_clear_fraction': (self.clear_samples / self.swing_samples if self.swings
                                     else None),
            'swing_count': self.swings}
