"""``walker_sim`` over real DDS: clock, measured joints, touchdowns, odometry, clean exit."""

import math
import os
from pathlib import Path
import sys
import threading

from conftest import report
from conftest import TIMEOUT, wait_until
from cpg_gait.core.network import config_dir, load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.robot_map import load_robot_map
import numpy as np
import pytest
from test_node_skill import call_walk

pytest.importorskip('mujoco')
pytestmark = [pytest.mark.ros, pytest.mark.slow]

WALKER_SIM = Path(sys.executable).parent / 'walker_sim'


def stance_command():
    """Return the walker's joint command at the walking preset's double support."""
    gen = PatternGenerator(load_network(config_dir() / 'hip_knee_walk.yaml'), omega=3.0,
                           hip_amplitude=30.0)
    robot = load_robot_map('walker_boom')
    theta, dtheta = gen.state_in('rad')
    q, _ = robot.map(theta, dtheta)
    return robot.joint_names, q


def stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def command_msg(names, q):
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in q]
    msg.velocity = [0.0] * len(q)
    return msg


def test_walker_sim_stands_on_the_commands_and_reports_over_dds(ros, launch_node):
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Bool
    clock = ros.recorder('/clock', Clock)
    states = ros.recorder('joint_states')
    odom = ros.recorder('odom', Odometry)
    touch_a = ros.recorder('touchdown/leg_a', Bool)
    touch_b = ros.recorder('touchdown/leg_b', Bool)
    node = launch_node('--ros-args', '-p', 'mode:=boom', '-p', 'real_time_factor:=1.0',
                       executable=WALKER_SIM, label='walker_sim')
    clock.wait_for(10)  # time runs before any command
    assert states.count() == 0
    names, q = stance_command()
    pub = ros.publisher('joint_commands')
    stop = threading.Event()

    def publish():
        while not stop.wait(0.01):
            pub.publish(command_msg(names, q))
    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        start = stamp(states.wait_for(1)[1])
        wait_until(lambda: stamp(states.messages()[-1]) > start + 1.5, 2 * TIMEOUT,
                   '1.5 s of simulated time')
    finally:
        stop.set()
        thread.join(5.0)
    last = states.messages()[-1]
    assert list(last.name) == list(names)
    measured = np.array(last.position)
    hips_knees = [i for i, n in enumerate(names) if not n.endswith('ankle')]
    np.testing.assert_allclose(measured[hips_knees], q[hips_knees], atol=math.radians(6.0))
    assert all(np.isfinite(last.velocity)) and len(last.effort) == len(names)
    # it stands on its feet in the boom: torso near standing height, a foot loaded
    pose = odom.messages()[-1].pose.pose
    assert 1.1 < pose.position.z < 1.35
    assert touch_a.messages()[-1].data or touch_b.messages()[-1].data
    times = [m.clock.sec + m.clock.nanosec * 1e-9 for m in clock.messages()]
    assert np.all(np.diff(times) > 0)
    node.check_clean_exit(node.stop())


