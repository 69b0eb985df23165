"""
The ``cpg_node`` process through real rclpy and real DDS: topics, parameters, signals.

Each test class shares its node processes (class-scoped fixtures) and gives them their own
namespace. Waits are on events (first message, matched publishers and subscribers, service
availability) with generous timeouts that fail loudly.

Besides simple checks of the messages, the published trajectory is compared with the core:
:func:`residuals` re-integrates each published state over the stamp gap to the next message
with a :class:`~cpg_gait.core.pattern_generator.PatternGenerator` of the same gait. Unperturbed,
the node's next message is reproduced to ~1e-9; a refused parameter change or perturbation must
leave it so, an accepted kick must show as a jump of exactly its size.
"""

import math
import signal
import time

from conftest import counts
from conftest import Diagnostics
from conftest import report
from conftest import TIMEOUT
from conftest import wait_until
from cpg_gait.core.analysis import turning_points
from cpg_gait.core.network import default_network_path
from cpg_gait.core.network import load_network
from cpg_gait.core.network import unit_factor
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.inputs import SPECS
import numpy as np
import pytest
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DEFAULT_NAMES = ['knee_a', 'hip', 'knee_b']
HIP_AMPLITUDE = 0.8727
HIP = 1
KNEE_B = 2
#: Largest residual [rad, rad/s] between the node's message and the core's re-integration.
EXACT = 1e-6


# -- helpers ---------------------------------------------------------------------------------

def stamps_ns(messages):
    return np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                     for m in messages], dtype=np.int64)


def arrays(messages):
    """Return (t [s] from the first stamp, positions (n, 3), velocities (n, 3), stamps ns)."""
    ns = stamps_ns(messages)
    t = (ns - ns[0]) * 1e-9
    position = np.array([list(m.position) for m in messages], dtype=float)
    velocity = np.array([list(m.velocity) for m in messages], dtype=float)
    return t, position, velocity, ns


def extrema(t, x):
    """Return times and values of the interior extrema of x, refined by a parabola."""
    times, values = [], []
    for i in turning_points(x):
        t0, t1, t2 = t[i - 1:i + 2]
        y0, y1, y2 = x[i - 1:i + 2]
        # Vertex of the parabola through the three samples (unequal spacing).
        a = np.polyfit([t0 - t1, 0.0, t2 - t1], [y0, y1, y2], 2)
        if a[0] == 0.0:
            times.append(t1)
            values.append(y1)
            continue
        s = -a[1] / (2.0 * a[0])
        times.append(t1 + s)
        values.append(np.polyval(a, s))
    return np.array(times), np.array(values)


def hip_gait(messages):
    """Return (amplitude [rad], period [s], number of extrema) of the hip θ9 on the wire."""
    t, position, _, _ = arrays(messages)
    times, values = extrema(t, position[:, HIP])
    assert len(times) >= 2, f'only {len(times)} hip extrema in {t[-1]:.2f} s'
    assert np.all(np.sign(values[1:]) != np.sign(values[:-1])), values
    amplitude = float(np.mean(np.abs(np.diff(values))) / 2.0)
    period = float(2.0 * np.mean(np.diff(times)))
    return amplitude, period, len(times)


def residuals(messages, omega, hip_amplitude, dt=1e-3, kicks=None):
    """
    Return, per consecutive pair of messages, message[k + 1] minus the core's prediction.

    The prediction integrates message k's state (rad, rad/s) over the stamp gap with a
    generator of gait (omega [rad/s], hip_amplitude [rad]); shape (n - 1, 6): three angle
    then three velocity residuals. ``kicks`` maps k to a (6,) kick added to message k's state
    first.
    """
    net = load_network(None)
    gen = PatternGenerator(net, omega=omega,
                           hip_amplitude=hip_amplitude * unit_factor('rad', net.unit), dt=dt)
    _, position, velocity, ns = arrays(messages)
    out = np.zeros((len(messages) - 1, 6))
    for k in range(len(messages) - 1):
        gen.t = 0.0
        kick = (kicks or {}).get(k, np.zeros(6))
        gen.set_state(position[k] + kick[:3], velocity[k] + kick[3:], unit='rad')
        gen.advance_to((ns[k + 1] - ns[k]) * 1e-9)
        theta, dtheta = gen.state_in('rad')
        out[k, :3] = position[k + 1] - theta
        out[k, 3:] = velocity[k + 1] - dtheta
    return out


