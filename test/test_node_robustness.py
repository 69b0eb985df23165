"""
``cpg_node`` under abuse over real DDS.

A kick the guard could not hold (refused up front) and one it holds; a flood of perturbation
messages from another process (``flood_publisher.py``); a SIGSTOP stall of 2 s; SIGINT /
SIGTERM right after start, while publishing and during a flood (exit 0, no traceback, no
Fast DDS shared memory left in ``/dev/shm`` by the node). Waits are on events with the
conftest timeouts; the flood and the stall are fixed-length windows.
"""

import json
import math
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from conftest import log_time
from conftest import report
from conftest import TIMEOUT
from conftest import wait_until
import numpy as np
import pytest
from test_node import arrays
from test_node import check_messages
from test_node import check_timer_period
from test_node import EXACT
from test_node import hip_gait
from test_node import joint_state
from test_node import residuals
from test_node import stamps_ns
from test_node import start
from test_node import wait_for_span

HIP = 1
HIP_AMPLITUDE = 0.8727
FLOOD = Path(__file__).resolve().parent / 'flood_publisher.py'
RATE = 100.0


pytestmark = pytest.mark.ros


# -- Fast DDS shared memory -------------------------------------------------------------------

SHM = Path('/dev/shm')
SHM_PREFIXES = ('fastrtps_', 'fast_datasharing', 'sem.fastrtps_', 'sem.fast_datasharing')


def shm_files():
    """Return the names of the Fast DDS files in /dev/shm."""
    return {p.name for p in SHM.iterdir() if p.name.startswith(SHM_PREFIXES)}


def segment_of(name):
    """Return the segment a file belongs to (``x`` for ``x``, ``x_el``, ``sem.x_mutex``)."""
    if name.startswith('sem.'):
        name = name[len('sem.'):]
    for suffix in ('_el', '_mutex'):
        if name.endswith(suffix):
            name = name[:-len(suffix)]
    return name


def shm_used_by(pid, locks_only=False):
    """
    Return the Fast DDS segments that process ``pid`` maps or holds open.

    With ``locks_only``, those whose lock file (``x_el``) it holds open: the segments it
    created (its data segment) or listens on (its ports), not those it only writes to or
    reads from.
    """
    names = set()
    try:
        if not locks_only:
            with open(f'/proc/{pid}/maps') as f:
                for line in f:
                    at = line.find('/dev/shm/')
                    if at >= 0:
                        names.add(line[at + len('/dev/shm/'):].strip().replace(' (deleted)', ''))
        for fd in os.listdir(f'/proc/{pid}/fd'):
            try:
                target = os.readlink(f'/proc/{pid}/fd/{fd}')
            except OSError:
                continue
            if target.startswith('/dev/shm/') and (not locks_only or target.endswith('_el')):
                names.add(target[len('/dev/shm/'):])
    except OSError:  # the process is gone (or not ours to read)
        pass
    return {segment_of(n) for n in names if n.startswith(SHM_PREFIXES)}


def shm_in_use():
    """Return the Fast DDS segments some live process maps or holds open."""
    used = set()
    for pid in os.listdir('/proc'):
        if pid.isdigit():
            used |= shm_used_by(pid)
    return used


def stale_files(created_after=None):
    """
    Return {name: ctime} of the Fast DDS files of /dev/shm that no live process uses.

    Only those created since ``created_after`` (a ``time.time()``) if given.
    """
    used = shm_in_use()
    stale = {}
    for name in shm_files():
        if segment_of(name) in used:
            continue
        try:
            ctime = (SHM / name).stat().st_ctime
        except OSError:  # removed meanwhile
            continue
        if created_after is None or ctime >= created_after:
            stale[name] = ctime
    return stale


def owned_segments(segments, existing):
    """
    Return those of a node's locked ``segments`` that are its own, not shared with others.

    ``segments`` are those whose lock file it held (``shm_used_by(pid, locks_only=True)``).
    Its own are its data segment (``fastrtps_`` and 16 hex digits: a random id) and its
    ports in this session's ROS domain (7400 + 250 d ... + 249: its unicast ports; others,
    like ``fastrtps_port7000``, are listened on by every participant of the machine,
    whatever its domain), less the ``existing`` segments from before it started.
    """
    base = 7400 + 250 * int(os.environ['ROS_DOMAIN_ID'])
    own = set()
    for segment in segments - existing:
        if re.fullmatch(r'fastrtps_[0-9a-f]{16}', segment):
            own.add(segment)
        port = re.fullmatch(r'fastrtps_port(\d+)', segment)
        if port and base <= int(port.group(1)) < base + 250:
            own.add(segment)
    return own


