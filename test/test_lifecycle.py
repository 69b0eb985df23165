"""
``cpg_node --lifecycle`` over real DDS, driven through lifecycle_msgs as a manager would.

The node starts unconfigured and silent; configure loads the network and the robot map and
checks the gait (a refusal fails the transition and says why in the log); activate publishes;
deactivate stands smoothly and then stops; cleanup and shutdown; SIGINT exits 0 in any state.
"""

import math
import signal
import time

from conftest import TIMEOUT, wait_until
from cpg_gait.core.network import load_network, unit_factor
from cpg_gait.robot.posture import stand_posture
import numpy as np
import pytest

pytestmark = pytest.mark.ros

#: How long [s] a node that should be silent is watched for a message (an observation
#: window, not a bound on anything the node does).
SILENCE_S = 0.5


class Manager:
    """A lifecycle manager of one node: get_state and change_state over DDS."""

    def __init__(self, ros, node='/cpg_node'):
        from lifecycle_msgs.srv import ChangeState, GetState
        self.ros = ros
        self._get = ros.node.create_client(GetState, f'{node}/get_state')
        self._change = ros.node.create_client(ChangeState, f'{node}/change_state')
        for client in (self._get, self._change):
            assert client.wait_for_service(timeout_sec=2 * TIMEOUT), client.srv_name
        self.state()   # answered once, so that the node knows this manager

    def state(self):
        """Return the node's state label (unconfigured, inactive, active, finalized)."""
        from lifecycle_msgs.srv import GetState
        response = self.ros.answered(lambda: self._get.call_async(GetState.Request()),
                                     what='the state of the node')
        return response.current_state.label

    def change(self, label, timeout=2 * TIMEOUT):
        """Request the transition ``label`` (configure, ..., or an id); return its success."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState
        transition = Transition(id=label) if isinstance(label, int) else Transition(label=label)
        request = ChangeState.Request(transition=transition)
        return self.ros.result(self._change.call_async(request), timeout,
                               f'the {label} transition').success

    def close(self):
        """Destroy the clients."""
        self.ros.node.destroy_client(self._get)
        self.ros.node.destroy_client(self._change)


def publishers(ros, topic):
    return ros.node.count_publishers(topic)


def silent(recorder):
    """Return True if ``recorder`` receives nothing in the next SILENCE_S seconds."""
    before = recorder.count()
    time.sleep(SILENCE_S)
    return recorder.count() == before


def standing_posture_rad():
    network = load_network(None)
    return np.asarray(stand_posture(network), float) * unit_factor(network.unit, 'rad')


@pytest.fixture
def manager(ros):
    managers = []

    def make(node='/cpg_node'):
        managers.append(Manager(ros, node))
        return managers[-1]
    yield make
    for m in managers:
        m.close()


def test_lifecycle_from_unconfigured_to_finalized(ros, launch_node, manager):
    from std_msgs.msg import Float64
    refs = ros.recorder('/joint_references')
    phase = ros.recorder('/gait_phase', Float64)
    node = launch_node('--lifecycle', '--ros-args', '-p', 'publish_rate:=100.0',
                       label='cpg_node_lifecycle')
    m = manager()
    assert m.state() == 'unconfigured'
    # unconfigured: no output topic in the graph, nothing received
    assert publishers(ros, '/joint_references') == 0
    assert silent(refs) and refs.count() == 0
    assert m.change('configure')
    assert m.state() == 'inactive'
    wait_until(lambda: publishers(ros, '/joint_references') == 1, TIMEOUT,
               'the joint_references publisher of the configured node')
    assert silent(refs) and refs.count() == 0  # inactive: configured, silent
    activated = time.monotonic()
    assert m.change('activate')
    assert m.state() == 'active'
    refs.wait_for(20)
    phase.wait_for(20)
    assert all(t >= activated for t, _ in refs.items())
    # deactivate: the transition ends standing, velocities at rest, then nothing more
    assert m.change('deactivate')
    assert m.state() == 'inactive'
    done = refs.count()
    assert silent(refs), 'still publishing after deactivate'
    msgs = refs.messages()[:done]
    last = msgs[-1]
    np.testing.assert_allclose(last.position, standing_posture_rad(), atol=1e-3)
    assert max(abs(v) for v in last.velocity) < 1e-2
    # smooth: no jump between consecutive references on the way down; each joint moves at
    # most as fast as its published velocities say over the stamps' interval (a late tick
    # on a loaded machine is a longer interval, not a jump)
    positions = np.array([m_.position for m_ in msgs])
    stamps = np.array([m_.header.stamp.sec + 1e-9 * m_.header.stamp.nanosec for m_ in msgs])
    fastest = np.abs(np.array([m_.velocity for m_ in msgs])).max(axis=0)
    steps = np.abs(np.diff(positions, axis=0))
    allowed = 1.2 * fastest * np.diff(stamps)[:, None] + math.radians(0.5)
    assert np.all(steps <= allowed), math.degrees((steps - allowed).max())
    assert 'standing' in node.output
    # activate again: it walks again, from the standing posture
    assert m.change('activate')
    wait_until(lambda: refs.count() > done + 20, TIMEOUT, 'references after re-activation')
    again = refs.messages()[done]
    np.testing.assert_allclose(again.position, last.position, atol=math.radians(3.0))
    # a deactivation asked by its id, as ros2 lifecycle may: the same stand first
    from lifecycle_msgs.msg import Transition
    assert m.change(Transition.TRANSITION_DEACTIVATE)
    assert m.state() == 'inactive' and silent(refs)
    np.testing.assert_allclose(refs.messages()[-1].position, standing_posture_rad(), atol=1e-3)
    assert m.change('cleanup')
    assert m.state() == 'unconfigured'
    wait_until(lambda: publishers(ros, '/joint_references') == 0, TIMEOUT,
               'the output topic to leave the graph after cleanup')
    # configure again after cleanup, then shut down from inactive
    assert m.change('configure')
    assert m.state() == 'inactive'
    assert m.change('shutdown')
    assert m.state() == 'finalized'
    node.check_clean_exit(node.stop(signal.SIGINT))


def test_configure_refuses_a_gait_the_robot_map_refuses_then_takes_a_good_one(
        ros, launch_node, manager):
    # a namespace of its own: no node of an earlier test can answer for it or be counted
    space = '/lifecycle_refused'
    refs = ros.recorder(f'{space}/joint_commands')
    # 69 deg of hip amplitude: the walker's rear hip would pass its -20 deg limit
    node = launch_node('--lifecycle', '--ros-args', '-r', f'__ns:={space}',
                       '-p', 'robot_file:=walker_boom',
                       '-p', 'hip_amplitude:=1.2', label='cpg_node_lifecycle_refused')
    m = manager(f'{space}/cpg_node')
    assert m.state() == 'unconfigured'
    assert not m.change('configure')
    assert m.state() == 'unconfigured'
    wait_until(lambda: 'refuses' in node.output, TIMEOUT, 'the reason in the log')
    assert 'right_hip' in node.output or 'left_hip' in node.output, node.output
    assert publishers(ros, f'{space}/joint_commands') == 0
    # unconfigured, the parameter takes a new value; the next configure loads it
    client = ros.parameter_client(f'{space}/cpg_node')
    (result,) = ros.set_parameters(client, {'hip_amplitude': 0.6981})
    assert result.successful, result.reason
    assert m.change('configure')
    assert m.change('activate')
    msg = refs.wait_for(5)[1]
    assert list(msg.name)[0] == 'right_hip'
    node.check_clean_exit(node.stop(signal.SIGINT))


@pytest.mark.parametrize('steps', [(), ('configure',), ('configure', 'activate'),
                                   ('configure', 'activate', 'deactivate', 'cleanup'),
                                   ('shutdown',)],
                         ids=['unconfigured', 'inactive', 'active', 'cleaned_up',
                              'finalized'])
def test_sigint_exits_0_in_any_state(ros, launch_node, manager, steps):
    node = launch_node('--lifecycle', label='cpg_node_lifecycle_sigint')
    m = manager()
    for label in steps:
        assert m.change(label), label
    if 'activate' in steps and 'deactivate' not in steps:
        ros.recorder('/joint_references').wait_for(5)
    node.check_clean_exit(node.stop(signal.SIGINT))


def test_deactivate_stands_on_the_simulated_clock(ros, launch_node, manager):
    # With use_sim_time the stand's blend runs on /clock, which the node must go on
    # receiving while the deactivate transition waits for the stand.
    import threading
    from rclpy.time import Time
    from rosgraph_msgs.msg import Clock
    refs = ros.recorder('/joint_references')
    node = launch_node('--lifecycle', '--ros-args', '-p', 'use_sim_time:=true',
                       label='cpg_node_lifecycle_sim')
    m = manager()
    clock = ros.publisher('/clock', Clock)
    stop = threading.Event()

    now = [0]   # the simulated time [ns] last published
    start = time.monotonic_ns()

    def run_clock():
        # simulated time keeps pace with the wall, however seldom a busy machine runs this
        # thread: the node's deactivate gives the stand a wall-clock deadline (a clock that
        # stalls), which a clock slowed down by the load would otherwise reach
        while not stop.wait(0.001):
            now[0] = time.monotonic_ns() - start
            clock.publish(Clock(clock=Time(nanoseconds=now[0]).to_msg()))
    thread = threading.Thread(target=run_clock, daemon=True)
    thread.start()
    try:
        assert m.change('configure')
        assert m.change('activate')
        first = refs.wait_for(50)[1]
        assert m.change('deactivate', timeout=6 * TIMEOUT)
        answered = now[0] * 1e-9   # the simulated time the transition had answered by
        assert m.state() == 'inactive'
        # the posture was published before the answer; on a busy machine it may arrive
        # after it: wait for it, then check its stamp
        posture = standing_posture_rad()
        wait_until(lambda: refs.count() and np.allclose(refs.messages()[-1].position,
                                                        posture, atol=1e-3),
                   TIMEOUT, 'the standing posture')
        last = refs.messages()[-1]
        assert last.header.stamp.sec + 1e-9 * last.header.stamp.nanosec <= answered
        # the stand took simulated time: the blend's 3.5 rad of hip phase at omega 1 rad/s
        took = (last.header.stamp.sec + 1e-9 * last.header.stamp.nanosec) - \
            (first.header.stamp.sec + 1e-9 * first.header.stamp.nanosec)
        assert took > 3.0, took
        np.testing.assert_allclose(last.position, standing_posture_rad(), atol=1e-3)
        assert silent(refs)
    finally:
        stop.set()
        thread.join(5.0)
        ros.node.destroy_publisher(clock)
    node.check_clean_exit(node.stop(signal.SIGINT))


def test_the_managed_node_refuses_the_events_executor(capsys):
    # its deactivate stands in a coroutine, which only the single-threaded executor resumes
    from cpg_gait.ros.node import _parse_options
    assert _parse_options(['cpg_node', '--lifecycle']).executor == 'single'
    with pytest.raises(SystemExit) as exit_:
        _parse_options(['cpg_node', '--lifecycle', '--executor', 'events'])
    assert exit_.value.code == 2
    assert '--lifecycle runs on the single-threaded executor' in capsys.readouterr().err


def test_sigint_exits_0_while_deactivate_waits_for_the_stand(ros, launch_node, manager):
    # on a simulated clock that never comes the stand cannot end: the transition waits
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    node = launch_node('--lifecycle', '--ros-args', '-p', 'use_sim_time:=true',
                       label='cpg_node_lifecycle_waiting')
    m = manager()
    assert m.change('configure')
    assert m.change('activate')
    pending = m._change.call_async(ChangeState.Request(transition=Transition(label='deactivate')))
    wait_until(lambda: 'deactivating' in node.output, TIMEOUT, 'the deactivation to begin')
    assert not pending.done()
    node.check_clean_exit(node.stop(signal.SIGINT))