def test_walker_sim_publishes_the_torso_imu_with_the_states(ros, launch_node):
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Imu
    imu = ros.recorder('imu', Imu)
    odom = ros.recorder('odom', Odometry)
    states = ros.recorder('joint_states')
    node = launch_node('--ros-args', '-p', 'mode:=boom', executable=WALKER_SIM,
                       label='walker_sim')
    names, q = stance_command()
    pub = ros.publisher('joint_commands')
    stop = threading.Event()

    def publish():
        while not stop.wait(0.01):
            pub.publish(command_msg(names, q))
    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        start = stamp(imu.wait_for(1)[1])
        wait_until(lambda: odom.count() and imu.count() and states.count() and min(
            stamp(r.last()) for r in (imu, odom, states)) > start + 1.0, 2 * TIMEOUT,
            '1 s of simulated time on imu, odom and joint_states')
    finally:
        stop.set()
        thread.join(5.0)
    by_time = {stamp(m): m for m in odom.messages()}
    state_times = {stamp(m) for m in states.messages()}
    pairs = [(m, by_time[stamp(m)]) for m in imu.messages() if stamp(m) in by_time]
    assert len(pairs) >= 100  # 1 s at the default 200 Hz: one imu with each odom
    assert {stamp(m) for m, _ in pairs} <= state_times
    gravity = []
    for m, o in pairs:
        assert m.header.frame_id == 'torso'
        # the orientation is odom's (a rotation about +y, + forward), the rate odom's too
        assert (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w) == (
            o.pose.pose.orientation.x, o.pose.pose.orientation.y, o.pose.pose.orientation.z,
            o.pose.pose.orientation.w)
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == (
            0.0, o.twist.twist.angular.y, 0.0)
        a = m.linear_acceleration
        pitch = 2.0 * math.atan2(m.orientation.y, m.orientation.w)
        # the specific force in the torso's frame, turned into the world's
        gravity.append((math.cos(pitch) * a.x + math.sin(pitch) * a.z, a.y,
                        -math.sin(pitch) * a.x + math.cos(pitch) * a.z))
        assert all(math.isfinite(v) for v in (a.x, a.y, a.z))
    # standing in the boom: on average it reads gravity, +9.81 m/s² up, as a real IMU does
    mean = np.mean(gravity[len(gravity) // 2:], axis=0)
    assert abs(mean[2] - 9.81) < 0.5 and abs(mean[0]) < 0.5 and mean[1] == 0.0, mean
    node.check_clean_exit(node.stop())


def test_walker_sim_latches_the_urdf_on_robot_description(ros, launch_node):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String
    from test_urdf import SHIPPED
    node = launch_node(executable=WALKER_SIM, label='walker_sim')
    from rosgraph_msgs.msg import Clock
    clock = ros.recorder('/clock', Clock)
    clock.wait_for(1)  # the node is up and has published its description already
    received = []
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # a late subscriber (as robot_state_publisher started after it) still gets it
    sub = ros.node.create_subscription(String, 'robot_description', received.append, latched)
    try:
        wait_until(lambda: received, TIMEOUT, 'the latched robot_description')
    finally:
        ros.node.destroy_subscription(sub)
    assert received[0].data == SHIPPED.read_text()
    node.check_clean_exit(node.stop())


def test_walker_sim_refuses_bad_commands_and_a_bad_mode(ros, launch_node):
    node = launch_node('--ros-args', '-p', 'mode:=flying', executable=WALKER_SIM,
                       label='walker_sim_bad')
    assert node.wait() == 1
    assert 'mode' in node.output
    node = launch_node(executable=WALKER_SIM, label='walker_sim')
    states = ros.recorder('joint_states')
    pub = ros.publisher('joint_commands')
    names, q = stance_command()
    wrong = list(names)[::-1]
    nan = np.array(q)
    nan[0] = math.nan

    def refused():  # until the node has both matched the publisher and refused
        pub.publish(command_msg(wrong, q))
        pub.publish(command_msg(names, nan))
        return 'refused' in node.output
    # (a subscriber matched at once may be the previous test's walker_sim, just gone)
    wait_until(refused, TIMEOUT, 'a refusal in the log', poll=0.01)
    assert states.count() == 0  # no valid command: the walker never started
    node.check_clean_exit(node.stop())


def test_cpg_node_and_walker_sim_close_the_loop_over_dds(ros, launch_node):
    from nav_msgs.msg import Odometry
    odom = ros.recorder('odom', Odometry)
    # at a quarter of real time, as the free walker below: the loop's commands must keep up
    # with the simulated clock; a loaded machine starved both nodes at real time (the body
    # fell behind, walked back), and at half (0.12 m in 6 s beside four busy loops and another
    # suite)
    walker = launch_node('--ros-args', '-p', 'mode:=boom', '-p', 'real_time_factor:=0.25',
                         executable=WALKER_SIM, label='walker_sim')
    cpg = launch_node('--ros-args', '-p', 'robot_file:=walker_boom', '-p',
                      f'network_file:={config_dir() / "hip_knee_walk.yaml"}', '-p',
                      'use_sim_time:=true', '-p', 'omega:=3.0', '-p', 'hip_amplitude:=0.6981',
                      '-p', 'publish_rate:=1000.0', '-p', 'start_walking:=false',
                      label='cpg_node')
    # As a robot starts: the body is put down at the first command's pose, the standing
    # posture (both feet down; a gait's pose at a random phase often has one foot in the
    # air), and walks on ~/walk; the skill blends from the stand into the gait.
    start = odom.wait_for(1, timeout=2 * TIMEOUT)[1]
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(start) + 1.0, 4 * TIMEOUT,
               '1 s of standing')
    _, response = call_walk(ros, '', True)
    assert response.success, response.message
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(start) + 4.0, 4 * TIMEOUT,
               '3 s of start-up')
    first = odom.messages()[-1]
    # simulated time: four busy loops beside the two nodes slowed the loop to about a tenth
    # of real time, so the wall-clock bound is only there to end a dead loop
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(first) + 6.0, 10 * TIMEOUT,
               '6 s of simulated walking')
    last = odom.messages()[-1]
    advance = last.pose.pose.position.x - first.pose.pose.position.x
    elapsed = stamp(last) - stamp(first)
    predicted = 2 * 0.95 * math.sin(math.radians(20.0)) * 3.0 / math.pi  # m/s
    report('walker_sim loop over DDS: torso speed, stood then walked on ~/walk',
           f'{advance / elapsed:.3f} m/s ({100 * advance / elapsed / predicted:.0f} % of '
           f'the predicted {predicted:.3f})')
    assert advance > 0.5, (advance, elapsed)   # forward, more than a step; speed: report
    assert last.pose.pose.position.z > 1.0  # walking, not sitting
    cpg.check_clean_exit(cpg.stop())
    walker.check_clean_exit(walker.stop())


