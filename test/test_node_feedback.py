"""
``cpg_node``'s sensory feedback inputs over real DDS: joint_states, imu, odom.

The node runs with the boom walker's robot map (no feedback gains of its own) in its own
namespace; the test publishes the inputs. The gravity term is checked against the map's
equations written out (``test_node_robot.walker_equations``), in lock-step simulated time so
that every tick is compared with the very sample it used, and against the same node with the
term at 0. Stale
inputs, refused samples and extreme feedback are checked in the log, on ``/diagnostics`` and
in what the node publishes (never beyond the map's limits).
"""

import math
from pathlib import Path
import time

from conftest import Diagnostics
from conftest import TIMEOUT
from conftest import values
from conftest import wait_until
from cpg_gait.robot.inputs import FEEDBACK_PARAMETERS
from cpg_gait.robot.inputs import SPECS
import numpy as np
import pytest
from test_node_robot import LEAN
from test_node_robot import LOWER
from test_node_robot import ns
from test_node_robot import UPPER
from test_node_robot import VELOCITY_LIMIT
from test_node_robot import walker_equations

pytestmark = [pytest.mark.ros, pytest.mark.slow]

HIPS = (0, 3)
#: The node publishes at this rate; the test's simulated clock steps by its period.
RATE_HZ = 100.0
STEP_NS = 10_000_000


def imu_msg(pitch, rate, stamp_ns=0, nan=False):
    """Return an Imu of the torso pitched by ``pitch`` [rad] about +y (stamp 0: none)."""
    from sensor_msgs.msg import Imu
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = 'torso'
    msg.orientation.y = math.nan if nan else math.sin(0.5 * pitch)
    msg.orientation.w = math.cos(0.5 * pitch)
    msg.angular_velocity.y = rate
    msg.linear_acceleration.z = 9.81
    return msg


def map_file(tmp_path, parameters=''):
    """Write the boom walker's map with a ``parameters`` block (YAML) and no URDF; return it."""
    from cpg_gait.robot.robot_map import robot_map_path
    lines, block = [], False
    for line in robot_map_path('walker_boom').read_text().splitlines():
        block = line.startswith('parameters:') or (block and line.startswith(' '))
        if not block and not line.startswith('urdf:'):   # the map's own block: replaced
            lines.append(line)
    text = '\n'.join(lines)
    path = tmp_path / 'walker_fb.yaml'
    path.write_text(text + '\n' + parameters + '\n')
    return path


class SimClock:
    """The simulated clock of one node, stepped by the test; each step waits for its tick."""

    def __init__(self, ros, commands, references):
        from rosgraph_msgs.msg import Clock
        self._clock_type = Clock
        self.pub = ros.publisher('/clock', Clock, wait=False)
        self.commands, self.references = commands, references
        self.now_ns = 100 * 1_000_000_000
        self.stepped = False

    def step(self, before=None):
        """
        Advance by STEP_NS (``before(stamp_ns)`` first); return (command, reference).

        The first step advances again at every resend: the node may tick on a first /clock
        before its publishers have matched the probe, and then that tick is not sent again.
        """
        from builtin_interfaces.msg import Time
        first = not self.stepped
        self.stepped = True
        sent = []
        self.now_ns += STEP_NS

        def ticked():
            # resent now and then: a first /clock may reach the node before it listens
            if not sent or time.monotonic() - sent[-1] > 0.5:
                if first and sent:
                    self.now_ns += STEP_NS
                if before is not None:
                    before(self.now_ns)
                sec, nanosec = divmod(self.now_ns, 1_000_000_000)
                self.pub.publish(self._clock_type(clock=Time(sec=sec, nanosec=nanosec)))
                sent.append(time.monotonic())
            command = self.commands.last()
            reference = self.references.last()
            if command is None or reference is None \
                    or ns(command.header.stamp) != self.now_ns \
                    or ns(reference.header.stamp) != self.now_ns:
                return None
            return command, reference
        return wait_until(ticked, TIMEOUT, lambda: f'the tick at {self.now_ns} ns')


def hip_shift(command, reference):
    """Return (position, velocity) [rad, rad/s] of the hips beyond the map's equations."""
    position, velocity = walker_equations(reference.position, reference.velocity)
    dp = np.array(command.position) - position
    dv = np.array(command.velocity) - velocity
    others = [j for j in range(6) if j not in HIPS]
    # the foot rule sees the thighs before the gravity term: ankles and knees are the map's
    np.testing.assert_allclose(dp[others], 0.0, atol=1e-9)
    np.testing.assert_allclose(dv[others], 0.0, atol=1e-9)
    assert abs(dp[0] - dp[3]) < 1e-9 and abs(dv[0] - dv[3]) < 1e-9
    return dp[0], dv[0]