def start(ros, launch, namespace, *ros_args, executor=None, label=None):
    """Start cpg_node in ``namespace``; return (process, recorder) after the first message."""
    recorder = ros.recorder(f'{namespace}/joint_references')
    args = ['--executor', executor] if executor else []
    args += ['--ros-args', '-r', f'__ns:={namespace}', *ros_args]
    process = launch(*args, label=label or namespace.strip('/').replace('/', '_'))
    try:
        received, _ = recorder.wait_for(1)
    except pytest.fail.Exception as failure:  # say what the node and discovery were doing
        state = 'running' if process.popen.poll() is None else f'exit {process.popen.returncode}'
        found = ros.node.count_publishers(recorder.topic)
        pytest.fail(f'{failure}: {process.label} {state}, {found} publisher(s) of '
                    f'{recorder.topic} known to the test process; its stderr:\n'
                    f'{process.stderr[-3000:]}')
    process.first_message_after = received - process.started_at
    return process, recorder


def check_messages(messages, names=DEFAULT_NAMES):
    assert messages, 'no messages'
    for m in messages:
        assert list(m.name) == names
        assert len(m.position) == 3 and len(m.velocity) == 3 and len(m.effort) == 0
        assert all(math.isfinite(v) for v in list(m.position) + list(m.velocity))
    ns = stamps_ns(messages)
    assert np.all(np.diff(ns) > 0), 'stamps must increase'


def wait_for_span(recorder, since, seconds):
    """Wait until the messages received since ``since`` span ``seconds`` of stamps."""
    def spanned():
        messages = recorder.messages(since=since)
        return len(messages) > 1 and \
            (stamps_ns(messages[-1:])[0] - stamps_ns(messages[:1])[0]) * 1e-9 >= seconds
    wait_until(spanned, TIMEOUT, f'{seconds:g} s of references')
    return recorder.messages(since=since)


def check_timer_period(messages, rate):
    """
    Assert the stamps come from a timer of ``rate`` Hz, with margins no load can break.

    A timer never fires early, so the median interval is at least about one period (half a
    period is the floor: a late tick may be followed by a quick one); and however loaded the
    machine, most ticks happen (the median interval is within a few periods). The achieved
    rate itself is a benchmark figure (bench/), not a test's.
    """
    intervals = np.diff(stamps_ns(messages)) * 1e-9
    assert len(intervals) >= 2, 'too few messages'
    assert np.median(intervals) >= 0.5 / rate, f'faster than {rate} Hz'
    assert np.median(intervals) <= 5.0 / rate, f'far slower than {rate} Hz'


def measured_rate(recorder, duration, start_ns=None):
    """
    Return (rate [Hz], messages) of the messages stamped within ``duration`` s of ``start_ns``.

    ``start_ns`` defaults to now (the node's clock is the system clock). The window is one of
    stamps, not of arrival times: it waits until a message stamped after its end has arrived,
    so a subscriber lagging behind a loaded machine still sees the whole window, and
    messages of an old rate that are still arriving after a change are not in it.
    """
    start_ns = time.time_ns() if start_ns is None else start_ns
    end_ns = start_ns + round(duration * 1e9)

    def last_stamp():
        last = recorder.last()
        return last is not None and stamps_ns([last])[0] >= end_ns

    wait_until(last_stamp, timeout=duration + TIMEOUT, what=f'{duration:g} s of messages')
    messages = [m for m in recorder.messages() if start_ns <= stamps_ns([m])[0] < end_ns]
    return len(messages) / duration, messages


def set_ok(ros, client, values, atomic=False):
    results = ros.set_parameters(client, values, atomic=atomic)
    for result in results:
        assert result.successful, f'{values}: refused: {result.reason}'


# -- the gait on the wire ---------------------------------------------------------------------

@pytest.fixture(scope='class')
def gait(ros, launch_node_class):
    process, recorder = start(
        ros, launch_node_class, '/gait', '--params-file', 'config/cpg_node.yaml',
        '-p', 'omega:=4.0')
    report('start to first message (100 Hz node, --params-file)',
           f'{process.first_message_after:.3f} s')
    rate, window = measured_rate(recorder, 3.0)
    return {'process': process, 'recorder': recorder, 'rate': rate, 'window': window}


