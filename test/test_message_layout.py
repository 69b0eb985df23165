"""Messages packed in place deserialize to the messages rclpy would have serialized."""

import math
import random

from cpg_gait.ros.message_layout import float64_array_layout
from cpg_gait.ros.message_layout import float64_layout
from cpg_gait.ros.message_layout import joint_state_layout
from cpg_gait.ros.message_layout import MessageLayout
import pytest
from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray

NAMES = ['right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']


def values(rng, n):
    return [rng.uniform(-4.0, 4.0) for _ in range(n)]


@pytest.mark.parametrize('names', [NAMES, ['knee_a', 'hip', 'knee_b'], ['j']])
def test_joint_state_bytes_are_the_message(names):
    rng = random.Random(len(names))
    layout = joint_state_layout(names)
    for _ in range(50):
        stamp = (rng.randrange(0, 2**31), rng.randrange(0, 10**9))
        position, velocity = values(rng, len(names)), values(rng, len(names))
        data = layout.pack(stamp, position, velocity)
        msg = deserialize_message(data, JointState)
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == stamp
        assert msg.header.frame_id == ''
        assert list(msg.name) == names
        assert list(msg.position) == position and list(msg.velocity) == velocity
        assert list(msg.effort) == []
        expected = JointState(name=names, position=position, velocity=velocity)
        expected.header.stamp.sec, expected.header.stamp.nanosec = stamp
        assert len(data) == len(serialize_message(expected))


def test_a_layout_keeps_no_value_of_an_earlier_pack():
    layout = joint_state_layout(NAMES)
    layout.pack((1, 2), [9.0] * 6, [8.0] * 6)
    msg = deserialize_message(layout.pack((3, 4), [0.5] * 6, [-0.5] * 6), JointState)
    assert list(msg.position) == [0.5] * 6 and list(msg.velocity) == [-0.5] * 6


def test_float64_array_and_float64_bytes_are_the_messages():
    rng = random.Random(7)
    array, scalar = float64_array_layout(6), float64_layout()
    for _ in range(50):
        data = values(rng, 6)
        assert list(deserialize_message(array.pack(data), Float64MultiArray).data) == data
        assert deserialize_message(scalar.pack(data[:1]), Float64).data == data[0]
    assert deserialize_message(scalar.pack((math.pi,)), Float64).data == math.pi


def test_a_slot_the_template_does_not_hold_exactly_once_is_refused():
    with pytest.raises(ValueError, match='not found exactly once'):
        MessageLayout(Float64MultiArray(data=[1.0, 2.0]), [('2d', [1.0, 3.0])])
    with pytest.raises(ValueError, match='not found exactly once'):
        MessageLayout(Float64MultiArray(data=[1.0, 1.0]), [('d', [1.0])])
