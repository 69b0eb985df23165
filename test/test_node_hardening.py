"""
``cpg_node`` against hostile and careless use, through real rclpy and real DDS (issue 8).

Parameters re-set to their value (no effect), real rate and clock changes (the gait keeps its
phase), floods of parameter changes and refusals (throttled log lines that say what the
caller got), huge or invisible joint names, rclpy's own start-up parameters, a flood of
oversized perturbation messages (refused from their length), a second node of the same name
(it exits, the first goes on) and stop signals during a long start-up. Waits are on events
with the conftest timeouts; the flood and the re-set loops are fixed-length windows.
"""

import math
import signal
import time

from conftest import report
from conftest import TIMEOUT
from conftest import wait_until
from cpg_gait.ros.node import DUPLICATE_WINDOW_S
from cpg_gait.ros.node import TOKENLESS_S
import numpy as np
import pytest
from test_node import _check_bad_startups
from test_node import check_messages
from test_node import DEFAULT_NAMES
from test_node import EXACT
from test_node import HIP_AMPLITUDE
from test_node import joint_state
from test_node import residuals
from test_node import stamps_ns
from test_node import start
from test_node_robustness import catches_sigterm
from test_node_robustness import Flood
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def warn_lines(process, words):
    return [line for line in process.stderr.splitlines() if 'WARN' in line and words in line]


def info_lines(process, words):
    return [line for line in process.stderr.splitlines() if 'INFO' in line and words in line]


# -- item 7: rclpy's own start-up parameters ---------------------------------------------------

def test_bad_values_of_rclpys_own_parameters_exit_with_one_clear_line(launch_node, tmp_path):
    params = tmp_path / 'sim_time.yaml'
    params.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'use_sim_time': 1}}}))
    cases = [
        (['-p', 'use_sim_time:=1'], 'use_sim_time'),
        (['-p', 'use_sim_time:=2.0'], 'use_sim_time'),
        (['-p', 'use_sim_time:=maybe'], 'use_sim_time'),
        (['--params-file', str(params)], 'use_sim_time'),
        (['-p', 'start_type_description_service:=3'], 'start_type_description_service'),
        (['-p', 'use_sim_time:=' + 'x' * 100_000], 'use_sim_time'),
    ]
    for batch in range(0, len(cases), 3):
        _check_bad_startups(launch_node, 100 + batch, cases[batch:batch + 3])
    for process in launch_node.processes:
        (line,) = [ln for ln in process.stderr.splitlines() if 'ERROR' in ln]
        assert 'must be of type bool' in line and len(line) < 400, line
        assert process.popen.returncode == 1


# -- item 3: a set that changes nothing changes nothing ----------------------------------------

def repeat_for(seconds, interval, action, at_least):
    """
    Call ``action()`` every ``interval`` s for ``seconds`` s; return the number of calls.

    It goes on until ``at_least`` calls were made, however long a loaded machine takes to
    answer them: what a test needs is that many calls, not that many in a given time.
    """
    calls = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end or calls < at_least:
        action()
        calls += 1
        time.sleep(interval)
    return calls


def set_ok(ros, client, values, atomic=False):
    for result in ros.set_parameters(client, values, atomic=atomic):
        assert result.successful, f'{values}: {result.reason}'


def test_publish_rate_re_set_to_its_value_changes_nothing(ros, launch_node):
    process, recorder = start(ros, launch_node, '/reset_rate', '-p', 'publish_rate:=2.0',
                              '-p', 'omega:=4.0')
    client = ros.parameter_client('/reset_rate/cpg_node')
    since = time.monotonic()
    calls = repeat_for(3.0, 0.05, lambda: set_ok(ros, client, {'publish_rate': 2.0}), 20)
    window = recorder.messages(since=since)
    report('publish_rate 2 Hz re-set every 50 ms for 3 s: messages',
           f'{len(window)} ({calls} sets)')
    assert len(window) >= 3, 'a re-set that changes nothing stopped the references'
    assert not info_lines(process, 'publish_rate'), 'a re-set is not a change'