class TestGait:
    """Default node (params file, omega 4 rad/s): content, rate, amplitude, period."""

    def test_rate_100hz(self, gait):
        report('achieved rate at 100 Hz (single executor)', f'{gait["rate"]:.1f} Hz')
        check_timer_period(gait['window'], 100.0)

    def test_message_content(self, gait):
        check_messages(gait['window'])
        t, position, velocity, _ = arrays(gait['window'])
        # Radians, not degrees: the knees' ranges of the preset (3 ... 61 deg, -61 ... -3 deg).
        assert 0.9 < position[:, 0].max() < 1.1 and 0.0 < position[:, 0].min() < 0.1
        assert -1.1 < position[:, 2].min() < -0.9 and -0.1 < position[:, 2].max() < 0.0
        assert np.abs(position[:, HIP]).max() < 0.8727 * 1.03
        # Velocities are rad/s: they match the derivative of the positions. A loaded machine
        # drops ticks, so the samples are unevenly spaced: the three-point formula for uneven
        # spacing keeps second order (a plain central difference across a 10 ms and a 60 ms
        # gap is off by ~(h2 - h1) / 2 * theta'' = 0.8 rad/s on the knees at omega 4).
        # Triples around a gap of more than 2 periods are left out: the formula's own error
        # (h1 h2 / 6 times the third derivative) would exceed the tolerance there.
        h1, h2 = (t[1:-1] - t[:-2])[:, None], (t[2:] - t[1:-1])[:, None]
        derivative = (-h2 / (h1 * (h1 + h2)) * position[:-2]
                      + (h2 - h1) / (h1 * h2) * position[1:-1]
                      + h1 / (h2 * (h1 + h2)) * position[2:])
        close = (np.maximum(h1, h2) <= 0.02)[:, 0]
        assert close.sum() >= 20, f'only {close.sum()} messages 10 ms apart'
        scale = np.abs(velocity).max(axis=0)
        error = np.abs(derivative - velocity[1:-1])[close].max(axis=0)
        assert np.all(error < 0.05 * scale), (error, scale)

    def test_hip_amplitude_and_period(self, gait):
        amplitude, period, count = hip_gait(gait['window'])
        report('hip amplitude / period at omega 4, A 0.8727 (start-up)',
               f'{amplitude:.4f} rad / {period:.4f} s ({count} extrema)')
        assert amplitude == pytest.approx(HIP_AMPLITUDE, rel=0.03)
        assert period == pytest.approx(2.0 * math.pi / 4.0, rel=0.02)

    def test_references_are_the_core_trajectory(self, gait):
        # Integrated to the clock: each message is the core's state at its stamp.
        res = residuals(gait['window'], 4.0, HIP_AMPLITUDE)
        assert np.abs(res).max() < EXACT
        # Stamped on the system clock: no stamp is before the process started or after its
        # message arrived. (How late a message arrives is the machine's load, not the node's.)
        wall_offset = time.time() - time.monotonic()
        started = gait['process'].started_at + wall_offset
        items = gait['recorder'].items()
        stamps = stamps_ns([msg for _, msg in items]) * 1e-9
        received = np.array([t for t, _ in items]) + wall_offset
        assert stamps.min() > started - 0.01
        assert np.all(stamps <= received + 0.01)

    def test_parameters_from_the_params_file(self, ros, gait):
        client = ros.parameter_client('/gait/cpg_node')
        names = [spec.name for spec in PARAMETERS]
        values = ros.get_parameters(client, names)
        expected = {spec.name: spec.default for spec in PARAMETERS}
        expected['omega'] = 4.0  # -p wins over the file
        assert values == expected
        output = gait['process'].output
        assert 'gait: omega 4 rad/s' in output and 'step length 0.625 m' in output


def test_params_file_holds_every_default():
    from cpg_gait.robot.robot_map import NOT_MAP_PARAMETERS
    text = open('config/cpg_node.yaml').read()
    params = yaml.safe_load(text)['/**']['ros__parameters']
    # set: only what a robot map cannot name; a value there would win over a map's own
    assert params == {name: SPECS[name].default for name in NOT_MAP_PARAMETERS}
    # the rest as comments, each at its default
    commented = {}
    for line in text.splitlines():
        name, colon, value = line.removeprefix('    # ').partition(': ')
        if line.startswith('    # ') and colon and name in SPECS:
            commented[name] = yaml.safe_load(value)
    assert commented == {spec.name: spec.default for spec in PARAMETERS
                         if spec.name not in NOT_MAP_PARAMETERS}


# -- rate --------------------------------------------------------------------------------------

