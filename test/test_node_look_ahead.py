"""
Trajectory look-aheads that the ticks cannot afford, and the look-ahead off the tick (issue 22).

Item 14: in-range trajectory settings (1000 points over 2 s at 50 Hz; 10-point trajectories at
2000 Hz) collapsed the achieved rate without a word, because each look-ahead ran in the
publishing tick. They are refused at start-up (or warned of), a publish_rate that would make
them unaffordable is refused, and the look-ahead runs in a thread of its own.
"""

from conftest import TIMEOUT, wait_until
from cpg_gait.ros.look_ahead import look_ahead_words
import pytest

pytestmark = pytest.mark.ros

TRAJECTORY = 'joint_trajectory_controller/joint_trajectory'


def robot_args(points, horizon, rate, *more):
    return ['-p', 'robot_file:=walker_boom', '-p', f'trajectory_topic:={TRAJECTORY}',
            '-p', f'trajectory_points:={points}', '-p', f'trajectory_horizon:={horizon}',
            '-p', f'trajectory_rate:={rate}', *more]


@pytest.mark.parametrize('points, horizon, rate, publish_rate', [
    (1000, 2.0, 50.0, 100.0),     # 63 of 100 Hz, one trajectory 16.9 ms
    (10, 0.1, 2000.0, 2000.0),    # 67 of 2000 Hz
])
def test_unaffordable_trajectory_settings_are_refused_at_start_up(
        launch_node, points, horizon, rate, publish_rate):
    process = launch_node('--ros-args', *robot_args(points, horizon, rate, '-p',
                                                    f'publish_rate:={publish_rate}'))
    assert process.wait() == 1
    errors = [line for line in process.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and 'cannot be afforded' in errors[0], process.stderr
    assert f'{points}-point trajectories over {horizon:g} s' in errors[0]
    assert 'Traceback' not in process.stderr


def test_a_costly_look_ahead_is_warned_of_once_and_published(ros, launch_node):
    from trajectory_msgs.msg import JointTrajectory
    share, refusal, warning = look_ahead_words(1000, 0.1, 20.0)
    assert refusal is None and warning is not None
    trajectories = ros.recorder(f'/costly/{TRAJECTORY}', JointTrajectory)
    process = launch_node('--ros-args', '-r', '__ns:=/costly', *robot_args(1000, 0.1, 20.0))
    trajectories.wait_for(2)
    assert len(trajectories.last().points) == 1000
    lines = [line for line in process.stderr.splitlines() if 'trajectory settings' in line]
    assert len(lines) == 1 and 'WARN' in lines[0], process.stderr
    process.check_clean_exit(process.stop())


def test_a_publish_rate_that_makes_the_look_ahead_unaffordable_is_refused(ros, launch_node):
    # trajectory_rate 2000 is fine at publish_rate 100 (one trajectory a tick at most)
    process = launch_node('--ros-args', '-r', '__ns:=/fast_rate', *robot_args(10, 0.1, 2000.0))
    client = ros.parameter_client('/fast_rate/cpg_node')
    (result,) = ros.set_parameters(client, {'publish_rate': 2000.0})
    assert not result.successful
    assert 'more than the 50 % the ticks can spare' in result.reason, result.reason
    (result,) = ros.set_parameters(client, {'publish_rate': 200.0})
    assert result.successful, result.reason
    assert 'Traceback' not in process.stderr
    process.check_clean_exit(process.stop())


def test_the_tick_hands_the_look_ahead_over_and_does_not_wait_for_it(ros):
    # the node in this process, ticked by hand: with the node's lock held by this thread, a
    # tick that is due a trajectory returns before the trajectory is computed (the look-ahead
    # takes the lock only to map and publish); it was filled in the tick before
    from cpg_gait.ros.node import CpgNode
    from rclpy.parameter import Parameter
    node = CpgNode(context=ros.context, namespace='/by_hand', parameter_overrides=[
        Parameter('robot_file', value='walker_boom'),
        Parameter('trajectory_topic', value=TRAJECTORY),
        Parameter('trajectory_points', value=100)])
    try:
        robot = node._robot
        robot.start()
        msg = robot._trajectory_msg
        with node._lock:
            node._tick()
            assert node._ticks == 1
            assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
        wait_until(lambda: msg.header.stamp.sec > 0, TIMEOUT, 'the look-ahead published')
        assert robot._look_ahead.error is None
    finally:
        node.destroy_node()
