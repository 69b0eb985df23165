"""
cpg_node against odd clocks, vanishing service clients and log floods (issue 22).

A /clock that jumps back, stops or comes from two sources (items 2, 9, 16), service clients
that go away before their answers (item 3), and floods of log-worthy calls (item 13).

Every assertion is on simulated time, stamps or log lines: the tests drive /clock themselves,
in steps of simulated time, and wait for events (a loaded machine only makes them slower).
"""

import re
import subprocess
import sys
import threading
import time

from conftest import TIMEOUT, wait_until
import numpy as np
import pytest
from test_lifecycle import Manager
from test_node_skill import call_walk

pytestmark = pytest.mark.ros

STEP_NS = 5_000_000  # simulated time per /clock message


class SimClock:
    """Publish /clock from a thread: ``run(seconds)`` steps simulated time and returns."""

    def __init__(self, ros, start_s):
        from rosgraph_msgs.msg import Clock
        self._pub = ros.publisher('/clock', Clock, wait=False)
        self._msg = Clock
        self.now_ns = round(start_s * 1e9)

    def publish(self, ns):
        from builtin_interfaces.msg import Time
        self._pub.publish(self._msg(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))

    def run(self, seconds, then=None):
        """
        Publish ``seconds`` of simulated time, a step every 2.5 ms of wall time.

        ``then(ns)`` is called half-way between two steps (a second source publishes there:
        two clocks are not in phase).
        """
        for _ in range(round(seconds * 1e9 / STEP_NS)):
            self.now_ns += STEP_NS
            self.publish(self.now_ns)
            time.sleep(0.00125)
            if then is not None:
                then(self.now_ns)
            time.sleep(0.00125)

    def run_until(self, predicate, what):
        """Step simulated time until ``predicate()`` holds (a node may start slowly)."""
        deadline = time.monotonic() + TIMEOUT
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f'{what}: not within {TIMEOUT} s of wall time')
            self.run(0.05)

    def jump_to(self, start_s):
        self.now_ns = round(start_s * 1e9)