@pytest.fixture(scope='class', params=['single', 'events'])
def fast_node(request, ros, launch_node_class):
    executor = request.param
    process, recorder = start(
        ros, launch_node_class, f'/rate_{executor}', '-p', 'omega:=4.0',
        '-p', 'publish_rate:=500.0', executor=executor)
    return {'executor': executor, 'process': process, 'recorder': recorder,
            'client': ros.parameter_client(f'/rate_{executor}/cpg_node')}


class TestRate:
    """500 Hz from the start, then 1000 Hz set at runtime, for both executors."""

    def test_500hz(self, fast_node):
        rate, window = measured_rate(fast_node['recorder'], 2.0)
        report(f'achieved rate at 500 Hz ({fast_node["executor"]} executor)', f'{rate:.1f} Hz')
        check_messages(window)
        check_timer_period(window, 500.0)
        assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT

    def test_1000hz_set_at_runtime(self, ros, fast_node):
        set_ok(ros, fast_node['client'], {'publish_rate': 1000.0})
        changed_ns = time.time_ns()  # the node's clock is the system clock
        rate, window = measured_rate(fast_node['recorder'], 2.0, changed_ns + 200_000_000)
        report(f'achieved rate at 1000 Hz ({fast_node["executor"]} executor)',
               f'{rate:.1f} Hz')
        check_messages(window)
        check_timer_period(window, 1000.0)
        # A late or dropped tick does not slow the gait: still exactly the core's trajectory.
        assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT

    def test_back_to_100hz(self, ros, fast_node):
        set_ok(ros, fast_node['client'], {'publish_rate': 100.0})
        changed_ns = time.time_ns()
        _, window = measured_rate(fast_node['recorder'], 1.0, changed_ns + 200_000_000)
        check_timer_period(window, 100.0)


# -- parameters --------------------------------------------------------------------------------

@pytest.fixture(scope='class')
def param_node(ros, launch_node_class):
    process, recorder = start(
        ros, launch_node_class, '/params', '-p', 'omega:=4.0', '-p', 'publish_rate:=200.0',
        '-p', 'transition_time:=0.5')
    return {'process': process, 'recorder': recorder,
            'client': ros.parameter_client('/params/cpg_node')}


BAD_VALUES = [
    ('omega', math.nan, 'nan'),
    ('omega', math.inf, 'inf'),
    ('omega', -math.inf, 'inf'),
    ('omega', 0.0, 'range'),
    ('omega', -1.0, 'range'),
    ('omega', 25.0, 'range'),
    ('omega', 4, 'type'),
    ('omega', '4.0', 'type'),
    ('omega', True, 'type'),
    ('hip_amplitude', math.nan, 'nan'),
    ('hip_amplitude', 0.0, 'range'),
    ('hip_amplitude', -0.5, 'range'),
    ('hip_amplitude', 2.0, 'range'),
    ('publish_rate', 0.0, 'range'),
    ('publish_rate', math.inf, 'inf'),
    ('publish_rate', 5000.0, 'range'),
    ('joint_names', ['a', 'b'], 'exactly 3'),
    ('joint_names', ['a', 'b', 'c', 'd'], 'exactly 3'),
    ('joint_names', ['a', 'a', 'b'], 'unique'),
    ('joint_names', ['a', '', 'b'], 'empty'),
    ('joint_names', 'abc', 'type'),
    ('network_file', '/tmp/other.yaml', 'read-only'),
    ('integration_step', 0.002, 'read-only'),
    ('transition_time', -1.0, 'range'),
    ('max_perturbation_velocity', math.inf, 'inf'),
    ('perturbation_enabled', 'yes', 'type'),
    ('phase_reset_spread', 0.0, 'range'),
    ('phase_reset_spread', math.nan, 'nan'),
]