def test_rate_changes_keep_the_phase_and_publish(ros, launch_node):
    process, recorder = start(ros, launch_node, '/change_rate', '-p', 'publish_rate:=1.0',
                              '-p', 'omega:=4.0')
    client = ros.parameter_client('/change_rate/cpg_node')
    rates = iter([1.25, 1.0] * 1000)
    since = time.monotonic()
    calls = repeat_for(4.0, 0.05, lambda: set_ok(ros, client, {'publish_rate': next(rates)}),
                       20)
    window = recorder.messages(since=since - 1.5)
    during = recorder.messages(since=since)
    report('publish_rate alternating 1 / 1.25 Hz every 50 ms for 4 s: messages',
           f'{len(during)} ({calls} changes)')
    # Each new timer's first tick is a full new period away: without the overdue tick a
    # change every 50 ms starved the topic.
    assert len(during) >= 2
    check_messages(window)
    # The gait follows the clock across every re-made timer: the core re-integrates each
    # message from the one before it.
    assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
    # One line a second at most, not one per change.
    lines = info_lines(process, 'publish_rate')
    assert 1 <= len(lines) <= 4.0 / 1.0 + 2, lines


def test_use_sim_time_re_set_to_its_value_keeps_the_gait_on_the_clock(ros, launch_node):
    process, recorder = start(ros, launch_node, '/reset_sim', '-p', 'publish_rate:=20.0',
                              '-p', 'omega:=4.0')
    client = ros.parameter_client('/reset_sim/cpg_node')
    since = time.monotonic()
    calls = repeat_for(3.0, 0.018, lambda: set_ok(ros, client, {'use_sim_time': False}), 30)
    window = recorder.messages(since=since)
    check_messages(window)
    report('use_sim_time false re-set every 18 ms for 3 s: messages', f'{len(window)} '
           f'({calls} sets), largest residual against the core '
           f'{np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max():.2e}')
    assert len(window) >= 20
    # Each re-base dropped the time since the last tick (the hip period 2.0 -> 4.63 s):
    # the core, integrated over each stamp gap, reproduces the next message.
    assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
    assert not info_lines(process, 'use_sim_time')