def stamp_s(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


#: The node kinds that share the clock handling: the plain node and the managed one.
KINDS = ['plain', 'lifecycle']


def start_on_sim_time(ros, launch_node, namespace, *args, kind='plain'):
    clock = SimClock(ros, 100.0)
    recorder = ros.recorder(f'{namespace}/joint_references')
    managed = ['--lifecycle'] if kind == 'lifecycle' else []
    process = launch_node(*managed, '--ros-args', '-r', f'__ns:={namespace}', '-p',
                          'use_sim_time:=true', *args, label=namespace.strip('/'))
    wait_until(lambda: clock._pub.get_subscription_count() > 0, TIMEOUT, 'cpg_node on /clock')
    if managed:
        manager = Manager(ros, f'{namespace}/cpg_node')
        assert manager.change('configure') and manager.change('activate')
        manager.close()
    recorder.wait_for_publisher()
    # the first tick waits for the node's ticker, not for a fixed span of /clock
    clock.run_until(lambda: recorder.count() > 0, 'the first references')
    return clock, process, recorder


def diagnostics_of(ros, namespace):
    from diagnostic_msgs.msg import DiagnosticArray
    recorder = ros.recorder('/diagnostics', DiagnosticArray)
    name = f'{namespace}/cpg_node'

    def mine():
        return [s for m in recorder.messages() for s in m.status if s.name == name]
    return recorder, mine


def test_a_clock_jump_back_does_not_defeat_the_cmd_vel_timeout(ros, launch_node):
    # issue 22 item 2: cmd_vel_timeout 2 s, the last cmd_vel at t, a 30 s jump back 1 s later:
    # the gait walked on until simulated time passed the old stamp again
    from geometry_msgs.msg import Twist
    clock, process, recorder = start_on_sim_time(
        ros, launch_node, '/jump_cmd', '-p', 'cmd_vel_enabled:=true', '-p',
        'cmd_vel_timeout:=2.0')
    cmd = ros.publisher('/jump_cmd/cmd_vel', Twist)
    clock.run(0.5)
    recorder.wait_for(1)
    msg = Twist()
    msg.linear.x = 0.5
    cmd.publish(msg)
    wait_until(lambda: 'cmd_vel 0.5 m/s' in process.stderr, TIMEOUT, 'the cmd_vel taken')
    last_cmd_vel_s = clock.now_ns * 1e-9
    clock.run(1.0)
    before = process.stderr.count('no cmd_vel for 2 s')
    clock.jump_to(last_cmd_vel_s + 1.0 - 30.0)
    timed_out_at = []

    def note(ns):
        if not timed_out_at and process.stderr.count('no cmd_vel for 2 s') > before:
            timed_out_at.append(ns * 1e-9)
    clock.run(6.0, then=note)
    wait_until(lambda: process.stderr.count('no cmd_vel for 2 s') > before, TIMEOUT,
               'the timeout')
    # on the rewound clock, long before it passes the old stamp (which is 29 s ahead)
    assert timed_out_at and timed_out_at[0] < last_cmd_vel_s - 20.0, timed_out_at
    process.check_clean_exit(process.stop())


def test_a_refusal_stays_recent_for_its_10_s_of_gait_time_across_a_jump_back(
        ros, launch_node):
    # after a refused change and a 60 s jump back, /diagnostics stayed at WARN 18 s or more
    clock, process, recorder = start_on_sim_time(ros, launch_node, '/jump_diag')
    diagnostics, mine = diagnostics_of(ros, '/jump_diag')
    clock.run(0.5)
    recorder.wait_for(1)
    client = ros.parameter_client('/jump_diag/cpg_node')
    result = ros.set_parameters(client, {'omega': 25.0})[0]
    assert not result.successful
    clock.run(1.0)
    clock.jump_to(clock.now_ns * 1e-9 - 60.0)
    clock.run(14.0)
    # the diagnostics of the last simulated second, 13 s of gait time after the refusal
    count = len(mine())
    clock.run(1.0)
    wait_until(lambda: len(mine()) > count + 1, TIMEOUT, 'two more diagnostics')
    last = mine()[-1]
    assert 'refused' not in last.message, last.message
    process.check_clean_exit(process.stop())


@pytest.mark.parametrize('kind', KINDS)
def test_two_clock_sources_never_make_the_output_jump_or_its_stamps_go_back(
        ros, launch_node, kind):
    # issue 22 item 9: two /clock sources: stamps went backwards 450 times in 8 s, with steps
    # of 1.63 rad between consecutive messages
    clock, process, recorder = start_on_sim_time(ros, launch_node, f'/two_clocks_{kind}',
                                                 '-p', 'omega:=4.0', kind=kind)
    clock.run(0.5)
    recorder.wait_for(1)
    other = {'ns': 50 * 10**9}

    def second_source(ns):
        other['ns'] += STEP_NS
        clock.publish(other['ns'])
    clock.run(3.0, then=second_source)
    clock.run(0.5)
    wait_until(lambda: stamp_s(recorder.last()) >= clock.now_ns * 1e-9 - 0.05, TIMEOUT,
               'the last references')
    messages = recorder.messages()
    stamps = np.array([stamp_s(m) for m in messages])
    positions = np.array([m.position for m in messages])
    back = np.flatnonzero(np.diff(stamps) < 0)
    assert not back.size, [(stamps[k], stamps[k + 1]) for k in back[:5]]
    # no jump: between two messages each joint moves at most as fast as it ever moves
    fastest = np.abs(np.array([m.velocity for m in messages])).max(axis=0)
    steps = np.abs(np.diff(positions, axis=0))
    assert np.all(steps <= 1.2 * fastest * np.diff(stamps)[:, None] + 1e-3), steps.max()
    lines = [x for x in process.stderr.splitlines() if 'back and forth' in x]
    assert len(lines) == 1 and 'ERROR' in lines[0], process.stderr
    process.check_clean_exit(process.stop())


@pytest.mark.parametrize('kind', KINDS)
def test_diagnostics_go_on_and_warn_when_the_clock_stops(ros, launch_node, kind):
    # issue 22 item 16: /diagnostics went silent when /clock stopped (its timer was on it)
    namespace = f'/stalled_{kind}'
    diagnostics, mine = diagnostics_of(ros, namespace)
    clock, process, recorder = start_on_sim_time(ros, launch_node, namespace, kind=kind)
    clock.run(1.5)
    recorder.wait_for(1)
    count = len(mine())
    wait_until(lambda: len(mine()) >= count + 3, TIMEOUT, 'diagnostics after /clock stopped')
    stalled = [s for s in mine()[count:] if 'clock stalled' in s.message]
    assert stalled, [s.message for s in mine()]
    from diagnostic_msgs.msg import DiagnosticStatus
    assert all(s.level == DiagnosticStatus.WARN for s in stalled)
    # and when it runs again, the warning goes
    count = len(mine())

    def fresh():
        return [s for s in mine()[count:] if 'clock stalled' not in s.message]
    clock.run(3.0)
    wait_until(fresh, TIMEOUT, 'diagnostics without the stall')
    process.check_clean_exit(process.stop())


HOSTILE_CLIENT = """
import sys, rclpy
from std_srvs.srv import SetBool
from rcl_interfaces.srv import GetParameters
rclpy.init()
node = rclpy.create_node('hostile_client')
if sys.argv[1] == 'walk':
    client = node.create_client(SetBool, sys.argv[2] + '/cpg_node/walk')
    request = SetBool.Request(data=True)
elif sys.argv[1] == 'state':
    from lifecycle_msgs.srv import GetState
    client = node.create_client(GetState, sys.argv[2] + '/cpg_node/get_state')
    request = GetState.Request()
else:
    client = node.create_client(GetParameters, sys.argv[2] + '/cpg_node/get_parameters')
    request = GetParameters.Request(names=['omega'])
assert client.wait_for_service(15.0)
for _ in range(20):
    client.call_async(request)
node.destroy_node()
rclpy.shutdown()
"""


@pytest.mark.parametrize('service', ['walk', 'get_parameters'])
def test_clients_that_go_away_get_no_answer_and_do_not_stall_the_node(
        ros, launch_node, service):
    # issue 22 item 3: a client that sent 20 requests and exited without the answers, five
    # times over, took the node from 100 to 21-41 Hz (10-12 Hz with get_parameters): each
    # answer to a vanished client blocked the process in rmw_send_response for 100 ms
    namespace = f'/gone_{service}'
    recorder = ros.recorder(f'{namespace}/joint_references')
    process = launch_node('--ros-args', '-r', f'__ns:={namespace}', label=namespace[1:])
    recorder.wait_for(1)
    kind = 'walk' if service == 'walk' else 'params'
    from cpg_gait.ros.services import GRACE_S
    ended, retries = [0.0], [0]

    def hostile():
        subprocess.run([sys.executable, '-c', HOSTILE_CLIENT, kind, namespace], check=True,
                       timeout=120)
        ended[0] = time.monotonic()

    def dropped():
        if 'went away before its answer' in process.stderr:
            return True
        if time.monotonic() - ended[0] < 4 * GRACE_S:   # its answers may still wait
            return False
        # a starved client may still be there when the node answers (the answer is then
        # sent): another one, until one is gone first
        retries[0] += 1
        hostile()
        return False

    for _ in range(3):
        hostile()
    wait_until(dropped, 4 * TIMEOUT, 'the answers to the vanished clients dropped')
    # with clients started again back to back, one may still be in the graph without its
    # reader and its answers are sent (cpg_gait.ros.services): then no assertion on that
    if not retries[0]:
        assert 'failed to send response' not in process.stderr
    # a client that waits still gets its answer
    _, response = call_walk(ros, namespace, True)
    assert response.success
    process.check_clean_exit(process.stop())


def test_a_managed_node_drops_answers_to_vanished_clients_in_every_state(
        ros, launch_node):
    # the lifecycle services, and those made by configure, are guarded before activate
    namespace = '/gone_managed'
    process = launch_node('--lifecycle', '--ros-args', '-r', f'__ns:={namespace}',
                          label='gone_managed')
    manager = None
    # get_state first, before the manager's own client of it (with a client left in the
    # graph, the answers are sent: see cpg_gait.ros.services)
    for kind, transition in (('state', 'configure'), ('walk', 'activate'), ('params', None)):
        before = process.stderr.count('went away before its answer')

        def dropped():
            # once more until a line says so: the WARN is throttled to one a second
            subprocess.run([sys.executable, '-c', HOSTILE_CLIENT, kind, namespace],
                           check=True, timeout=120)
            return process.stderr.count('went away before its answer') > before
        wait_until(dropped, 4 * TIMEOUT, f'the answers to the vanished {kind} clients dropped')
        manager = manager or Manager(ros, f'{namespace}/cpg_node')
        if transition is not None:
            assert manager.change(transition)
    # no assertion on rclpy's 'failed to send response': with clients coming and going
    # back to back, one may still be in the graph without its reader (cpg_gait.ros.services)
    assert manager.state() == 'active'
    manager.close()
    process.check_clean_exit(process.stop())


def _log_times(stderr, words):
    """Return the node-clock stamps [s] of the log lines holding ``words``."""
    return [float(m.group(1)) for line in stderr.splitlines() if words in line
            for m in [re.search(r'\[(\d+\.\d+)\]', line)] if m]


def test_walk_calls_and_cmd_vel_reversals_are_logged_throttled(ros, launch_node):
    # issue 22 item 13: 31 513 INFO lines in 60 s of ~/walk and cmd_vel stop/walk spam
    from geometry_msgs.msg import Twist
    from std_srvs.srv import SetBool
    namespace = '/spam'
    recorder = ros.recorder(f'{namespace}/joint_references')
    process = launch_node('--ros-args', '-r', f'__ns:={namespace}', label='spam')
    recorder.wait_for(1)
    client = ros.node.create_client(SetBool, f'{namespace}/cpg_node/walk')
    assert client.wait_for_service(timeout_sec=TIMEOUT)
    calls = 60
    for k in range(calls):
        ros.answered(lambda: client.call_async(SetBool.Request(data=bool(k % 2))))
    ros.node.destroy_client(client)
    walk = _log_times(process.stderr, '~/walk')
    assert len(walk) < calls
    assert len(walk) <= 1 + (walk[-1] - walk[0]) / 1.0 + 1  # one a second at most
    # cmd_vel alternating stop (0) and walk (0.5) as fast as it goes
    enable = ros.parameter_client(f'{namespace}/cpg_node')
    assert ros.set_parameters(enable, {'cmd_vel_enabled': True})[0].successful
    pub = ros.publisher(f'{namespace}/cmd_vel', Twist)
    msg = Twist()
    sent = [0]

    def reverse():
        # reversals until a line says how many it held back (the second throttled line)
        msg.linear.x = 0.5 if sent[0] % 2 else 0.0
        pub.publish(msg)
        sent[0] += 1
        time.sleep(0.001)
        # a cmd_vel line: ~/walk's throttled lines say the same words
        return any('cmd_vel' in line and 'more since the last such line' in line
                   for line in process.stderr.splitlines())
    wait_until(reverse, 2 * TIMEOUT, 'a throttled line that counts what it held back', poll=0)
    reversals = _log_times(process.stderr, 'cmd_vel 0')
    assert len(reversals) <= 1 + (reversals[-1] - reversals[0]) / 1.0 + 1
    process.check_clean_exit(process.stop())


def test_background_clock_threads_are_done():
    # no SimClock runs past its test: each run() returns when its steps are published
    assert not [t for t in threading.enumerate() if t.name.startswith('sim_clock')]