def test_the_free_walker_over_dds_stands_for_its_sensors_then_steps(ros, launch_node):
    """
    ``cpg_node -p robot_file:=walker -p use_sim_time:=true`` beside ``walker_sim`` free.

    No other parameter: the map names the gait, the network and the feedback. The node
    stands until its feedback inputs are fresh, then walks forward; the body's touchdowns
    alternate and end the swings (phase resets), and both nodes exit 0 on SIGINT. Distances
    and speeds are the bench's (bench_free_dds.py: 22.5-23.4 m in 60 s at real time), not
    this test's.
    """
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Bool
    odom = ros.recorder('odom', Odometry)
    touch = {leg: ros.recorder(f'touchdown/{leg}', Bool) for leg in ('leg_a', 'leg_b')}
    # a quarter of real time: the loop's commands keep up with the clock on a busy machine
    walker = launch_node('--ros-args', '-p', 'mode:=free', '-p', 'real_time_factor:=0.25',
                         executable=WALKER_SIM, label='walker_sim')
    cpg = launch_node('--ros-args', '-p', 'robot_file:=walker', '-p', 'use_sim_time:=true',
                      label='cpg_node')
    wait_until(lambda: 'feedback inputs fresh: starting to walk' in cpg.stderr, 8 * TIMEOUT,
               'the walk on fresh feedback inputs')
    assert 'standing until the feedback inputs are fresh' in cpg.stderr
    started = odom.messages()[-1]
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(started) + 4.0, 10 * TIMEOUT,
               '4 s of simulated walking')
    walked = [m for m in odom.messages() if stamp(started) <= stamp(m) <= stamp(started) + 4.0]
    advance = walked[-1].pose.pose.position.x - walked[0].pose.pose.position.x
    for leg in ('leg_a', 'leg_b'):   # each foot lifted and landed again
        states = [m.data for m in touch[leg].messages()]
        assert sum(1 for a, b in zip(states, states[1:]) if b and not a) >= 2, leg
    assert 'touchdown leg_a: phase moved' in cpg.stderr
    assert advance > 0.5   # it walks: about 1.5 m in 4 s
    report('free walker over DDS (real-time factor 0.25): first 4 s of walking',
           f'{advance:.2f} m')
    cpg.check_clean_exit(cpg.stop())
    walker.check_clean_exit(walker.stop())


def test_cpg_node_takes_walker_sims_imu_odom_and_joint_states_as_feedback(ros, launch_node):
    from test_node_skill import Diagnostics, values
    diagnostics = Diagnostics(ros, '/cpg_node')
    walker = launch_node('--ros-args', '-p', 'mode:=boom', '-p', 'real_time_factor:=0.5',
                         executable=WALKER_SIM, label='walker_sim')
    # the walker map's own gains (a term on each input, the touchdowns' gate too); a timeout
    # that a loaded machine's delivery keeps within
    cpg = launch_node('--ros-args', '-p', 'robot_file:=walker', '-p', 'use_sim_time:=true',
                      '-p', 'feedback_timeout:=0.5', label='cpg_node')
    terms = {'entrainment', 'hold', 'gravity', 'placement_offset', 'placement_speed',
             'speed_integral', 'liftoff_blend'}
    status = diagnostics.wait_for(
        lambda s: set(values(s).get('feedback_terms', '').split(',')) == terms
        and values(s)['feedback_stale'] == '', 'a status with every input fresh',
        timeout=4 * TIMEOUT)
    assert values(status)['feedback_refused'] == '0' and 'stale' not in status.message
    for topic in ('joint_states', 'imu', 'odom'):  # missing until the body started
        assert f'feedback input {topic} fresh again' in cpg.stderr, cpg.stderr
    assert 'sample refused' not in cpg.stderr
    cpg.check_clean_exit(cpg.stop())
    walker.check_clean_exit(walker.stop())