class TestParameters:
    """Runtime changes of the gait as ros2 param set makes them, and every refusal."""

    def test_omega_and_hip_amplitude_changes(self, ros, param_node):
        client, recorder = param_node['client'], param_node['recorder']
        amplitude, period, _ = hip_gait(recorder.record(2.8))
        report('hip amplitude / period before (omega 4.0, A 0.8727)',
               f'{amplitude:.4f} rad / {period:.4f} s')
        assert amplitude == pytest.approx(HIP_AMPLITUDE, rel=0.03)
        assert period == pytest.approx(math.pi / 2.0, rel=0.02)

        set_ok(ros, client, {'omega': 2.0})
        time.sleep(0.8)  # transition_time 0.5 s
        amplitude, period, _ = hip_gait(recorder.record(3.4))
        report('hip amplitude / period after omega -> 2.0',
               f'{amplitude:.4f} rad / {period:.4f} s (expected pi)')
        assert amplitude == pytest.approx(HIP_AMPLITUDE, rel=0.03)
        assert period == pytest.approx(math.pi, rel=0.02)

        # Two parameters in one atomic call (omega back to 4, amplitude 30 deg).
        set_ok(ros, client, {'omega': 4.0, 'hip_amplitude': 0.5236}, atomic=True)
        time.sleep(0.8)
        window = recorder.record(2.8)
        amplitude, period, _ = hip_gait(window)
        report('hip amplitude / period after omega -> 4.0 and hip_amplitude -> 0.5236',
               f'{amplitude:.4f} rad / {period:.4f} s')
        assert amplitude == pytest.approx(0.5236, rel=0.03)
        assert period == pytest.approx(math.pi / 2.0, rel=0.02)
        assert np.abs(residuals(window, 4.0, 0.5236)).max() < EXACT
        assert ros.get_parameters(client, ['omega', 'hip_amplitude']) == {
            'omega': 4.0, 'hip_amplitude': 0.5236}
        assert param_node['process'].output.count('gait change to omega') == 2

    def test_refusals_leave_the_gait_unchanged(self, ros, param_node):
        client, recorder = param_node['client'], param_node['recorder']
        names = [spec.name for spec in PARAMETERS]
        before = ros.get_parameters(client, names)
        wait_until(lambda: recorder.count() > 0)
        start_time = time.monotonic()
        for name, value, words in BAD_VALUES:
            (result,) = ros.set_parameters(client, {name: value})
            assert not result.successful, f'{name} = {value!r} was accepted'
            assert result.reason, f'{name} = {value!r}: no reason'
            assert words in result.reason.lower(), f'{name} = {value!r}: {result.reason}'
        # Atomic: one bad value refuses the whole call.
        (result,) = ros.set_parameters(client, {'omega': 3.0, 'hip_amplitude': math.nan},
                                       atomic=True)
        assert not result.successful and result.reason
        report('refusals answered', f'{len(BAD_VALUES) + 1} in '
               f'{time.monotonic() - start_time:.3f} s')
        assert ros.get_parameters(client, names) == before
        # Still publishing, the very same gait: the core reproduces every message.
        _, window = measured_rate(recorder, 1.0)
        check_timer_period(window, 200.0)
        check_messages(window)
        assert np.abs(residuals(window, before['omega'], before['hip_amplitude'])).max() < EXACT
        assert 'parameter change refused' in param_node['process'].stderr

    def test_phase_reset_spread_is_taken_at_runtime(self, ros, param_node):
        client = param_node['client']
        set_ok(ros, client, {'phase_reset_spread': 0.25})
        wait_until(lambda: 'phase_reset_spread 0.25' in param_node['process'].stderr, TIMEOUT,
                   'the INFO of the change')
        set_ok(ros, client, {'phase_reset_spread': 1.0})

    def test_joint_names_change(self, ros, param_node):
        recorder, names = param_node['recorder'], ['left_knee', 'hips', 'right_knee']
        for change in (names, DEFAULT_NAMES):
            since = time.monotonic()
            set_ok(ros, param_node['client'], {'joint_names': change})
            # from the first reference that carries them (references in flight carry the
            # old ones), every one for 0.3 s of stamps
            first = wait_until(lambda: next((t for t, m in recorder.items(since=since)
                                             if list(m.name) == change), None),
                               TIMEOUT, f'a reference named {change}', poll=0.02)
            check_messages(wait_for_span(recorder, first, 0.3), change)


# -- perturbations -----------------------------------------------------------------------------

@pytest.fixture(scope='class')
def perturbed(ros, launch_node_class):
    process, recorder = start(
        ros, launch_node_class, '/perturb', '-p', 'omega:=4.0', '-p', 'publish_rate:=250.0')
    return {'process': process, 'recorder': recorder,
            'client': ros.parameter_client('/perturb/cpg_node'),
            'publisher': ros.publisher('/perturb/perturbation'),
            'diagnostics': Diagnostics(ros, '/perturb/cpg_node')}


def joint_state(names, position=(), velocity=()):
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    return msg