def catches_sigterm(pid):
    """Return whether process ``pid`` has a handler for SIGTERM (its main() has begun)."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('SigCgt:'):
                    return bool((int(line.split()[1], 16) >> (signal.SIGTERM - 1)) & 1)
    except OSError:
        pass
    return False


# -- helpers for the node ---------------------------------------------------------------------

class Flood:
    """One ``flood_publisher.py`` process; its stdout in a file."""

    def __init__(self, topic, workdir, duration=5.0, mode='mixed', rate=0.0, at_least=0):
        self.stdout_path = Path(workdir) / f'flood_{topic.strip("/").replace("/", "_")}.out'
        self.stderr_path = self.stdout_path.with_suffix('.err')
        with open(self.stdout_path, 'wb') as out, open(self.stderr_path, 'wb') as err:
            self.popen = subprocess.Popen(
                [sys.executable, str(FLOOD), '--topic', topic, '--duration', str(duration),
                 '--mode', mode, '--rate', str(rate), '--at-least', str(at_least)],
                stdout=out, stderr=err,
                env=dict(os.environ))
        self.started = None

    def wait_started(self):
        """Wait until the flood runs; return its start on the monotonic clock."""
        def started():
            line = self.stdout_path.read_text().partition('\n')[0]
            return line.startswith('flooding ') and float(line.split()[1])
        self.started = wait_until(started, TIMEOUT, 'the flood publisher to start')
        self.started_ns = int(self.stdout_path.read_text().split()[2])
        assert self.popen.poll() is None, self.stderr_path.read_text()
        return self.started

    def result(self, timeout=TIMEOUT):
        """Wait for the end of the flood; return its JSON summary."""
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            pytest.fail('the flood publisher did not end')
        assert code == 0, self.stderr_path.read_text()
        return json.loads(self.stdout_path.read_text().strip().splitlines()[-1])

    def finish(self):
        """End the flood now (SIGUSR1: it still sends its ``at_least``); return its summary."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGUSR1)
        return self.result()

    def stop(self):
        """End the process if it still runs (SIGINT, SIGKILL as a last resort)."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(10.0)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(10.0)


def all_finite(messages):
    return all(math.isfinite(v) for m in messages for v in list(m.position) + list(m.velocity))


# -- the guard through the node ---------------------------------------------------------------

@pytest.mark.ros
def test_what_the_limits_accept_the_guard_holds_and_the_rest_is_refused(ros, launch_node):
    """
    A kick inside the limits is applied and kept; one the guard could not hold is refused.

    At omega 2 the hip moves at up to 1.75 rad/s: a +2 rad/s kick at full speed (inside the
    default max_perturbation_velocity) used to be logged "applied" and then undone by the
    guard. With the limit raised to 10 rad/s, a 10 rad/s kick would swing the hip beyond
    +-pi, or, still swinging from the first two, beyond what the guard holds: it is refused
    up front and the gait goes on untouched.
    """
    omega = 2.0
    process, recorder = start(ros, launch_node, '/guard', '-p', f'omega:={omega}')
    publisher = ros.publisher('/guard/perturbation')

    def kick_at_full_speed(velocity):
        # wait for the hip to move fast (near theta9 = 0) in the kick's direction
        def fast():
            last = recorder.messages()[-1:]
            return last and last[0].velocity[HIP] * velocity > 0 \
                and abs(last[0].velocity[HIP]) > 0.9 * HIP_AMPLITUDE * omega
        wait_until(fast, TIMEOUT, 'the hip at full speed')
        kicked_at = time.monotonic()
        publisher.publish(joint_state(['hip'], velocity=[velocity]))
        return kicked_at

    for kick in (2.0, -2.0):
        lines = process.stderr.count('perturbation applied')
        kicked_at = kick_at_full_speed(kick)
        wait_until(lambda: process.stderr.count('perturbation applied') > lines, TIMEOUT,
                   'the kick applied')
        # on stamps around the node's own log line: a loaded test process receives late, so
        # a span from its receipts could end before the kicked tick
        applied = log_time(process.stderr, 'perturbation applied', last=True)
        wait_until(lambda: (last := recorder.last()) is not None
                   and stamps_ns([last])[0] * 1e-9 >= applied + 1.0, TIMEOUT,
                   'the references of a second after the kick', poll=0.02)
        window = [m for m in recorder.messages(since=kicked_at - 1.0)
                  if applied - 0.5 <= stamps_ns([m])[0] * 1e-9 <= applied + 1.0]
        check_messages(window)
        t, position, velocity, _ = arrays(window)
        # applied whole and kept: one tick's jump of the kick's size, beside what the gait
        # itself moves the hip's velocity by over that tick (< 0.04 rad/s at 100 Hz, more
        # when a loaded machine ticks late; bounded by the ticks on either side, on stamps);
        # a loaded machine may also deliver the kick after the hip has slowed, so the peak
        # velocity alone says less
        change = np.diff(velocity[:, HIP]) * math.copysign(1.0, kick)
        k = int(np.argmax(change))
        assert 0 < k < len(change) - 1, 'the kick at the edge of the window'
        dt = np.diff(t)
        acceleration = max(abs(change[k - 1]) / dt[k - 1], abs(change[k + 1]) / dt[k + 1])
        own = acceleration * dt[k]
        report(f'kick {kick:+g} rad/s on the hip', f'jump {change[k]:.4f} rad/s over '
               f'{dt[k]:.4f} s, the gait itself up to {own:.4f} rad/s')
        assert own < 0.5, f'the gait moved the hip by {own:.3f} rad/s beside the kick'
        assert abs(change[k] - 2.0) < 0.1 + own, \
            f'no kick of 2 rad/s on the hip: largest jump {change[k]:.3f} over {dt[k]:.4f} s'
        assert np.abs(position).max() < math.pi
    assert 'left its bounds' not in process.stderr

    client = ros.parameter_client('/guard/cpg_node')
    (result,) = ros.set_parameters(client, {'max_perturbation_velocity': 10.0})
    assert result.successful, result.reason
    kicked_at = time.monotonic()
    publisher.publish(joint_state(['hip'], velocity=[10.0]))
    # which of the two reasons comes first depends on the phase the kick meets (seen under
    # load: the guard's hold, 'would swing 387 deg about its centre, beyond the 381 deg')
    refused = re.compile(r'perturbation refused: theta9 would swing (beyond|[0-9.]+ deg)')
    wait_until(lambda: refused.search(process.stderr), TIMEOUT,
               f'the refusal; stderr: {process.stderr[-2000:]}')
    window = wait_for_span(recorder, kicked_at, 1.0)
    check_messages(window)
    assert 'left its bounds' not in process.stderr


# -- a flood of perturbations -----------------------------------------------------------------

#: Flood rates [msg/s] per executor: as fast as one process can send for the default
#: executor; the EventsExecutor runs its events in order at ~100 us each, so above ~10 000
#: messages a second its timer starves (docs/node.md, executors): 3000 a second there (before
#: the node's own log throttle, 2000 a second already cut it to 40 Hz).
FLOOD_RATES = {'single': 0.0, 'events': 3000.0}


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('executor', ['single', 'events'])
def test_flood_of_perturbations(ros, launch_node, tmp_path, executor):
    namespace = f'/flood_{executor}'
    process, recorder = start(ros, launch_node, namespace, '-p', 'omega:=4.0',
                              executor=executor)
    client = ros.parameter_client(f'{namespace}/cpg_node')
    # it floods for 5 s, and on until a second of references after the change was received
    # (60 s at most)
    flood = Flood(f'{namespace}/perturbation', tmp_path, duration=60.0,
                  rate=FLOOD_RATES[executor])
    try:
        flood.wait_started()
        time.sleep(1.0)  # fixed-length flood window: one second into it
        asked, asked_ns = time.monotonic(), time.time_ns()
        (result,) = ros.set_parameters(client, {'joint_names': ['knee_a', 'pelvis', 'knee_b']})
        answered = time.monotonic() - asked
        assert result.successful, result.reason
        # by stamp: this process's own subscriber lags behind the flood on a loaded machine
        renamed_ns = wait_until(
            lambda: next((stamps_ns([m])[0] for _, m in recorder.items(since=asked)
                          if list(m.name) == ['knee_a', 'pelvis', 'knee_b']), None),
            TIMEOUT, 'references with the new joint names')
        renamed = (renamed_ns - asked_ns) * 1e-9
        wait_until(lambda: stamps_ns([recorder.last()])[0] >= renamed_ns + 1e9
                   and time.monotonic() >= flood.started + 5.0, TIMEOUT + 5.0,
                   'a second of references with the new names', poll=0.02)
        stats = flood.finish()
    finally:
        flood.stop()
    items = recorder.items()
    messages = [m for _, m in items]
    assert all_finite(messages), 'a non-finite reference was published'
    stamps = stamps_ns(messages)
    inside = (stamps >= stats['start_ns']) & (stamps <= stats['end_ns'])
    duration = (stats['end_ns'] - stats['start_ns']) * 1e-9
    rate = inside.sum() / duration
    intervals = np.diff(stamps[inside]) * 1e-6
    report(f'flood ({executor} executor): perturbation messages sent',
           f'{stats["sent"]} in {stats["duration_s"]:.2f} s = {stats["rate_hz"]:.0f} msg/s '
           f'({stats["valid"]} valid, {stats["invalid"]} invalid)')
    report(f'flood ({executor} executor): node rate during the flood',
           f'{rate:.1f} Hz (target {RATE:g}), interval p50 / p99 / max '
           f'{np.percentile(intervals, 50):.1f} / {np.percentile(intervals, 99):.1f} / '
           f'{intervals.max():.1f} ms')
    report(f'flood ({executor} executor): SetParameters answered / in effect (stamp)',
           f'{answered * 1e3:.0f} ms / {renamed * 1e3:.0f} ms after the call')
    # still publishing through the flood and after it, each tick once (how fast and how
    # evenly, the achieved rate and its gaps, are bench/'s figures: a loaded machine may
    # starve any stretch of it): references inside it, later ones after it, stamps rising
    assert inside.sum() > 1, 'no references during the flood'
    wait_until(lambda: stamps_ns([recorder.messages()[-1]])[0] > stats['end_ns'], TIMEOUT,
               'references after the flood')
    assert np.all(np.diff(stamps) > 0), 'a tick published twice or out of order'
    # how long the answer and the change took are bench/'s figures (reported above)
    assert renamed_ns < stats['end_ns'], 'the change took no effect during the 60 s flood'
    stderr = process.stderr
    assert 'perturbation refused' in stderr and 'perturbation applied' in stderr
    # Throttled: at most about one line of each kind per second, not one per message.
    assert stderr.count('perturbation refused') <= 2 * stats['duration_s'] + 4
    # Only the tiny kicks were applied: against the core re-integrated from each message,
    # the next one differs by their sum in knee_a's velocity and by nothing else.
    flood_window = [m for m, keep in zip(messages, inside) if keep]
    for names in (['knee_a', 'hip', 'knee_b'], ['knee_a', 'pelvis', 'knee_b']):
        part = [m for m in flood_window if list(m.name) == names]
        res = np.abs(residuals(part, 4.0, HIP_AMPLITUDE))
        others = np.delete(res, 3, axis=1)
        report(f'flood ({executor} executor): residual against the core, knee_a velocity '
               f'/ the rest', f'{res[:, 3].max():.2e} rad/s / {others.max():.2e}')
        assert res[:, 3].max() < 0.01
        # a kick of dv at most one stamp gap before the message moves the rest (knee_a's
        # angle most: dv times the time since the kick) by dv times the gap, or less; a
        # loaded machine stretches gaps, so the bound is per message
        gaps = np.diff(stamps_ns(part)) * 1e-9
        bound = 1e-5 + res[:, 3] * (gaps + 0.02)
        assert np.all(others.max(axis=1) < bound), (others.max(axis=1) - bound).max()
    # Still publishing the gait after the flood.
    check_messages(wait_for_span(recorder, time.monotonic(), 0.5),
                   ['knee_a', 'pelvis', 'knee_b'])


# -- a stalled process ------------------------------------------------------------------------

@pytest.mark.ros
@pytest.mark.slow
def test_stall_is_integrated_through_without_a_burst(ros, launch_node):
    omega = 4.0
    process, recorder = start(ros, launch_node, '/stall', '-p', f'omega:={omega}')
    wait_for_span(recorder, None, 0.5)
    pid = process.popen.pid
    os.kill(pid, signal.SIGSTOP)
    stopped = time.monotonic()
    try:
        time.sleep(2.0)  # fixed-length stall
    finally:
        os.kill(pid, signal.SIGCONT)

    def two_cycles_after_the_gap():
        # on stamps: a loaded test process may receive what came before the stall late, so
        # a span from the receipts held too little after it for two hip extrema
        messages = recorder.messages(since=stopped - 0.5)
        stamps = stamps_ns(messages)
        if len(stamps) < 3:
            return None
        k = int(np.argmax(np.diff(stamps)))
        return messages if (stamps[-1] - stamps[k + 1]) * 1e-9 >= 4 * math.pi / omega else None

    window = wait_until(two_cycles_after_the_gap, 2 * TIMEOUT, 'two hip cycles after the stall')
    check_messages(window)
    stamps = stamps_ns(window)
    gaps = np.diff(stamps) * 1e-9
    k = int(np.argmax(gaps))
    # stale ticks published at once after SIGCONT would carry stamps close together
    burst = int(np.count_nonzero((stamps[k + 1:] - stamps[k + 1]) * 1e-9 < 0.1))
    report('stall: SIGSTOP 2 s, stamp gap / messages stamped in the first 100 ms after it',
           f'{gaps[k]:.3f} s / {burst} (rate x 0.1 s = {RATE * 0.1:g})')
    assert gaps[k] >= 1.9
    assert burst <= RATE * 0.1 + 3, 'a burst of stale messages after the stall'
    # Continuous in the gait's sense: the first message after the stall is the core
    # integrated through the 2 s from the last one before it, and so is every other one.
    res = residuals(window, omega, HIP_AMPLITUDE)
    report('stall: largest residual against the core across the stall',
           f'{np.abs(res).max():.2e}')
    assert np.abs(res).max() < EXACT
    after = window[k + 1:]
    amplitude, period, count = hip_gait(after)
    report('stall: hip amplitude of the cycle after it',
           f'{amplitude:.4f} rad ({100 * (amplitude / HIP_AMPLITUDE - 1):+.2f} %)')
    assert amplitude == pytest.approx(HIP_AMPLITUDE, rel=0.03)
    rate = (len(after) - 1) / ((stamps_ns(after[-1:])[0] - stamps_ns(after[:1])[0]) * 1e-9)
    report('stall: rate after it', f'{rate:.1f} Hz')
    check_timer_period(after, RATE)


# -- signals ----------------------------------------------------------------------------------

SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: When to signal a starting node: (moment, delay [s]). 'main': its main() has begun (it
#: handles SIGTERM from then on; before, Python is importing: see docs/node.md, shutdown);
#: 'node': the node is created (its start-up INFO line), its first tick is due.
EARLY = (('main', 0.0), ('main', 0.03), ('node', 0.0))


#: Fast DDS files of /dev/shm that no live process used after a node's exit but that were not
#: the node's own: not attributable to it (a sender can re-create the port of a participant
#: that just left; ports like fastrtps_port7000 are shared by all; other sessions share
#: /dev/shm): counted, reported.
UNATTRIBUTED = set()


def check_stopped(process, code, segments, existing, started_at, exited_at):
    """
    Assert a clean exit, and that the node's own Fast DDS files in /dev/shm are gone.

    ``segments``: those whose lock files the node held open (its /proc/<pid>/fd);
    ``existing``: the segments of /dev/shm before it started. Each of its own segments
    (:func:`owned_segments`) must be gone after the exit, or used by a live process, or be
    a new file of the same name made after the exit (by a sender to a port that just left).
    """
    process.check_clean_exit(code)
    own = owned_segments(segments, existing)
    stale = stale_files(created_after=started_at)
    left = sorted(n for n, ctime in stale.items()
                  if segment_of(n) in own and ctime <= exited_at)
    assert not left, (f'{process.label} left its Fast DDS files in /dev/shm: {left} '
                      f'(its own: {sorted(own)})')
    UNATTRIBUTED.update(set(stale) - set(left))
    return own


@pytest.mark.ros
@pytest.mark.slow
def test_signal_right_after_start(ros, launch_node):
    started_at = time.time()
    existing = {segment_of(n) for n in shm_files()}
    runs = []
    for sig in SIGNALS:
        for moment, delay in EARLY:
            label = f'early_{sig.name.lower()}_{moment}_{round(delay * 1000)}ms'
            recorder = ros.recorder(f'/{label}/joint_references')
            process = launch_node('--ros-args', '-r', f'__ns:=/{label}', label=label)
            runs.append({'sig': sig, 'moment': moment, 'delay': delay, 'process': process,
                         'recorder': recorder, 'at': None})
    pending = list(runs)
    deadline = time.monotonic() + 2 * TIMEOUT
    while pending:
        now = time.monotonic()
        for run in list(pending):
            process = run['process']
            assert process.popen.poll() is None, f'{process.label} ended:\n{process.output}'
            if run['at'] is None:
                if run['moment'] == 'main':
                    reached = catches_sigterm(process.popen.pid)
                else:
                    reached = 'gait: omega' in process.stderr
                run['at'] = now if reached else None
            if run['at'] is not None and now >= run['at'] + run['delay']:
                run['segments'] = shm_used_by(process.popen.pid, locks_only=True)
                run['messages'] = run['recorder'].count()
                process.popen.send_signal(run['sig'])
                pending.remove(run)
        if now > deadline:
            pytest.fail(f'{len(pending)} node(s) did not start')
        time.sleep(0.0005)
    # The participant may come into being after the signal: collect what each node maps or
    # holds open until it has exited.
    alive = list(runs)
    deadline = time.monotonic() + TIMEOUT
    while alive and time.monotonic() < deadline:
        for run in list(alive):
            if run['process'].popen.poll() is not None:
                run['exited'] = time.time()
                alive.remove(run)
            else:
                run['segments'] |= shm_used_by(run['process'].popen.pid, locks_only=True)
        time.sleep(0.0005)
    codes = [run['process'].wait() for run in runs]  # all gone before /dev/shm is checked
    for run, code in zip(runs, codes):
        run['own'] = check_stopped(run['process'], code, run['segments'], existing,
                                   started_at, run.get('exited', time.time()))
    words = ', '.join(f'{r["sig"].name} at {r["moment"]} +{r["delay"] * 1e3:.0f} ms '
                      f'({"after" if r["messages"] else "before"} the first message, '
                      f'{len(r["own"])} own shm segments released)' for r in runs)
    report('signal right after start: exit 0, no traceback, no shm left', words)
    assert all(r['messages'] == 0 for r in runs if r['moment'] == 'main')


@pytest.mark.ros
@pytest.mark.slow
def test_signal_while_publishing(ros, launch_node):
    started_at = time.time()
    existing = {segment_of(n) for n in shm_files()}
    runs = [(sig, *start(ros, launch_node, f'/pub_{sig.name.lower()}')) for sig in SIGNALS]
    for sig, process, recorder in runs:
        wait_until(lambda: recorder.count() >= 20, TIMEOUT, 'references')
        segments = shm_used_by(process.popen.pid, locks_only=True)
        code = process.stop(sig)
        own = check_stopped(process, code, segments, existing, started_at, time.time())
        assert own, 'the node had Fast DDS shared memory of its own'
        report(f'{sig.name} while publishing: exit', f'{code} in {process.stopped_in:.3f} s, '
               f'{len(own)} own shm segments released')


@pytest.mark.ros
@pytest.mark.slow
def test_signal_during_a_flood(ros, launch_node, tmp_path):
    started_at = time.time()
    existing = {segment_of(n) for n in shm_files()}
    nodes = [(sig, *start(ros, launch_node, f'/flood_{sig.name.lower()}')) for sig in SIGNALS]
    floods = []
    try:
        for sig, process, recorder in nodes:
            # one flood at a time, lasting until its node is stopped (capped at a minute): the
            # signal comes during it however long a busy machine takes to get there
            flood = Flood(f'/flood_{sig.name.lower()}/perturbation', tmp_path, duration=60.0)
            floods.append(flood)
            began = flood.wait_started()
            # a reference received a second into the flood (a busy machine may starve the node
            # for a while: wait for it, not a fixed window), then the signal while it lasts
            heard = wait_until(lambda: recorder.items(since=began + 1.0), TIMEOUT,
                               'a reference during the flood')
            assert flood.popen.poll() is None, 'the flood ended before the signal'
            segments = shm_used_by(process.popen.pid, locks_only=True)
            code = process.stop(sig)
            own = check_stopped(process, code, segments, existing, started_at, time.time())
            report(f'{sig.name} during a flood: exit', f'{code} in {process.stopped_in:.3f} s, '
                   f'{len(own)} own shm segments released')
            assert heard[0][0] < flood.finish()['end_monotonic'], 'publishing during the flood'
    finally:
        for flood in floods:
            flood.stop()
    report('signals: new unused Fast DDS files in /dev/shm not owned by a node (10 cycles)',
           f'{len(UNATTRIBUTED)} {sorted(UNATTRIBUTED)}')