def settle(step, shift, ticks=3):
    """
    Step until both hips' command is the map's equations + ``shift`` [rad].

    A shift that switches in one tick (0.1 rad in 10 ms here) may be held to the joint's
    velocity limit by the slew guard for a tick on its way (cpg_gait/robot/slew.py).
    """
    for _ in range(ticks):
        command, reference = step()
        position, _ = walker_equations(reference.position, reference.velocity)
        dp = np.array(command.position) - position
        if abs(dp[HIPS[0]] - shift) < 1e-9 and abs(dp[HIPS[1]] - shift) < 1e-9:
            return
    raise AssertionError(f'the hips shifted by {dp[list(HIPS)]}, not {shift}, after {ticks} ticks')


def check_within_limits(messages):
    for msg in messages:
        position, velocity = np.array(msg.position), np.array(msg.velocity)
        assert np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))
        assert np.all(position >= LOWER) and np.all(position <= UPPER), position
        assert np.all(np.abs(velocity) <= VELOCITY_LIMIT), velocity


# -- parameters ------------------------------------------------------------------------------

def test_the_gains_are_parameters_with_ranges_and_the_map_gives_defaults(
        ros, launch_node, tmp_path):
    from rcl_interfaces.msg import ParameterType
    path = map_file(tmp_path, 'parameters: {feedback_gravity: 0.5, feedback_hold: 0.4, '
                    'feedback_timeout: 0.2, phase_reset_gain: 0.5, phase_reset_spread: 0.3}')
    # the package's params file pins nothing a map names
    params_file = Path(__file__).resolve().parents[1] / 'config' / 'cpg_node.yaml'
    process = launch_node('--ros-args', '--params-file', str(params_file),
                          '-r', '__ns:=/fb_params', '-p', f'robot_file:={path}',
                          '-p', 'feedback_timeout:=0.3', label='fb_params')
    client = ros.parameter_client('/fb_params/cpg_node')
    names = sorted(FEEDBACK_PARAMETERS)
    descriptors = ros.result(client.describe_parameters(names)).descriptors
    for name, descriptor in zip(names, descriptors):
        spec = SPECS[name]
        assert descriptor.type == ParameterType.PARAMETER_DOUBLE and not descriptor.read_only
        (bounds,) = descriptor.floating_point_range
        assert (bounds.from_value, bounds.to_value) == (spec.low, spec.high), name
        assert descriptor.description
    # the map's block gives the defaults; an explicit -p wins over it
    got = ros.get_parameters(client, names)
    assert got == {name: SPECS[name].default for name in names} | {
        'feedback_gravity': 0.5, 'feedback_hold': 0.4, 'feedback_timeout': 0.3}
    assert ros.get_parameters(client, ['phase_reset_gain', 'phase_reset_spread']) == {
        'phase_reset_gain': 0.5, 'phase_reset_spread': 0.3}
    assert ('feedback on joint_states, imu, odom, touchdown/leg_a|leg_b: hold 0.4, gravity 0.5 '
            '(timeout 0.3 s)') \
        in process.stderr
    # the inputs are subscribed, in the node's namespace
    for topic in ('joint_states', 'imu', 'odom'):
        wait_until(lambda: ros.node.count_subscribers(f'/fb_params/{topic}') > 0, TIMEOUT,
                   f'the node on {topic}')
    # out of range or of the wrong type: refused with the reason; in range: taken
    for name, value, words in (('feedback_gravity', 1.5, 'out of range'),
                               ('feedback_hold', 1.6, 'out of range'),
                               ('feedback_timeout', 0.0, 'out of range'),
                               ('feedback_entrainment', 11.0, 'out of range'),
                               ('feedback_hold', math.nan, 'feedback_hold'),
                               ('feedback_placement_speed', 1, 'type')):
        result = ros.set_parameters(client, {name: value})[0]
        assert not result.successful and words in result.reason, (name, result.reason)
    assert ros.set_parameters(client, {'feedback_entrainment': 2.5})[0].successful
    assert ros.get_parameters(client, ['feedback_entrainment', 'feedback_gravity']) == {
        'feedback_entrainment': 2.5, 'feedback_gravity': 0.5}
    wait_until(lambda: 'feedback: entrainment 2.5, hold 0.4, gravity 0.5' in process.stderr,
               TIMEOUT, 'the new gains in the log')
    assert 'Traceback' not in process.stderr