def kick_window(perturbed, messages, applied=0, refused=0, settle=0.3):
    """
    Publish ``messages`` 20 ms apart; return the references from before the first to after.

    After: once the node has counted ``applied`` and ``refused`` more perturbations (its
    /diagnostics, which count every one, where the log lines are throttled) and ``settle`` s
    of references stamped after that, however late a loaded machine delivers any of them.
    """
    recorder, diagnostics = perturbed['recorder'], perturbed['diagnostics']
    keys = ('perturbations_applied', 'perturbations_refused')
    before = diagnostics.counts(keys)
    start_time = time.monotonic()
    wait_until(lambda: len(recorder.items(since=start_time)) >= 20, TIMEOUT,
               '20 references before the kick', poll=0.02)
    sent = time.monotonic()
    for msg in messages:
        perturbed['publisher'].publish(msg)
        time.sleep(0.02)
    expected = [before[0] + applied, before[1] + refused]
    counted = wait_until(lambda: next((t for t, s in diagnostics.statuses(since=sent)
                                       if counts(s, keys) >= expected),
                                      None),
                         TIMEOUT, f'{applied} applied and {refused} refused perturbations',
                         poll=0.05)
    wait_for_span(recorder, counted, settle)
    window = recorder.messages(since=start_time)
    check_messages(window)
    assert diagnostics.counts(keys, since=counted) == expected, 'more perturbations counted'
    return window


class TestPerturbation:
    """Kicks that are applied (exactly) and kicks that are refused whole."""

    def test_velocity_kick_on_knee_b(self, perturbed):
        window = kick_window(perturbed, [joint_state(['knee_b'], velocity=[0.35])], applied=1)
        res = residuals(window, 4.0, HIP_AMPLITUDE)
        jumps = np.flatnonzero(np.abs(res).max(axis=1) > 1e-4)
        assert len(jumps) == 1, f'expected one kicked tick, got {jumps}'
        jump = res[jumps[0]]
        report('knee_b velocity jump after a 0.35 rad/s kick', f'{jump[3 + KNEE_B]:.4f} rad/s')
        assert jump[3 + KNEE_B] == pytest.approx(0.35, abs=0.02)
        assert np.abs(jump[[0, 1, 3, 4]]).max() < 0.01
        # Exactly +0.35 rad/s on knee_b at the node's last tick before the message arrived.
        kick = np.zeros(6)
        kick[3 + KNEE_B] = 0.35
        exact = residuals(window, 4.0, HIP_AMPLITUDE, kicks={jumps[0]: kick})
        assert np.abs(exact).max() < EXACT
        assert 'perturbation applied' in perturbed['process'].stderr

    def test_position_kick_on_hip(self, perturbed):
        window = kick_window(perturbed, [joint_state(['hip'], position=[0.1])], applied=1)
        res = residuals(window, 4.0, HIP_AMPLITUDE)
        jumps = np.flatnonzero(np.abs(res).max(axis=1) > 1e-4)
        assert len(jumps) == 1, f'expected one kicked tick, got {jumps}'
        assert res[jumps[0], HIP] == pytest.approx(0.1, abs=0.01)
        kick = np.zeros(6)
        kick[HIP] = 0.1
        exact = residuals(window, 4.0, HIP_AMPLITUDE, kicks={jumps[0]: kick})
        assert np.abs(exact).max() < EXACT

    def test_refused_perturbations(self, perturbed):
        bad = [
            joint_state(['knee_b'], velocity=[math.nan]),
            joint_state(['knee_b'], position=[math.inf]),
            joint_state(['knee_a'], velocity=[-math.inf]),
            joint_state(['knee_b'], position=[0.1, 0.1]),
            joint_state(['knee_a', 'knee_b'], velocity=[0.1]),
            joint_state(['ankle'], velocity=[0.1]),
            joint_state(['knee_b', 'knee_b'], velocity=[0.1, 0.1]),
            joint_state(['knee_a', 'hip', 'knee_b', 'knee_c'], velocity=[0.1] * 4),
            joint_state(['knee_b'], velocity=[2.5]),
            joint_state(['hip'], position=[0.4]),
            joint_state(['knee_a', 'knee_b'], velocity=[0.1, 2.01]),  # refused whole
        ]
        window = kick_window(perturbed, bad, refused=len(bad))
        assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
        assert 'perturbation refused' in perturbed['process'].stderr

    def test_perturbation_disabled(self, ros, perturbed):
        set_ok(ros, perturbed['client'], {'perturbation_enabled': False})
        window = kick_window(perturbed, [joint_state(['knee_b'], velocity=[0.35])], refused=1)
        set_ok(ros, perturbed['client'], {'perturbation_enabled': True})
        assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
        assert 'perturbation_enabled is false' in perturbed['process'].stderr


# -- start-up ----------------------------------------------------------------------------------