@pytest.mark.parametrize('kind', ['fifo', 'dev_zero', 'gains_list'])
def test_a_bad_controller_file_exits_with_one_error_line(launch_node, tmp_path, kind):
    # issue 22 item 6: a FIFO hung walker_sim (deaf to SIGINT and SIGTERM then), /dev/zero
    # was read into a MemoryError, gains given as a list ended in a traceback
    path = tmp_path / 'controller.yaml'
    if kind == 'fifo':
        os.mkfifo(path)
    elif kind == 'dev_zero':
        path = Path('/dev/zero')
    else:
        path.write_text('gains: [600.0, 40.0]\n')
    process = launch_node('--ros-args', '-p', f'controller_file:={path}',
                          executable=WALKER_SIM, label='walker_sim')
    try:
        code = process.wait()
    finally:
        if kind == 'fifo':
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass
    assert code == 1, process.output
    errors = [line for line in process.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1, process.stderr
    assert 'controller file' in errors[0] or 'gains' in errors[0], process.stderr
    assert 'Traceback' not in process.stderr


def test_out_of_range_commands_are_clipped_with_a_warning(ros, launch_node):
    # issue 22 item 17: positions of +-1e308 were clipped without a word, velocities of
    # +-1e308 taken (numpy printed an overflow RuntimeWarning)
    node = launch_node(executable=WALKER_SIM, label='walker_sim')
    states = ros.recorder('joint_states')
    pub = ros.publisher('joint_commands')
    names, q = stance_command()
    huge = np.array(q)
    huge[0] = 1e308
    msg = command_msg(names, huge)
    msg.velocity = [-1e308] + [0.0] * (len(q) - 1)

    def sent_and_clipped():   # published until walker_sim has discovered the publisher
        pub.publish(msg)
        return 'clipped' in node.stderr
    wait_until(sent_and_clipped, TIMEOUT, 'a WARN that the command was clipped')
    states.wait_for(2)
    warnings = [line for line in node.stderr.splitlines() if 'clipped' in line]
    assert 'WARN' in warnings[0] and names[0] in warnings[0] and '1e+308' in warnings[0]
    assert len(warnings) <= 2  # throttled
    last = states.last()
    assert np.all(np.isfinite(last.position)) and np.all(np.isfinite(last.velocity))
    assert 'RuntimeWarning' not in node.stderr and 'overflow' not in node.stderr
    node.check_clean_exit(node.stop())


def test_a_second_walker_sim_exits_and_another_clock_source_is_reported(ros, launch_node):
    # issue 22 item 9: two walker_sim nodes ran side by side without a word; cpg_node's
    # output jumped as /clock went back and forth
    from rosgraph_msgs.msg import Clock
    first = launch_node(executable=WALKER_SIM, label='walker_sim_first')
    ros.recorder('/clock', Clock).wait_for(1)
    second = launch_node(executable=WALKER_SIM, label='walker_sim_second')
    assert second.wait() == 1, second.output
    errors = [line for line in second.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and 'another node named /walker_sim is running' in errors[0], \
        second.stderr
    assert 'Traceback' not in second.stderr
    # another simulation under another name: both run, the first says so once
    other = launch_node('--ros-args', '-r', '__node:=walker_sim_b', executable=WALKER_SIM,
                        label='walker_sim_other')
    wait_until(lambda: 'other publishers' in first.stderr, TIMEOUT,
               'a WARN about another /clock source')
    line = [x for x in first.stderr.splitlines() if 'other publishers' in x][0]
    assert 'WARN' in line and '/walker_sim_b' in line
    other.check_clean_exit(other.stop())
    assert first.popen.poll() is None  # the first goes on
    first.check_clean_exit(first.stop())