def sim_stamp_s(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_use_sim_time_changes_keep_the_time_since_the_last_tick(ros, launch_node):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    import threading

    offset_ns = 1000 * 10**9  # simulated time = system time - 1000 s, running at its speed
    clock = ros.publisher('/clock', Clock, wait=False)
    stop = threading.Event()
    published = []   # monotonic times of the /clock messages

    def run_clock():
        while not stop.is_set():
            ns = time.time_ns() - offset_ns
            clock.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
            published.append(time.monotonic())
            time.sleep(0.002)

    def simulated(msg):
        return sim_stamp_s(msg) < time.time() - 500

    def tick_then(seconds):
        last = recorder.count()
        wait_until(lambda: recorder.count() > last, TIMEOUT, 'a tick')
        time.sleep(seconds)

    ticker = threading.Thread(target=run_clock, daemon=True)
    ticker.start()
    try:
        process, recorder = start(ros, launch_node, '/switch_sim', '-p', 'publish_rate:=2.0',
                                  '-p', f'omega:={SWITCH_OMEGA}')
        client = ros.parameter_client('/switch_sim/cpg_node')
        set_ok(ros, client, {'use_sim_time': True})
        wait_until(lambda: any(simulated(m) for m in recorder.messages()), TIMEOUT,
                   'references on simulated time')
        # Back to the system clock 0.3 s after a tick (of 0.5 s): that time must not be lost.
        tick_then(0.3)
        asked = time.monotonic()
        set_ok(ros, client, {'use_sim_time': False})
        answered = time.monotonic()
        back = recorder.count()
        # Simulated time again 1 s later: the clock shows its stale /clock of 1 s ago until
        # a new one comes; that second must not count twice.
        tick_then(1.0)
        set_ok(ros, client, {'use_sim_time': True})
        wait_until(lambda: any(simulated(m) for m in recorder.messages()[back:]), TIMEOUT,
                   'references on simulated time again')
    finally:
        stop.set()
        ticker.join(5.0)
    messages = recorder.messages()
    kinds = [simulated(m) for m in messages]
    to_system = kinds.index(True) + kinds[kinds.index(True):].index(False)
    to_sim = to_system + kinds[to_system:].index(True)
    system_ns = [stamps_ns([m])[0] + (offset_ns if k else 0) for m, k in zip(messages, kinds)]

    # true -> false: the gait advanced by the simulated time from its last sim tick to the
    # switch, then by the system time from the switch: together the stamp gap less the offset.
    gap_ns = int(system_ns[to_system] - system_ns[to_system - 1])
    res = residuals_over(messages[to_system - 1], messages[to_system], gap_ns)
    report('use_sim_time true -> false 0.3 s after a 2 Hz tick: residual against the core '
           'integrated over the time of both clocks',
           f'{np.abs(res[:3]).max():.3e} rad (gap {gap_ns * 1e-9:.3f} s)')
    assert gap_ns > 0.3e9
    # Off by the /clock granularity and delivery (a few ms: ~0.01 rad at 1.75 rad/s); 0.15
    # rad is ~90 ms. Losing the 0.3 s since the tick and the next 0.3 s costs a radian. The
    # node can integrate only the simulated time it has received: when this process, which
    # publishes /clock, was starved (a loaded machine), the last sim tick arrived late and
    # the node's clock lagged by as much; the tolerance grows by what that lag moves the gait.
    # The same at the switch: the node switches somewhere between the request and its answer,
    # on the last /clock it has taken, which is older by the gap in this process's /clock
    # stream before the request (its thread starved) and by the node's own delay (the time
    # the answer took).
    wall_minus_mono = time.time_ns() - time.monotonic_ns()
    received, last_sim = recorder.items()[to_system - 1]
    lag_s = max(0.0, (received * 1e9 + wall_minus_mono - system_ns[to_system - 1]) * 1e-9)
    before = [t for t in published if t <= answered]
    stream_gap = max([b - a for a, b in zip(before, before[1:]) if b >= asked - 0.5]
                     + [asked - before[-1]])
    stale_s = stream_gap + (answered - asked)
    speed = float(np.abs(np.array(last_sim.velocity)).max())
    report('use_sim_time true -> false: delivery lag of the last sim tick; /clock gap and '
           'answer time at the switch', f'{lag_s:.3f} s; {stream_gap:.3f} s, '
           f'{answered - asked:.3f} s')
    assert np.abs(res[:3]).max() < 0.15 + 2.0 * speed * max(lag_s, stale_s)

    # false -> true: on from the first new /clock, the time until it is lost (the simulated
    # clock did not show it), but the stale second is not integrated again.
    gap_ns = int(system_ns[to_sim] - system_ns[to_sim - 1])
    shift, distance = time_shift(messages[to_sim - 1], messages[to_sim], gap_ns * 1e-9 - 1.0,
                                 gap_ns * 1e-9 + 0.1)
    report('use_sim_time false -> true 1 s after a tick: gait advance / system time',
           f'{shift:.3f} s / {gap_ns * 1e-9:.3f} s (distance {distance:.2e} rad)')
    assert distance < 0.05, 'the gait advanced by more than the time that passed'
    # each switch is logged, one INFO line a second at most (a switch within it is held back)
    assert info_lines(process, 'use_sim_time True')


#: omega [rad/s] of the use_sim_time switches: a hip period (3.1 s) longer than the window
#: in which time_shift looks for the gait's advance.
SWITCH_OMEGA = 2.0


def generator_at(first):
    """Return a core of the gait of SWITCH_OMEGA at the state of message ``first``."""
    from cpg_gait.core.network import load_network
    from cpg_gait.core.network import unit_factor
    from cpg_gait.core.pattern_generator import PatternGenerator
    net = load_network(None)
    gen = PatternGenerator(net, omega=SWITCH_OMEGA,
                           hip_amplitude=HIP_AMPLITUDE * unit_factor('rad', net.unit))
    gen.set_state(np.array(first.position), np.array(first.velocity), unit='rad')
    return gen


def residuals_over(first, second, gap_ns):
    """Return ``second`` minus the core integrated from ``first`` over ``gap_ns``."""
    gen = generator_at(first)
    gen.advance_to(gap_ns * 1e-9)
    theta, dtheta = gen.state_in('rad')
    return np.concatenate([np.array(second.position) - theta,
                           np.array(second.velocity) - dtheta])


def time_shift(first, second, low, high, step=0.002):
    """
    Return (τ, distance): how long the core takes from ``first`` to nearest ``second``.

    τ [s] is searched in [low, high]; distance is the largest angle difference [rad] there.
    """
    gen = generator_at(first)
    target = np.array(second.position)
    best = (math.nan, math.inf)
    for tau in np.arange(max(low, 0.0), high, step):
        gen.advance_to(tau)
        distance = float(np.abs(gen.state_in('rad')[0] - target).max())
        best = min(best, (tau, distance), key=lambda b: b[1])
    return best


# -- item 10: names, throttled lines, logged = returned ------------------------------------------

def test_huge_and_invisible_joint_names_are_refused_briefly(ros, launch_node):
    process, recorder = start(ros, launch_node, '/names')
    client = ros.parameter_client('/names/cpg_node')
    for names, words in (
            (['a' * 1_000_000, 'b' * 1_000_000, 'c' * 1_000_000], 'at most 128 characters'),
            (['knee_a', '\u200b', 'knee_b'], 'U+200B'),
            (['knee_a', 'hip\u200b', 'knee_b'], 'U+200B'),
            (['knee_a', 'hip\n', 'knee_b'], 'U+000A')):
        (result,) = ros.set_parameters(client, {'joint_names': names})
        assert not result.successful, f'{names[:1]}... accepted'
        assert words in result.reason and len(result.reason) < 400, result.reason[:400]
    assert ros.get_parameters(client, ['joint_names']) == {'joint_names': DEFAULT_NAMES}
    check_messages(recorder.record(0.3), DEFAULT_NAMES)
    longest = max(len(line) for line in process.stderr.splitlines())
    report('3 x 1 MB joint_names: longest log line', f'{longest} characters')
    assert longest < 1000


def test_floods_of_changes_and_refusals_log_a_line_a_second(ros, launch_node):
    process, recorder = start(ros, launch_node, '/chatty')
    client = ros.parameter_client('/chatty/cpg_node')
    values = iter([0.3, 0.31] * 10_000)
    began = time.monotonic()
    changes = repeat_for(3.0, 0.0, lambda: set_ok(
        ros, client, {'max_perturbation_position': next(values)}), 30)
    refusals = 0

    def refuse():
        nonlocal refusals
        (result,) = ros.set_parameters(client, {'omega': 25.0})
        assert not result.successful
        refusals += 1
    changing = time.monotonic() - began
    began = time.monotonic()
    repeat_for(3.0, 0.0, refuse, 30)
    refusing = time.monotonic() - began
    changed = info_lines(process, 'max_perturbation_position')
    refused = warn_lines(process, 'parameter change refused')
    report('3 s of changes / 3 s of refusals as fast as the services answer: log lines',
           f'{changes} changes -> {len(changed)} INFO, {refusals} refusals -> '
           f'{len(refused)} WARN')
    # a line a second, each flood answered within its own span (longer than 3 s only when a
    # loaded machine made the 30 calls take longer)
    assert 1 <= len(changed) <= changing + 2 and 1 <= len(refused) <= refusing + 2
    assert any('more since the last such line' in line for line in changed + refused)
    # The last value set is in effect.
    assert ros.get_parameters(client, ['max_perturbation_position']) == {
        'max_perturbation_position': 0.31 if changes % 2 == 0 else 0.3}


def test_what_is_logged_is_what_is_returned(ros, launch_node):
    process, _ = start(ros, launch_node, '/agree')
    client = ros.parameter_client('/agree/cpg_node')
    calls = [
        ({'omega': 20.000000000001}, False),
        ({'network_file': '/tmp/x.yaml'}, False),
        ({'omega': 4, 'hip_amplitude': 0.5}, True),
        ({'hip_amplitude': 0.5, 'joint_names': ['a', 'b']}, True),
    ]
    for values, atomic in calls:
        (result,) = ros.set_parameters(client, values, atomic=atomic)
        assert not result.successful, values
        wait_until(lambda: any(result.reason in line
                               for line in warn_lines(process, 'parameter change refused')),
                   TIMEOUT, f'the WARN line of {values}')
        time.sleep(1.1)  # past the throttle
    # Twice the same name in one atomic call: rclpy keeps the last value, its TimeSource
    # the first; refused whole, and said so.
    from rclpy.parameter import Parameter
    future = client.set_parameters_atomically(
        [Parameter('omega', value=20.000000000001), Parameter('omega', value=1.0)])
    result = ros.result(future).result
    assert not result.successful and 'more than once' in result.reason, result.reason
    wait_until(lambda: any(result.reason in line
                           for line in warn_lines(process, 'parameter change refused')),
               TIMEOUT, 'the WARN line of the double omega')
    assert ros.get_parameters(client, ['omega']) == {'omega': 1.0}
    # An accepted change logs no refusal.
    before = len(warn_lines(process, 'refused'))
    set_ok(ros, client, {'omega': 2.0})
    wait_until(lambda: info_lines(process, 'gait change to omega 2'), TIMEOUT, 'the change')
    assert len(warn_lines(process, 'refused')) == before


# -- item 11: one node per fully-qualified name ------------------------------------------------

def test_a_second_node_of_the_same_name_exits_and_the_first_goes_on(ros, launch_node):
    first, recorder = start(ros, launch_node, '/twin', '-p', 'omega:=4.0', label='twin_first')
    second = launch_node('--ros-args', '-r', '__ns:=/twin', '-p', 'omega:=2.0',
                         label='twin_second')
    code = second.wait()
    exited_after = time.monotonic() - second.started_at
    report('second node of the same name: exit after its start', f'{exited_after:.2f} s '
           f'(code {code})')
    assert code == 1, second.output
    errors = [line for line in second.stderr.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and 'another node named /twin/cpg_node' in errors[0], \
        second.stderr
    assert 'Traceback' not in second.stderr
    # The first goes on, undisturbed: still publishing the core's trajectory, no ERROR. The
    # window is taken by stamp: what the second published before it exited may still be on
    # its way on a busy machine (the same topic), and is stamped before its exit.
    exited = time.time()

    def after():
        return [m for m in recorder.messages()
                if m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec > exited]
    wait_until(lambda: len(after()) >= 50, TIMEOUT, 'references')
    window = after()
    check_messages(window)
    assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
    assert first.popen.poll() is None
    assert 'ERROR' not in first.stderr
    # A node of another name beside it is no duplicate.
    other = launch_node('--ros-args', '-r', '__ns:=/twin', '-r', '__node:=cpg_node_b',
                        label='twin_other')
    other_recorder = ros.recorder('/twin/joint_references')
    wait_until(lambda: other_recorder.count() > 0, TIMEOUT, 'references')
    time.sleep(3.0)  # past its window: it stays
    assert other.popen.poll() is None, other.output


def test_of_two_started_together_one_goes_on(ros, launch_node):
    recorder = ros.recorder('/pair/joint_references')
    pair = [launch_node('--ros-args', '-r', '__ns:=/pair', label=f'pair_{k}') for k in (0, 1)]
    wait_until(lambda: any(p.popen.poll() is not None for p in pair), TIMEOUT,
               'one of the two to exit')
    (gone,) = [p for p in pair if p.popen.poll() is not None]
    (stays,) = [p for p in pair if p is not gone]
    assert gone.wait() == 1 and 'another node named /pair/cpg_node' in gone.stderr
    time.sleep(DUPLICATE_WINDOW_S + TOKENLESS_S + 1.0)  # past the other's window
    assert stays.popen.poll() is None, stays.output
    since = time.monotonic()
    wait_until(lambda: len(recorder.messages(since=since)) >= 20, TIMEOUT, 'references')


def test_a_node_of_the_same_name_that_is_no_cpg_node_counts_as_first(ros, launch_node):
    import rclpy
    squatter = rclpy.create_node('cpg_node', namespace='/squat', context=ros.context)
    try:
        process = launch_node('--ros-args', '-r', '__ns:=/squat', label='squatter')
        assert process.wait() == 1, process.output
        (error,) = [line for line in process.stderr.splitlines() if 'ERROR' in line]
        assert 'shows no start time' in error, error
    finally:
        squatter.destroy_node()


# -- item 9: a flood of oversized perturbations ------------------------------------------------

def test_oversized_perturbations_are_refused_from_their_length(ros, launch_node, tmp_path):
    process, recorder = start(ros, launch_node, '/oversized', '-p', 'omega:=4.0')
    # at least 4 s and 20 messages of flood, until 20 references stamped during it arrived
    # (how fast either goes is bench/bench_flood.py's figure: here, it goes on publishing)
    flood = Flood('/oversized/perturbation', tmp_path, duration=60.0, mode='oversized',
                  at_least=20)
    try:
        flood.wait_started()
        wait_until(lambda: time.monotonic() >= flood.started + 4.0
                   and np.sum(stamps_ns(recorder.messages()) >= flood.started_ns) >= 20,
                   TIMEOUT + 4.0, '20 references during the flood')
        stats = flood.finish()
    finally:
        flood.stop()
    stamps = stamps_ns(recorder.messages())
    inside = (stamps >= stats['start_ns']) & (stamps <= stats['end_ns'])
    rate = inside.sum() / ((stats['end_ns'] - stats['start_ns']) * 1e-9)
    report('flood of 800 kB perturbations: sent / node rate during it (100 Hz)',
           f'{stats["sent"]} at {stats["rate_hz"]:.0f} msg/s / {rate:.1f} Hz')
    refused = warn_lines(process, 'perturbation refused')
    assert refused and all('800044 bytes, more than the 4096' in line and
                           'not deserialised' in line for line in refused), refused
    assert len(refused) <= stats['duration_s'] + 3
    # A valid kick still goes through after the flood.
    publisher = ros.publisher('/oversized/perturbation')
    publisher.publish(joint_state(['knee_b'], velocity=[0.2]))
    wait_until(lambda: 'perturbation applied' in process.stderr, TIMEOUT, 'the kick')


def test_largest_valid_perturbation_is_within_the_size_limit():
    from cpg_gait.robot.inputs import check_perturbation_size
    from cpg_gait.robot.inputs import MAX_NAME_LENGTH
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.frame_id = 'f' * 1000
    msg.name = ['n' * MAX_NAME_LENGTH] * 3
    msg.position = msg.velocity = msg.effort = [1.0] * 3
    check_perturbation_size(len(serialize_message(msg)))


# -- item 8: stop signals during a long start-up -----------------------------------------------

#: Size [bytes] of a network file that takes about a second to parse (libyaml builds ~1 MB of
#: small mappings in ~1 s here), just under the loader's bound (network.MAX_FILE_BYTES). A
#: list, not a mapping: refused once parsed, so that only a signal gives exit 0.
SLOW_NETWORK_BYTES = 1_040_000


def test_stop_signals_end_a_long_start_up_at_once(launch_node, tmp_path):
    slow = tmp_path / 'slow.yaml'
    item = '- {name: theta, multiple: 1, delta: 1.0}\n'
    slow.write_text(item * (SLOW_NETWORK_BYTES // len(item)))
    runs = [(sig, launch_node('--ros-args', '-p', f'network_file:={slow}',
                              label=f'slow_{sig.name.lower()}')) for sig in SIGNALS]
    for sig, process in runs:
        wait_until(lambda: catches_sigterm(process.popen.pid), TIMEOUT, 'main() to begin')
    time.sleep(0.5)  # into the parse (rclpy.init and the node's creation take ~0.2 s)
    for sig, process in runs:
        assert process.popen.poll() is None, process.output
        code = process.stop(sig, timeout=TIMEOUT)
        report(f'{sig.name} during a long start-up: exit', f'{code} in '
               f'{process.stopped_in:.3f} s')
        process.check_clean_exit(code)
        assert 'gait:' not in process.stderr, 'the start-up was not interrupted'


SIGNALS = (signal.SIGINT, signal.SIGTERM)