def test_params_file_and_overrides(ros, launch_node, tmp_path):
    params = tmp_path / 'params.yaml'
    params.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'omega': 3.0, 'hip_amplitude': 0.7, 'publish_rate': 50.0, 'transition_time': 2.0,
        'joint_names': ['l_knee', 'hips', 'r_knee']}}}))
    process, recorder = start(ros, launch_node, '/startup', '--params-file', str(params),
                              '-p', 'omega:=4.0', '-p', 'joint_names:=[xa, yb, zc]')
    client = ros.parameter_client('/startup/cpg_node')
    values = ros.get_parameters(
        client, ['omega', 'hip_amplitude', 'publish_rate', 'transition_time', 'joint_names'])
    assert values == {'omega': 4.0, 'hip_amplitude': 0.7, 'publish_rate': 50.0,
                      'transition_time': 2.0, 'joint_names': ['xa', 'yb', 'zc']}
    _, window = measured_rate(recorder, 1.0)
    check_messages(window, ['xa', 'yb', 'zc'])
    check_timer_period(window, 50.0)


BAD_STARTUPS = [
    (['-p', 'omega:=-1.0'], 'omega'),
    (['-p', 'omega:=.nan'], 'omega'),
    (['-p', 'omega:=0.0'], 'omega'),
    (['-p', 'omega:=2'], 'omega'),
    (['-p', 'hip_amplitude:=.inf'], 'hip_amplitude'),
    (['-p', 'publish_rate:=5000.0'], 'publish_rate'),
    (['-p', 'joint_names:=[a, b]'], 'joint_names'),
    (['-p', 'joint_names:=[a, a, b]'], 'joint_names'),
    (['-p', 'integration_step:=1.0'], 'integration_step'),
    (['-p', 'network_file:=/nonexistent/net.yaml'], 'network'),
    (['-p', 'joint_names:=[x, y, z]'], 'arguments'),  # YAML reads y as a boolean
]


def test_bad_startup_values_exit_with_one_clear_line(launch_node):
    # three at a time: 11 participants created at once on 2 cores once stalled for > 15 s
    longest = 0.0
    for batch in range(0, len(BAD_STARTUPS), 3):
        longest = max(longest, _check_bad_startups(launch_node, batch,
                                                   BAD_STARTUPS[batch:batch + 3]))
    report('bad start-up value: slowest exit', f'{longest:.2f} s after start')


def _check_bad_startups(launch_node, first, cases):
    """Start ``cases`` at once; check each exits with one ERROR line; return the slowest."""
    longest = 0.0
    processes = [(launch_node('--ros-args', *args, label=f'bad_{first + i}'), words)
                 for i, (args, words) in enumerate(cases)]
    for process, words in processes:
        code = process.wait()
        longest = max(longest, time.monotonic() - process.started_at)
        assert code != 0, process.output
        stderr = process.stderr
        assert 'Traceback' not in stderr, stderr
        errors = [line for line in stderr.splitlines() if 'ERROR' in line]
        assert len(errors) == 1 and words in errors[0], stderr
    return longest


# -- names -------------------------------------------------------------------------------------

def test_remapping_and_namespace(ros, launch_node):
    remapped = ros.recorder('/robot/refs')
    walker = ros.recorder('/walker/joint_references')
    first = launch_node('--ros-args', '-r', 'joint_references:=/robot/refs',
                        '-r', '__node:=other', label='remapped')
    second = launch_node('--ros-args', '-r', '__ns:=/walker', label='walker')
    remapped.wait_for(1)
    walker.wait_for(1)
    check_messages(remapped.record(0.2))
    ros.parameter_client('/other')
    ros.parameter_client('/walker/cpg_node')
    # The walker's perturbation input is in its namespace.
    ros.publisher('/walker/perturbation')
    names = ros.node.get_node_names_and_namespaces()
    assert ('other', '/') in names and ('cpg_node', '/walker') in names
    assert first.popen.poll() is None and second.popen.poll() is None


# -- shutdown ----------------------------------------------------------------------------------

def test_sigint_and_sigterm_end_the_node_cleanly_within_a_second(ros, launch_node):
    runs = []
    for executor in ('single', 'events'):
        for sig in (signal.SIGINT, signal.SIGTERM):
            label = f'stop_{executor}_{sig.name.lower()}'
            recorder = ros.recorder(f'/{label}/joint_references')
            process = launch_node('--executor', executor, '--ros-args', '-r', f'__ns:=/{label}',
                                  label=label)
            runs.append((executor, sig, process, recorder))
    for executor, sig, process, recorder in runs:
        recorder.wait_for(1)
    for executor, sig, process, recorder in runs:
        code = process.stop(sig)
        process.check_clean_exit(code)
        report(f'{sig.name} to exit ({executor} executor)', f'{process.stopped_in:.3f} s')