def test_no_robot_map_no_feedback_inputs(ros, launch_node):
    launch_node('--ros-args', '-r', '__ns:=/fb_none', label='fb_none')
    ros.recorder('/fb_none/joint_references').wait_for(1)
    client = ros.parameter_client('/fb_none/cpg_node')
    assert ros.get_parameters(client, ['feedback_gravity']) == {'feedback_gravity': 0.0}
    for topic in ('joint_states', 'imu', 'odom'):
        assert ros.node.count_subscribers(f'/fb_none/{topic}') == 0


# -- the gravity term, staleness, the term at 0: lock-step simulated time ----------------------

def test_gravity_shifts_the_hips_by_k_g_pitch_and_a_stale_imu_switches_it_off(
        ros, launch_node):
    space, k_g, pitch, rate = '/fb_gravity', 0.5, 0.2, 0.4
    commands = ros.recorder(f'{space}/joint_commands')
    references = ros.recorder(f'{space}/joint_references')
    diagnostics = Diagnostics(ros, f'{space}/cpg_node')
    process = launch_node('--ros-args', '-r', f'__ns:={space}',
                          '-p', 'robot_file:=walker_boom',
                          '-p', 'use_sim_time:=true', '-p', f'publish_rate:={RATE_HZ}',
                          '-p', f'feedback_gravity:={k_g}', '-p', 'omega:=3.0',
                          label='fb_gravity')
    imu = ros.publisher(f'{space}/imu', wait=False, msg_type=type(imu_msg(0.0, 0.0)))
    wait_until(lambda: imu.get_subscription_count() > 0, TIMEOUT, 'the node on imu')
    clock = SimClock(ros, commands, references)

    def with_imu(stamp_ns):
        imu.publish(imu_msg(pitch, rate, stamp_ns))

    # until a tick has used a sample (the first ones may precede it), then every tick does
    shifts = [hip_shift(*clock.step(with_imu))]
    wait_until(lambda: shifts.append(hip_shift(*clock.step(with_imu))) or shifts[-1][0] > 0,
               TIMEOUT, 'a tick with the gravity term')
    for _ in range(100):  # a second of the gait
        position, velocity = hip_shift(*clock.step(with_imu))
        assert position == pytest.approx(k_g * pitch, abs=1e-9)
        assert velocity == pytest.approx(k_g * rate, abs=1e-9)
    last_imu_ns = clock.now_ns
    # the imu stops: the term goes off once the last sample is older than feedback_timeout
    # (0.1 s of the gait's clock, the stamps' own), with a WARN and a diagnostics WARN
    while clock.now_ns + STEP_NS - last_imu_ns < 100_000_000:
        assert hip_shift(*clock.step())[0] == pytest.approx(k_g * pitch, abs=1e-9)
    clock.step()  # the sample exactly feedback_timeout old: either (rounding)
    settle(clock.step, 0.0)
    for _ in range(5):
        assert hip_shift(*clock.step()) == (pytest.approx(0.0, abs=1e-9),
                                            pytest.approx(0.0, abs=1e-9))
    wait_until(lambda: clock.step() and 'feedback input imu stale' in process.stderr,
               TIMEOUT, 'the stale WARN')
    line = next(li for li in process.stderr.splitlines() if 'feedback input imu stale' in li)
    assert line.startswith('[WARN]') and 'gravity off until it is fresh' in line
    since = time.monotonic()
    status = wait_until(
        lambda: clock.step() and [s for _, s in diagnostics.statuses(since)
                                  if 'feedback input(s) stale: imu' in s.message],
        TIMEOUT, 'the stale input on /diagnostics')[-1]
    assert status.level == b'\x01' and values(status)['feedback_stale'] == 'imu'
    assert values(status)['feedback_terms'] == 'gravity'
    # fresh again: the term is back (an INFO says so), and the diagnostics no longer warn
    settle(lambda: clock.step(with_imu), k_g * pitch, ticks=10)
    wait_until(lambda: clock.step(with_imu) and 'feedback input imu fresh again'
               in process.stderr, TIMEOUT, 'the INFO of a fresh imu')
    # a status sent before that INFO may still be taken after it on a busy machine; one
    # publisher's statuses arrive in order, so after the first without the warning none has it
    since = time.monotonic()
    received, status = wait_until(lambda: clock.step(with_imu) and [
        (t, s) for t, s in diagnostics.statuses(since) if 'stale' not in s.message], TIMEOUT,
        'a status without the stale input')[0]
    assert values(status)['feedback_stale'] == ''
    wait_until(lambda: clock.step(with_imu) and len(diagnostics.statuses(received)) > 2,
               TIMEOUT, 'statuses after it')
    assert all('stale' not in s.message for _, s in diagnostics.statuses(received))
    # the same node with the term at 0: the map's own equations, imu or not
    client = ros.parameter_client(f'{space}/cpg_node')
    assert ros.set_parameters(client, {'feedback_gravity': 0.0})[0].successful
    settle(lambda: clock.step(with_imu), 0.0)
    for _ in range(20):
        assert hip_shift(*clock.step(with_imu)) == (pytest.approx(0.0, abs=1e-9),
                                                    pytest.approx(0.0, abs=1e-9))
    assert 'Traceback' not in process.stderr


