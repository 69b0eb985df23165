"""
``cpg_node`` with a robot map, over real DDS: joint_commands and the ros2_control formats.

The node runs with ``robot_file:=walker_boom`` and both controller topics set. The messages are
checked against the walker's map equations written out here (not through the module), the
trajectory's look-ahead against what ``joint_commands`` later publishes at those times (in
lock-step simulated time, so that the node ticks exactly at the trajectory's points), the
limits as refusals of gaits at start-up and at runtime and as saturation of a transient.
"""

import math
import os
import re
import time

from conftest import report
from conftest import TIMEOUT
from conftest import wait_until
from cpg_gait.robot.robot_map import load_robot_map
import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

NAMES = ['right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']
LEAN = math.radians(10.0)
ANKLE = math.radians(45.0)
LOWER = np.radians([-20.0, -150.0, -45.0] * 2)
UPPER = np.radians([100.0, 0.0, 45.0] * 2)
VELOCITY_LIMIT = math.radians(573.0)
FORWARD = 'forward_position_controller/commands'
TRAJECTORY = 'joint_trajectory_controller/joint_trajectory'
POINTS = 10
HORIZON_NS = 100_000_000
RATE_HZ = 50.0


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def by_stamp(messages):
    return {ns(m.header.stamp): m for m in messages}


def walker_equations(theta, dtheta):
    """Return the walker's (positions, velocities) for θ3, θ9, θ12 [rad, rad/s], written out."""
    theta3, theta9, theta12 = theta
    dtheta3, dtheta9, dtheta12 = dtheta
    right_hip, left_hip = theta9 / 2 + LEAN, -theta9 / 2 + LEAN
    right_knee, left_knee = theta12, -theta3
    position = [right_hip, right_knee, None, left_hip, left_knee, None]
    velocity = [dtheta9 / 2, dtheta12, None, -dtheta9 / 2, -dtheta3, None]
    for ankle, hip, knee in ((2, 0, 1), (5, 3, 4)):
        level = -(position[hip] + position[knee])  # the foot level with the ground
        position[ankle] = min(max(level, -ANKLE), ANKLE)
        velocity[ankle] = -(velocity[hip] + velocity[knee]) if abs(level) <= ANKLE else 0.0
    return np.array(position), np.array(velocity)


def launch_walker(ros, launch, namespace, *args, label=None):
    """Start cpg_node with the walker map and both controller topics in ``namespace``."""
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory
    recorders = {
        'references': ros.recorder(f'{namespace}/joint_references'),
        'commands': ros.recorder(f'{namespace}/joint_commands'),
        'forward': ros.recorder(f'{namespace}/{FORWARD}', Float64MultiArray),
        'trajectory': ros.recorder(f'{namespace}/{TRAJECTORY}', JointTrajectory),
    }
    process = launch('--ros-args', '-r', f'__ns:={namespace}', '-p', 'robot_file:=walker_boom',
                     '-p', f'forward_commands_topic:={FORWARD}',
                     '-p', f'trajectory_topic:={TRAJECTORY}', *args,
                     label=label or namespace.strip('/'))
    return process, recorders


@pytest.fixture(scope='class')
def walker(ros, launch_node_class):
    process, recorders = launch_walker(ros, launch_node_class, '/walker', '-p', 'omega:=4.0',
                                       '-p', 'publish_rate:=200.0')
    for recorder in recorders.values():
        recorder.wait_for(1)
    # two seconds at 200 Hz: more than a hip cycle (1.6 s at omega 4 rad/s)
    wait_until(lambda: recorders['commands'].count() >= 400, TIMEOUT, '400 joint_commands')
    return {'process': process, **recorders}