# -- simulated time ------------------------------------------------------------------------------

def test_use_sim_time_follows_clock_and_survives_a_jump_back(ros, launch_node):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    clock = ros.publisher('/clock', Clock, wait=False)
    recorder = ros.recorder('/sim/joint_references')
    process = launch_node('--ros-args', '-r', '__ns:=/sim', '-p', 'use_sim_time:=true',
                          '-p', 'omega:=4.0', label='sim')
    wait_until(lambda: clock.get_subscription_count() > 0, TIMEOUT, 'cpg_node on /clock')
    recorder.wait_for_publisher()
    assert recorder.count() == 0  # no /clock yet: no time, no references

    def run_clock(start_ns, steps):
        for k in range(steps):
            ns = start_ns + k * 5_000_000
            clock.publish(Clock(clock=Time(sec=ns // 1_000_000_000,
                                           nanosec=ns % 1_000_000_000)))
            time.sleep(0.005)

    def before_and_after_the_jump():
        # by stamp, not by arrival: a loaded machine delivers the last forward tick late
        messages = recorder.messages()
        return ([m for m in messages if m.header.stamp.sec >= 100],
                [m for m in messages if m.header.stamp.sec < 100])

    run_clock(100 * 10**9, 150)
    recorder.wait_for(1)
    run_clock(50 * 10**9, 100)  # time jumps back by about 50.75 s
    wait_until(lambda: len(before_and_after_the_jump()[1]) > 10)
    forward, back = before_and_after_the_jump()
    check_messages(forward)
    check_messages(back)
    assert 100.0 <= forward[0].header.stamp.sec + 1e-9 * forward[0].header.stamp.nanosec
    assert back[0].header.stamp.sec == 50
    # Sim time drives the gait: the messages are the core's trajectory on sim-time stamps.
    assert np.abs(residuals(forward, 4.0, HIP_AMPLITUDE)).max() < EXACT
    assert np.abs(residuals(back, 4.0, HIP_AMPLITUDE)).max() < EXACT
    # No jump in the references across the jump back: at most one tick of motion.
    step = np.abs(np.array(back[0].position) - np.array(forward[-1].position)).max()
    assert step < 0.05
    assert 'clock jumped back' in process.stderr


def test_the_gait_follows_the_clock_at_the_smallest_step_and_lowest_rate(ros, launch_node):
    """
    integration_step 1e-4 s at 1 Hz: every 1 s gap is 10 000 steps, all of them integrated.

    A cap of 5000 sub-steps per tick used to integrate half of each gap: the hip ran at half
    speed (at omega = pi the stamps 0, 1, 2 s gave +0.873, -0.006, -0.873 rad).
    """
    omega = math.pi
    recorder = ros.recorder('/slow/joint_references')
    launch_node('--ros-args', '-r', '__ns:=/slow', '-p', 'integration_step:=0.0001',
                '-p', 'publish_rate:=1.0', '-p', f'omega:={omega!r}', label='slow')
    recorder.wait_for(3, timeout=20.0)
    window = recorder.messages()[:3]
    res = residuals(window, omega, HIP_AMPLITUDE, dt=1e-4)
    report('1 Hz at 1e-4 s: largest residual against the core', f'{np.abs(res).max():.2e}')
    assert np.abs(res).max() < EXACT
    _, position, _, _ = arrays(window)
    # half a period apart: the hip alternates between its extremes' neighbourhoods
    assert np.all(np.abs(np.abs(position[:, HIP]) - np.abs(position[0, HIP])) < 0.05)


def test_networks_that_load_but_cannot_be_integrated_are_refused(launch_node, tmp_path):
    preset = default_network_path().read_text()
    cases = []
    for name, old, new, words in (
            ('delta', 'delta: 0.1,', 'delta: 1e308,', 'too fast to integrate'),
            ('multiple', 'multiple: 1,', 'multiple: 1000000,', 'too fast to integrate'),
            ('rad', 'unit: deg', 'unit: rad', 'beyond +-pi rad')):
        path = tmp_path / f'{name}.yaml'
        path.write_text(preset.replace(old, new, 1))
        cases.append((['-p', f'network_file:={path}'], words))
    _check_bad_startups(launch_node, 100, cases)