# -- bad and extreme samples: refused, never beyond the limits ---------------------------------

def test_bad_samples_are_refused_and_extreme_feedback_stays_within_the_limits(
        ros, launch_node):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    space = '/fb_extreme'
    commands = ros.recorder(f'{space}/joint_commands')
    references = ros.recorder(f'{space}/joint_references')
    diagnostics = Diagnostics(ros, f'{space}/cpg_node')
    gains = [f'{name}:={SPECS[name].high}' for name in FEEDBACK_PARAMETERS
             if name != 'feedback_timeout']
    process = launch_node('--ros-args', '-r', f'__ns:={space}',
                          '-p', 'robot_file:=walker_boom',
                          '-p', 'omega:=3.0', '-p', 'feedback_timeout:=1.0',
                          *[arg for gain in gains for arg in ('-p', gain)], label='fb_extreme')
    imu = ros.publisher(f'{space}/imu', msg_type=type(imu_msg(0.0, 0.0)))
    joints = ros.publisher(f'{space}/joint_states')
    odom = ros.publisher(f'{space}/odom', Odometry)
    names = ['right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']
    commands.wait_for(1)

    def extreme(k):
        """Publish accepted but extreme samples (stamp 0: the node clock), each sign in turn."""
        sign = 1.0 if (k // 20) % 2 else -1.0
        imu.publish(imu_msg(sign * 3.0, sign * 99.0))
        joints.publish(JointState(name=names, position=[sign * 6.0, -6.0, 0.0] * 2,
                                  velocity=[sign * 99.0, -99.0, 0.0] * 2))
        message = Odometry()
        message.twist.twist.linear.x = sign * 19.9
        odom.publish(message)

    def bad():
        imu.publish(imu_msg(0.1, 0.0, nan=True))
        joints.publish(JointState(name=names, position=[math.nan] * 6, velocity=[0.0] * 6))
        message = Odometry()
        message.twist.twist.linear.x = math.inf
        odom.publish(message)

    since = time.monotonic()
    for k in range(200):  # two seconds: more than a hip period at omega 3 rad/s
        extreme(k)
        if k % 10 == 5:
            bad()
        time.sleep(0.01)
    wait_until(lambda: commands.count() > 300, TIMEOUT, 'three seconds of commands')
    for words in ('imu sample refused, not used by the feedback: imu orientation must be '
                  'finite', 'joint_states sample refused, not used by the feedback: right_hip '
                  'position must be a finite number', 'odom sample refused, not used by the '
                  'feedback: forward speed must be a finite number'):
        wait_until(lambda: words in process.stderr, TIMEOUT, words)
    # (one line a second per topic: until the joint_states refusals' throttle lets it by)
    lacking = JointState(name=names[1:], position=[0.0] * 5, velocity=[0.0] * 5)
    wait_until(lambda: joints.publish(lacking) or "joint_states lacks the hips ['right_hip']"
               in process.stderr, TIMEOUT, 'the refusal of joint_states without a hip',
               poll=0.05)
    refused = [line for line in process.stderr.splitlines() if 'sample refused' in line]
    assert all(line.startswith('[WARN]') for line in refused)
    # throttled (one line a second per topic), the lines held back counted in the next
    assert len(refused) < 3 * 20 and any('more since the last such line' in line
                                         for line in refused)
    status = wait_until(lambda: [s for _, s in diagnostics.statuses(since)
                                 if 'feedback sample was refused' in s.message],
                        TIMEOUT, 'the refusals on /diagnostics')[-1]
    assert status.level >= b'\x01' and int(values(status)['feedback_refused']) >= 20
    check_within_limits(commands.messages(since=since))
    for reference in references.messages(since=since):
        assert np.all(np.isfinite(reference.position)) and np.all(
            np.isfinite(reference.velocity))
    # the extremes took the hips to their limits (the map clamps, it does not refuse)
    hips = np.array([m.position for m in commands.messages(since=since)])[:, HIPS]
    assert np.isclose(hips.max(), UPPER[0]) and np.isclose(hips.min(), LOWER[0])
    assert 'Traceback' not in process.stderr
    assert process.popen.poll() is None
    assert LEAN > 0  # (the walker's map, as written out in test_node_robot)