class TestWalker:
    """The walker map at omega 4 rad/s, 200 Hz: names, equations, the three outputs."""

    def test_names_and_order(self, walker):
        commands = walker['commands'].messages()
        assert all(list(m.name) == NAMES for m in commands)
        assert all(len(m.position) == len(m.velocity) == 6 for m in commands)
        assert all(list(m.joint_names) == NAMES for m in walker['trajectory'].messages())
        assert all(len(m.data) == 6 for m in walker['forward'].messages())
        assert 'robot map' in walker['process'].stderr
        # phase resetting expects the walker's touchdowns where its feet land
        assert 'touchdowns expected 0.3316 rad of hip phase after' in walker['process'].stderr

    def test_map_equations_in_the_same_tick(self, walker):
        references = by_stamp(walker['references'].messages())
        commands = walker['commands'].messages()
        paired = [(references[ns(c.header.stamp)], c) for c in commands
                  if ns(c.header.stamp) in references]
        assert len(paired) > 0.9 * len(commands) > 300
        clipped = 0
        for reference, command in paired:
            position, velocity = walker_equations(reference.position, reference.velocity)
            np.testing.assert_allclose(command.position, position, rtol=0, atol=1e-12)
            np.testing.assert_allclose(command.velocity, velocity, rtol=0, atol=1e-12)
            clipped += abs(command.position[2]) == ANKLE
        assert 0 < clipped < len(paired)  # level feet, clipped at mid-swing by design
        positions = np.array([c.position for _, c in paired])
        velocities = np.array([c.velocity for _, c in paired])
        assert np.all(positions >= LOWER) and np.all(positions <= UPPER)
        assert np.all(np.abs(velocities) <= VELOCITY_LIMIT)

    def test_forward_commands_are_the_positions_of_each_tick(self, walker):
        commands = walker['commands'].messages()
        index = {tuple(c.position): k for k, c in enumerate(commands)}
        forward = walker['forward'].messages()
        found = [index.get(tuple(f.data)) for f in forward if tuple(f.data) in index]
        assert len(found) > 0.9 * len(forward)
        steps = np.diff(found)
        # one per tick, in order (a message lost by a starved recorder skips one)
        assert np.all(steps >= 1) and np.mean(steps == 1) > 0.9

    def test_trajectories(self, walker):
        commands = by_stamp(walker['commands'].messages())
        stamps = sorted(commands)
        trajectories = walker['trajectory'].messages()
        for trajectory in trajectories:
            stamp = ns(trajectory.header.stamp)
            if stamp not in commands:
                continue
            # sent in a tick, stamped like its commands; point 0 is that tick's command
            first = trajectory.points[0]
            assert list(first.positions) == list(commands[stamp].position)
            assert list(first.velocities) == list(commands[stamp].velocity)
            times = [ns(p.time_from_start) for p in trajectory.points]
            assert len(times) == POINTS and times[0] == 0 and times[-1] == HORIZON_NS
            assert np.all(np.diff(times) > 0)
            for point in trajectory.points:
                assert np.all(np.array(point.positions) >= LOWER)
                assert np.all(np.array(point.positions) <= UPPER)
                assert len(point.velocities) == 6
        # streamed at trajectory_rate: in the first tick of each 1 / rate period of the clock
        # (checked so that a message lost by a starved recorder cannot fail it)
        period = round(1e9 / RATE_HZ)
        sent = [ns(t.header.stamp) for t in trajectories]
        slots = {}
        for stamp in stamps:
            slots.setdefault(stamp // period, []).append(stamp)
        inside = [s for s in sent if s // period in slots]
        assert len({s // period for s in inside}) == len(inside)  # one per period at most
        for stamp in inside:
            assert stamp <= min(slots[stamp // period]), 'a tick of its period came first'
        covered = [k for k in slots if min(sent) < k * period and (k + 1) * period <= max(sent)]
        with_one = {s // period for s in inside}
        assert len(covered) > 30 and np.mean([k in with_one for k in covered]) > 0.9

    def test_refused_gaits_name_the_joint(self, ros, walker):
        client = ros.parameter_client('/walker/cpg_node')
        for values, words in (({'hip_amplitude': 1.2}, 'right_hip'),
                              ({'omega': 9.0}, 'right_ankle'),
                              ({'omega': 7.0, 'hip_amplitude': 1.03}, 'right_hip')):
            results = ros.set_parameters(client, values, atomic=True)
            assert not results[0].successful, values
            assert 'robot map refuses' in results[0].reason and words in results[0].reason
        assert ros.get_parameters(client, ['omega', 'hip_amplitude']) == {
            'omega': 4.0, 'hip_amplitude': 0.8727}
        assert 'right_ankle would reach' in walker['process'].stderr
        # a gait inside the limits is taken
        assert ros.set_parameters(client, {'omega': 5.0})[0].successful


# -- the look-ahead: the trajectory is the gait's own future -----------------------------------

def test_trajectory_points_are_what_joint_commands_publishes_then(ros, launch_node):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    clock = ros.publisher('/clock', Clock, wait=False)
    process, recorders = launch_walker(ros, launch_node, '/ahead', '-p', 'use_sim_time:=true',
                                       '-p', 'omega:=4.0', '-p', 'publish_rate:=1000.0')
    wait_until(lambda: clock.get_subscription_count() > 0, TIMEOUT, 'cpg_node on /clock')
    for name in ('commands', 'trajectory'):
        recorders[name].wait_for_publisher()
    commands = recorders['commands']
    # Our subscriptions can see the node's publishers before those see them: a tick published
    # then is lost, and a simulated clock that stays put never ticks again. So the clock first
    # walks up to just before the test's times until both topics have delivered.
    primed = []

    def delivered():
        if not primed or time.monotonic() - primed[-1][0] > 0.2:
            # 25 ms steps (a trajectory each, at 50 Hz) from 98 s: below 100 s for 16 s
            stamp_ns = 98 * 1_000_000_000 + len(primed) * 25_000_000
            clock.publish(Clock(clock=Time(sec=stamp_ns // 1_000_000_000,
                                           nanosec=stamp_ns % 1_000_000_000)))
            primed.append((time.monotonic(), stamp_ns))
        return commands.count() and recorders['trajectory'].count()
    wait_until(delivered, TIMEOUT, 'joint_commands and a trajectory on the simulated clock')
    assert primed[-1][1] < 100 * 1_000_000_000  # still before the test's first tick

    def tick_at(stamp_ns):
        """Set the simulated clock to ``stamp_ns``; return the commands of that tick."""
        message = Clock(clock=Time(sec=stamp_ns // 1_000_000_000,
                                   nanosec=stamp_ns % 1_000_000_000))
        sent = []

        def ticked():
            # the same time again is harmless (no tick, or one that integrates nothing);
            # resent in case the first one reached the node before it listened
            if not sent or time.monotonic() - sent[-1] > 0.5:
                clock.publish(message)
                sent.append(time.monotonic())
            return by_stamp(commands.messages()).get(stamp_ns)
        return wait_until(ticked, TIMEOUT, f'joint_commands at {stamp_ns} ns')

    worst = 0.0
    start_ns = 100 * 1_000_000_000
    for lap in range(3):  # three look-aheads, 1.3 s apart: other phases of the gait
        t0 = start_ns + lap * 1_300_000_000
        tick_at(t0)
        trajectory = wait_until(
            lambda: by_stamp(recorders['trajectory'].messages()).get(t0), TIMEOUT,
            'the trajectory of the first tick')
        for point in trajectory.points:
            command = tick_at(t0 + ns(point.time_from_start))
            error = max(np.abs(np.subtract(point.positions, command.position)).max(),
                        np.abs(np.subtract(point.velocities, command.velocity)).max())
            worst = max(worst, error)
    report('trajectory point vs joint_commands at its time (max)', f'{worst:.2e} rad')
    assert worst < 1e-6
    assert process.popen.poll() is None


# -- the limits: saturation of a transient, refusal at start-up --------------------------------

def test_a_transient_beyond_the_limits_is_saturated_with_a_warning(ros, launch_node):
    process, recorders = launch_walker(ros, launch_node, '/kicked', '-p', 'omega:=2.0',
                                       '-p', 'publish_rate:=200.0')
    references, commands = recorders['references'], recorders['commands']
    references.wait_for(1)
    kick = ros.publisher('/kicked/perturbation')
    from sensor_msgs.msg import JointState
    # θ3 (knee of leg A, the left leg) is below 0.15 rad in the second half of the hip
    # cycle: kicked by -0.35 rad, left_knee = -θ3 would be positive, beyond its 0 limit
    # the knee's own saturation: a kick delivered late (loaded machine) misses the knee's
    # window but may still push a level-foot ankle past its clip, which also warns
    knee = re.compile(r"saturated at the robot map's limits: [^\n]*left_knee")

    def window():
        """Return (at the limit, on the way at the velocity limit): commands of the window."""
        # the saturated ticks came before their warning; a loaded machine delivers the
        # commands later than the node's stderr: wait for one stamped after it was read, and
        # for each command's reference, which comes on another topic, maybe later
        warned_ns = time.time_ns()
        wait_until(lambda: ns(commands.last().header.stamp) > warned_ns, TIMEOUT,
                   'the commands up to the warning')
        last_ns = ns(commands.messages()[-1].header.stamp)
        wait_until(lambda: ns(references.last().header.stamp) >= last_ns, TIMEOUT,
                   'the references of the commands received')
        by_ref = by_stamp(references.messages())
        saturated = held = 0
        last = None
        for command in sorted(commands.messages(), key=lambda c: ns(c.header.stamp)):
            position = np.array(command.position)
            assert np.all(position >= LOWER) and np.all(position <= UPPER)
            assert np.all(np.abs(command.velocity) <= VELOCITY_LIMIT)
            # the kick's jump (0.12 rad in 5 ms) reaches the knee at its velocity limit
            # (cpg_gait/robot/slew.py), on the stamps: a command the recorder lost widens
            # the reach
            if last is not None:
                dt = (ns(command.header.stamp) - ns(last.header.stamp)) * 1e-9
                step = np.abs(position - np.array(last.position))
                assert np.all(step <= VELOCITY_LIMIT * dt * (1 + 1e-9) + 1e-12), (step, dt)
            last = command
            reference = by_ref.get(ns(command.header.stamp))
            if reference is not None and -reference.position[0] > 0.0:
                if command.velocity[4] == 0.0:   # at its limit
                    assert position[4] == 0.0
                    saturated += 1
                else:                            # on its way there at the limit
                    assert command.velocity[4] == VELOCITY_LIMIT
                    held += 1
        return saturated, held

    # a kick late in the knee's window (a loaded machine) may miss it: the guard then still
    # holds the kicked knee (and warns), but no reference goes beyond the limit; kick again
    for attempt in range(5):
        wait_until(lambda: references.messages()[-1].position[0] < 0.12, TIMEOUT,
                   'theta3 below 0.12 rad')
        kick.publish(JointState(name=['knee_a'], position=[-0.35]))
        deadline = time.monotonic() + 3.0
        while not knee.search(process.stderr) and time.monotonic() < deadline:
            time.sleep(0.01)
        if knee.search(process.stderr) and sum(window()) > 0:
            break
    assert knee.search(process.stderr), process.stderr
    assert sum(window()) > 0   # the window was seen: at the limit, or on the way at its rate
    warnings = [line for line in process.stderr.splitlines() if 'saturated' in line]
    assert 'left_knee' in warnings[0] and 'WARN' in warnings[0]
    # throttled: THROTTLE_S apart on the node's own log stamps (a kick again adds a line)
    from cpg_gait.ros.port import THROTTLE_S
    stamps = [float(re.search(r'\[(\d+\.\d+)\]', line).group(1)) for line in warnings]
    assert all(b - a >= 0.9 * THROTTLE_S for a, b in zip(stamps, stamps[1:])), warnings


def test_a_kick_reaches_the_commands_at_the_velocity_limits(ros, launch_node):
    """
    A kick moves the oscillators at once; the commands follow it at the map's velocity limit.

    θ9 kicked by 0.3 rad moves both hips by 0.15 rad: 30 rad/s at 200 Hz, three times their
    limit. On the stamps: a command the recorder lost only widens the reach.
    """
    from sensor_msgs.msg import JointState
    process, recorders = launch_walker(ros, launch_node, '/slewed', '-p', 'omega:=2.0',
                                       '-p', 'publish_rate:=200.0')
    references, commands = recorders['references'], recorders['commands']
    references.wait_for(1)
    commands.wait_for(1)
    kick = ros.publisher('/slewed/perturbation')
    by_ref = by_stamp(references.messages())
    sent = []

    def caught_up():
        # a command held at the limit, then one that is the map of its reference again; the
        # kick again after a second without (a publisher matched before the node listened)
        held = [c for c in commands.messages()
                if math.isclose(abs(c.velocity[0]), VELOCITY_LIMIT, rel_tol=1e-12)]
        if not held:
            if not sent or time.monotonic() - sent[-1] > 1.0:
                kick.publish(JointState(name=['hip'], position=[0.3]))
                sent.append(time.monotonic())
            return False
        by_ref.update(by_stamp(references.messages()))
        after = [by_ref.get(ns(c.header.stamp)) and c for c in commands.messages()
                 if ns(c.header.stamp) > ns(held[-1].header.stamp)]
        return any(c and np.allclose(c.position, walker_equations(
            by_ref[ns(c.header.stamp)].position, by_ref[ns(c.header.stamp)].velocity)[0],
            rtol=0, atol=1e-12) for c in after)
    wait_until(caught_up, TIMEOUT, 'the hips held at their limit, then on the map again')
    ordered = sorted(commands.messages(), key=lambda c: ns(c.header.stamp))
    fastest = 0.0
    for last, command in zip(ordered, ordered[1:]):
        dt = (ns(command.header.stamp) - ns(last.header.stamp)) * 1e-9
        step = np.abs(np.subtract(command.position, last.position)).max()
        assert step <= VELOCITY_LIMIT * dt * (1 + 1e-9) + 1e-12, (step, dt)
        fastest = max(fastest, step / dt)
        assert np.all(np.abs(command.velocity) <= VELOCITY_LIMIT)
    assert fastest == pytest.approx(VELOCITY_LIMIT)
    assert re.search(r"saturated at the robot map's limits: [^\n]*_hip", process.stderr)
    assert process.popen.poll() is None


@pytest.mark.parametrize('args, words', [
    (['-p', 'robot_file:=walker_boom', '-p', 'hip_amplitude:=1.2'], 'right_hip'),
    (['-p', 'robot_file:=android'], "no robot map 'android'"),
    (['-p', 'trajectory_topic:=x'], 'needs a robot map'),
    (['-p', 'robot_file:=walker_boom', '-p', 'forward_commands_topic:=a b'], "'a b'"),
    (['-p', 'robot_file:=walker_boom', '-p', 'trajectory_points:=1'], 'trajectory_points'),
    (['-p', 'robot_file:=walker_boom', '-p', 'trajectory_points:=10.0'], 'trajectory_points'),
])
def test_bad_startups_exit_with_one_error_line(launch_node, args, words):
    process = launch_node('--ros-args', *args, label='bad')
    assert process.wait() == 1, process.output
    errors = [line for line in process.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and words in errors[0], process.stderr
    assert 'Traceback' not in process.stderr


@pytest.mark.parametrize('kind', ['fifo', 'bomb', '1.0e+300', '1.0e-320'])
def test_a_fifo_an_alias_bomb_or_absurd_legs_as_robot_file_exit_with_one_error_line(
        launch_node, tmp_path, kind):
    # issue 22 items 4, 5, 10: a FIFO hung start-up until SIGINT; 560 bytes of aliases as a
    # leg length grew RSS past 1 GB while the error message built repr() of the value; a
    # thigh of 1e300 or 1e-320 m passed the loader and ended in a traceback
    path = tmp_path / f'robot.{kind}'
    if kind == 'fifo':
        os.mkfifo(path)
        words = 'not a regular file'
    elif kind.startswith('1.0e'):
        path.write_text(open(load_robot_map('walker_boom').name).read().replace(
            'thigh: 0.45', f'thigh: {kind}'))
        words = 'leg.thigh must be within'
    else:
        width = 9
        parts = ['&a0 [' + ', '.join(['1.0'] * width) + ']']
        parts += [f'&a{k} [' + ', '.join([f'*a{k - 1}'] * width) + ']' for k in range(1, 9)]
        path.write_text(open(load_robot_map('walker_boom').name).read().replace(
            'thigh: 0.45', 'thigh: [' + ', '.join(parts) + ']'))
        words = 'aliases'
    process = launch_node('--ros-args', '-p', f'robot_file:={path}', label='bad')
    try:
        code = process.wait()
    finally:
        if kind == 'fifo':   # never leave a node blocked on the FIFO
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass
    assert code == 1, process.output
    errors = [line for line in process.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and words in errors[0], process.stderr
    assert 'Traceback' not in process.stderr


def test_a_standing_posture_beyond_the_limits_is_refused_at_start_up(launch_node, tmp_path):
    # issue 22 item 11: refused at start-up naming the joint, as a gait is refused
    from cpg_gait.core.network import default_network_path
    import yaml
    data = yaml.safe_load(default_network_path().read_text())
    for osc, value in zip(data['oscillators'], (3.0, 80.0, -3.0)):
        osc['stand'] = value
    path = tmp_path / 'standing.yaml'
    path.write_text(yaml.safe_dump(data))
    process = launch_node('--ros-args', '-p', f'network_file:={path}',
                          '-p', 'robot_file:=walker_boom', label='bad')
    assert process.wait() == 1, process.output
    errors = [line for line in process.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1, process.stderr
    assert 'standing posture' in errors[0] and 'left_hip' in errors[0], process.stderr
    assert 'Traceback' not in process.stderr
