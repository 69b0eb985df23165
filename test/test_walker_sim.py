"""``walker_sim`` over real DDS: clock, measured joints, touchdowns, odometry, clean exit."""

import math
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
    robot = load_robot_map('walker')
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
    # at half real time: the loop's commands must keep up with the simulated clock, and a
    # loaded CI machine starved both nodes at real time (the body fell behind, walked back)
    walker = launch_node('--ros-args', '-p', 'mode:=boom', '-p', 'real_time_factor:=0.5',
                         executable=WALKER_SIM, label='walker_sim')
    cpg = launch_node('--ros-args', '-p', 'robot_file:=walker', '-p',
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
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(first) + 6.0, 4 * TIMEOUT,
               '6 s of simulated walking')
    last = odom.messages()[-1]
    advance = last.pose.pose.position.x - first.pose.pose.position.x
    elapsed = stamp(last) - stamp(first)
    predicted = 2 * 0.95 * math.sin(math.radians(20.0)) * 3.0 / math.pi  # m/s
    report('walker_sim loop over DDS: torso speed, stood then walked on ~/walk',
           f'{advance / elapsed:.3f} m/s ({100 * advance / elapsed / predicted:.0f} % of '
           f'the predicted {predicted:.3f})')
    assert advance > 0.4 * predicted * elapsed, (advance, elapsed)
    assert last.pose.pose.position.z > 1.0  # walking, not sitting
    cpg.check_clean_exit(cpg.stop())
    walker.check_clean_exit(walker.stop())
