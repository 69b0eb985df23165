"""
``cpg_sim simulate --bag`` and ``cpg_sim walk --bag``: rosbag2 (MCAP) recordings.

Each bag is read back with rosbags' own reader and Jazzy typestore (not the package's
writer) and compared with the same run's CSV or JSON.
"""

import json
import math
from pathlib import Path

from cpg_gait.cli.cpg_sim import main
import numpy as np
import pytest
from test_urdf import Urdf
import yaml

rosbag2 = pytest.importorskip('rosbags.rosbag2')
typesys = pytest.importorskip('rosbags.typesys')

URDF = Path(__file__).resolve().parents[1] / 'config' / 'urdf' / 'walker.urdf'


def read(path):
    """Return ({topic: [(bag time [ns], msg)]}, {topic: connection}) of a bag."""
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    messages, connections = {}, {}
    metadata = yaml.safe_load((Path(path) / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap' and info['version'] == 9
    assert [Path(p).suffix for p in info['relative_file_paths']] == ['.mcap']
    # what Foxglove and rosbag2's MCAP plugin read: the ros2 profile, ros2msg schemas, CDR
    raw = (Path(path) / info['relative_file_paths'][0]).read_bytes()
    assert raw.startswith(b'\x89MCAP0\r\n\x01') and raw[17:25] == b'\x04\x00\x00\x00ros2'
    assert b'\x07\x00\x00\x00ros2msg' in raw and b'\x03\x00\x00\x00cdr' in raw
    with rosbag2.Reader(path) as reader:
        for connection in reader.connections:
            connections[connection.topic] = connection
            messages[connection.topic] = []
        for connection, timestamp, raw in reader.messages():
            messages[connection.topic].append(
                (timestamp, store.deserialize_cdr(raw, connection.msgtype)))
    return messages, connections


def matrix(transform):
    """Return the 4x4 matrix of a geometry_msgs/Transform."""
    q = transform.rotation
    w, x, y, z = q.w, q.x, q.y, q.z
    out = np.eye(4)
    out[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                   [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                   [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    out[:3, 3] = [transform.translation.x, transform.translation.y, transform.translation.z]
    return out


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def check_jazzy(connections, types):
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    assert {t: c.msgtype for t, c in connections.items()} == types
    for connection in connections.values():
        # the bag carries the Jazzy definition (Foxglove decodes with it) and its type hash
        assert connection.msgdef.data
        assert connection.digest == store.hash_rihs01(connection.msgtype)


def test_simulate_bag_holds_the_csv_run(tmp_path):
    csv, bag = tmp_path / 'run.csv', tmp_path / 'run_bag'
    assert main(['simulate', '--duration', '6.3', '--sample', '0.005', '--csv', str(csv),
                 '--bag', str(bag)]) == 0
    rows = np.genfromtxt(csv, delimiter=',', names=True)
    messages, connections = read(bag)
    check_jazzy(connections, {'/joint_references': 'sensor_msgs/msg/JointState',
                              '/gait_phase': 'std_msgs/msg/Float64'})
    refs, phases = messages['/joint_references'], messages['/gait_phase']
    assert len(refs) == len(phases) == len(rows)
    expected_ns = np.round(rows['t'] * 1e9).astype(np.int64)
    np.testing.assert_array_equal([t for t, _ in refs], expected_ns)
    np.testing.assert_array_equal([stamp_ns(m) for _, m in refs], expected_ns)
    np.testing.assert_array_equal([t for t, _ in phases], expected_ns)
    assert all(list(m.name) == ['knee_a', 'hip', 'knee_b'] for _, m in refs)
    position = np.array([m.position for _, m in refs])
    velocity = np.array([m.velocity for _, m in refs])
    for k, name in enumerate(('theta3', 'theta9', 'theta12')):
        # the CSV has 9 significant digits, the bag doubles
        np.testing.assert_allclose(position[:, k], rows[name], rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(velocity[:, k], rows['d' + name], rtol=1e-8, atol=1e-9)
    # the phase is the hip's own: in [0, 2 pi), turning at omega (1 rad/s here) on the cycle
    phase = np.array([m.data for _, m in phases])
    assert np.all((phase >= 0.0) & (phase < 2 * math.pi))
    turned = np.unwrap(phase)
    rate = (turned[-1] - turned[0]) / (rows['t'][-1] - rows['t'][0])
    assert rate == pytest.approx(1.0, rel=0.05)
    # phase 0 is the hip's extreme (theta9 at its peak, its velocity 0), 3 pi / 2 its upward
    # zero crossing, as cpg_node's gait_phase
    hip, hip_rate = rows['theta9'], rows['dtheta9']
    peaks = np.flatnonzero((hip_rate[:-1] > 0) & (hip_rate[1:] <= 0))
    ups = np.flatnonzero((hip[:-1] < 0) & (hip[1:] >= 0))
    assert peaks.size and ups.size
    for i in peaks:
        assert min(phase[i], 2 * math.pi - phase[i]) < 0.02
    np.testing.assert_allclose(phase[ups], 1.5 * math.pi, atol=0.02)


def test_simulate_needs_an_output_and_refuses_an_existing_bag(tmp_path, capsys):
    assert main(['simulate', '--duration', '1']) == 2
    assert '--csv' in capsys.readouterr().err
    (tmp_path / 'taken').mkdir()
    assert main(['simulate', '--duration', '1', '--bag', str(tmp_path / 'taken')]) == 2
    err = capsys.readouterr().err
    assert 'exists' in err and len(err.strip().splitlines()) == 1


def test_simulate_bag_alone(tmp_path):
    assert main(['simulate', '--duration', '0.5', '--bag', str(tmp_path / 'only')]) == 0
    messages, _ = read(tmp_path / 'only')
    assert len(messages['/joint_references']) == 51


@pytest.mark.slow
def test_walk_bag_holds_the_json_run(tmp_path):
    pytest.importorskip('mujoco')
    summary_path, bag = tmp_path / 'walk.json', tmp_path / 'walk_bag'
    duration = 2.0
    assert main(['walk', '--mode', 'boom', '--duration', str(duration), '--json',
                 str(summary_path), '--bag', str(bag)]) == 0
    summary = json.loads(summary_path.read_text())
    messages, connections = read(bag)
    check_jazzy(connections, {
        '/clock': 'rosgraph_msgs/msg/Clock', '/joint_states': 'sensor_msgs/msg/JointState',
        '/joint_commands': 'sensor_msgs/msg/JointState', '/odom': 'nav_msgs/msg/Odometry',
        '/tf': 'tf2_msgs/msg/TFMessage', '/robot_description': 'std_msgs/msg/String'})
    # robot_description: the shipped URDF once, offered latched as walker_sim does
    (description,) = messages['/robot_description']
    assert description[1].data == URDF.read_text()
    (qos,) = connections['/robot_description'].ext.offered_qos_profiles
    assert qos.durability.name == 'TRANSIENT_LOCAL'
    # /clock: every 1 ms step from 0 to the end, the bag's time its own
    clock = messages['/clock']
    assert len(clock) == round(duration / 1e-3) + 1
    assert all(t == m.clock.sec * 1_000_000_000 + m.clock.nanosec for t, m in clock)
    assert clock[-1][0] == round(duration * 1e9)
    odom = messages['/odom']
    states, commands, tf = (messages[t] for t in ('/joint_states', '/joint_commands', '/tf'))
    assert len(odom) == len(states) == len(commands) == len(tf) == round(duration / 0.005) + 1
    for topic in (odom, states, commands):
        assert all(t == stamp_ns(m) for t, m in topic)
    # the JSON's distance and speed from the odometry
    x = np.array([m.pose.pose.position.x for _, m in odom])
    t = np.array([stamp_ns(m) for _, m in odom]) * 1e-9
    assert x[-1] - x[0] == pytest.approx(summary['distance_m'], abs=1e-9)
    half = int(np.flatnonzero(np.isclose(t, duration / 2))[0])
    speed = (x[-1] - x[half]) / (t[-1] - t[half])
    assert speed == pytest.approx(summary['speed_mps'], rel=1e-9)
    assert summary['distance_m'] > 0.3  # it walked
    # /tf: the torso in odom (the odometry's pose), then the legs as robot_state_publisher
    # would send them: the URDF's kinematics at the measured joint angles
    urdf = Urdf(URDF.read_text())
    worst = 0.0
    for (_, frame), (_, o), (_, state) in zip(tf, odom, states):
        torso, *legs = frame.transforms
        assert (torso.header.frame_id, torso.child_frame_id) == ('odom', 'torso')
        assert torso.transform.translation.x == o.pose.pose.position.x
        assert torso.transform.translation.z == o.pose.pose.position.z
        assert torso.transform.rotation.y == o.pose.pose.orientation.y
        world = {'odom': np.eye(4)}
        for transform in frame.transforms:
            world[transform.child_frame_id] = world[transform.header.frame_id] @ matrix(
                transform.transform)
        assert sorted(world) == sorted(['odom'] + list(urdf.links))
        expected = urdf.link_poses(world['torso'], dict(zip(state.name, state.position)))
        for link, pose in expected.items():
            worst = max(worst, float(np.abs(world[link] - pose).max()))
    assert worst < 1e-6, worst
    # joints: the robot map's names; measured states follow the commands within a few deg
    from cpg_gait.robot.robot_map import load_robot_map
    robot = load_robot_map('walker_boom')
    assert all(tuple(m.name) == robot.joint_names for _, m in states + commands)
    q = np.array([m.position for _, m in states])
    q_ref = np.array([m.position for _, m in commands])
    assert np.all(q_ref >= robot.lower - 1e-12) and np.all(q_ref <= robot.upper + 1e-12)
    hips_knees = [i for i, n in enumerate(robot.joint_names) if not n.endswith('ankle')]
    settled = t > 1.0
    rms = np.sqrt(np.mean((q[settled][:, hips_knees] - q_ref[settled][:, hips_knees]) ** 2))
    assert math.degrees(rms) < 10.0
    effort = np.array([m.effort for _, m in states])
    gear = np.array([100.0, 50.0, 20.0, 100.0, 50.0, 20.0])
    assert np.all(np.abs(effort) <= gear + 1e-9)
