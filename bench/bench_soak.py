"""
Soak: ``cpg_node`` at 1 kHz for a long run, measured by a subscriber in another process.

::

    bench_soak.py [--duration 600] [--rate 1000] [--executor single|events] [--window 60]
                  [--domain N] [--results bench/results.json]

Starts a subscriber process (this file with ``--subscribe``) and ``cpg_node`` at ``--rate``
in its own namespace, on its own ``ROS_DOMAIN_ID`` (default: derived from the process id)
with discovery on localhost. From the first message on, for ``--duration`` s, the subscriber
records the receive time and the stamp of every message, and this process samples the
node's VmRSS (``/proc/<pid>/status``) and CPU time once a second. Then the node gets SIGINT.

Reported: the rate (messages over the receive-time span), the inter-message interval p50,
p99 and max (receive times, and stamps: the node's own timing), ticks later than 1.5
periods, non-finite references, the node's CPU, and its RSS over the first and the last
``--window`` s (60 s, at most a third of the run so that the windows do not overlap):
median and max of each, the growth from the first median to the last, the slope of a
least-squares line through all samples after the first window, and whether memory grew
(the last window's median above the first window's max by more than 1 % and 512 kB). The
figures are printed and stored under the key ``soak`` of ``--results`` (read, updated,
written back: the other keys stay).
"""

import argparse
import datetime
import json
import math
import os
from pathlib import Path
import platform
import select
import signal
import subprocess
import sys
import tempfile
import time

import benchlib  # noqa: I100 - bench/ is on sys.path when run as a script
import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
PACKAGE_ROOT = BENCH_DIR.parent
RESULTS = BENCH_DIR / 'results.json'
PROFILE = PACKAGE_ROOT / 'config' / 'fastdds_fast_discovery.xml'
KEY = 'soak'
FIRST_TIMEOUT = 30.0


# -- the subscriber process ------------------------------------------------------------------

def subscribe(topic, duration, output):
    """Record (receive ns, stamp ns, finite) of every message for ``duration`` s; save."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node('soak_subscriber')
    receive, stamp, bad = [], [], [0]

    def on_message(msg):
        receive.append(time.monotonic_ns())
        stamp.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
        if not all(math.isfinite(v) for v in msg.position) or \
                not all(math.isfinite(v) for v in msg.velocity):
            bad[0] += 1

    node.create_subscription(JointState, topic, on_message, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print('ready', flush=True)
    code = 0
    try:
        deadline = time.monotonic() + FIRST_TIMEOUT
        while not receive and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not receive:
            print(f'no message on {topic} within {FIRST_TIMEOUT:g} s', file=sys.stderr)
            code = 3
        else:
            print(f'first {receive[0]}', flush=True)
            end = receive[0] * 1e-9 + duration
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
    except KeyboardInterrupt:
        code = 4
    finally:
        np.savez(output, receive=np.array(receive, np.int64), stamp=np.array(stamp, np.int64),
                 non_finite=np.array(bad[0]))
        node.destroy_node()
        rclpy.try_shutdown()
    print('done', flush=True)
    return code


# -- measuring the node -----------------------------------------------------------------------

def cpu_s(pid):
    """Return the user + system CPU time [s] of process ``pid`` (None if it is gone)."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def wait_line(popen, prefix, timeout):
    """Return the first stdout line of ``popen`` starting with ``prefix`` (None on timeout)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if popen.poll() is not None:
            return None
        ready, _, _ = select.select([popen.stdout], [], [], 0.1)
        if ready:
            line = popen.stdout.readline()
            if line.startswith(prefix):
                return line.strip()
    return None


def percentiles(values):
    """Return p50, p99 and max of a non-empty array."""
    return (float(np.percentile(values, 50)), float(np.percentile(values, 99)),
            float(np.max(values)))


def machine():
    """Return what the figures were measured on."""
    cpu = ''
    try:
        with open('/proc/cpuinfo') as f:
            cpu = next((line.split(':', 1)[1].strip() for line in f
                        if line.startswith('model name')), '')
    except OSError:
        pass
    return {'processor': platform.processor(), 'cpu_model': cpu, 'cpu_count': os.cpu_count(),
            'python': platform.python_version(), 'platform': platform.platform(),
            'loadavg_1min': round(os.getloadavg()[0], 2)}


def memory_figures(samples, duration, window):
    """Return the RSS figures of ``[(t [s] since the first message, kB)]``."""
    t = np.array([s[0] for s in samples], float)
    kb = np.array([s[1] for s in samples], float)
    first, last = kb[t <= window], kb[t >= duration - window]
    grow = float(np.median(last) - np.median(first))
    later = t > window
    slope = float(np.polyfit(t[later], kb[later], 1)[0] * 60.0) if later.sum() >= 3 else None
    grew = bool(np.median(last) > np.max(first) + max(512.0, 0.01 * np.max(first)))
    return {
        'window_s': window,
        'first_window_kb': {'median': float(np.median(first)), 'max': float(np.max(first))},
        'last_window_kb': {'median': float(np.median(last)), 'max': float(np.max(last))},
        'start_kb': float(kb[0]), 'end_kb': float(kb[-1]),
        'growth_kb': grow, 'growth_percent': 100.0 * grow / float(np.median(first)),
        'slope_kb_per_min': slope, 'grew': grew, 'samples': len(kb)}


def run(options):
    """Soak once; return the entry for the results file."""
    env = dict(os.environ)  # whole: the wheels' bootstrap needs LD_LIBRARY_PATH
    env['ROS_DOMAIN_ID'] = str(options.domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if PROFILE.exists():
        env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(PROFILE))
    if not env.get('HOME') and not env.get('ROS_LOG_DIR'):
        env['ROS_LOG_DIR'] = str(PACKAGE_ROOT / 'log' / 'ros')
    env['PYTHONUNBUFFERED'] = '1'
    namespace = f'/soak_{os.getpid()}'
    topic = f'{namespace}/joint_references'
    with tempfile.TemporaryDirectory(prefix='cpg_gait_soak_') as tmp:
        return _soak(options, env, namespace, topic, Path(tmp))


def _soak(options, env, namespace, topic, tmp):
    data = tmp / 'messages.npz'
    node_log = tmp / 'cpg_node.log'

    subscriber = subprocess.Popen(
        [sys.executable, __file__, '--subscribe', topic, '--duration', str(options.duration),
         '--output', str(data)], stdout=subprocess.PIPE, text=True, env=env)
    node = None
    try:
        if wait_line(subscriber, 'ready', FIRST_TIMEOUT) is None:
            raise SystemExit('the subscriber did not start')
        command = [str(Path(sys.executable).parent / 'cpg_node'), '--executor',
                   options.executor, '--ros-args', '-r', f'__ns:={namespace}',
                   '-p', f'publish_rate:={options.rate}']
        with open(node_log, 'wb') as log:
            node = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    cwd=str(PACKAGE_ROOT))
        first = wait_line(subscriber, 'first', FIRST_TIMEOUT)
        if first is None:
            raise SystemExit(f'no message from cpg_node within {FIRST_TIMEOUT:g} s:\n'
                             + node_log.read_text(errors='replace')[-2000:])
        t0 = int(first.split()[1]) * 1e-9
        print(f'cpg_node pid {node.pid} at {options.rate:g} Hz ({options.executor} executor): '
              f'soaking for {options.duration:g} s', flush=True)
        samples, cpu = [], [(time.monotonic() - t0, cpu_s(node.pid))]
        next_sample = time.monotonic()
        while subscriber.poll() is None:
            now = time.monotonic()
            if now >= next_sample:
                kb = benchlib.read_rss_kb(node.pid)
                if kb is None:
                    raise SystemExit('cpg_node ended during the soak:\n'
                                     + node_log.read_text(errors='replace')[-2000:])
                samples.append((now - t0, kb))
                next_sample += 1.0
                if len(samples) % 60 == 0:
                    print(f'  {now - t0:6.0f} s: VmRSS {kb} kB', flush=True)
            time.sleep(0.05)
        cpu.append((time.monotonic() - t0, cpu_s(node.pid)))
        if subscriber.returncode != 0:
            raise SystemExit(f'the subscriber failed with {subscriber.returncode}')
    finally:
        if subscriber.poll() is None:
            subscriber.send_signal(signal.SIGINT)
            subscriber.wait(10.0)
        node_exit = None
        if node is not None and node.poll() is None:
            node.send_signal(signal.SIGINT)
            try:
                node_exit = node.wait(10.0)
            except subprocess.TimeoutExpired:
                node.kill()
                node_exit = node.wait(10.0)

    recorded = np.load(data)
    receive, stamp = recorded['receive'], recorded['stamp']
    span = (receive[-1] - receive[0]) * 1e-9
    period_ms = 1e3 / options.rate
    intervals = np.diff(receive) * 1e-6
    stamp_intervals = np.diff(stamp) * 1e-6
    window = min(options.window, options.duration / 3.0)
    minutes = []  # the rate of each whole minute (and of a last part of at least 10 s)
    for start in np.arange(0.0, span - 10.0, 60.0):
        lo, hi = receive[0] + start * 1e9, receive[0] + min(start + 60.0, span) * 1e9
        n = int(((receive >= lo) & (receive < hi)).sum())
        minutes.append(round(n / ((hi - lo) * 1e-9), 1))
    node_cpu = (cpu[-1][1] - cpu[0][1]) / (cpu[-1][0] - cpu[0][0]) * 100.0 \
        if None not in (cpu[0][1], cpu[-1][1]) else None
    return {
        'title': f'Soak: cpg_node at {options.rate:g} Hz for {options.duration:g} s '
                 '(bench_soak.py)',
        'duration_s': options.duration, 'target_hz': options.rate,
        'executor': options.executor, 'domain': options.domain,
        'messages': int(len(receive)), 'rate_hz': float((len(receive) - 1) / span),
        'rate_per_minute_hz': minutes,
        'interval_ms': dict(zip(('p50', 'p99', 'max'), percentiles(intervals))),
        'stamp_interval_ms': dict(zip(('p50', 'p99', 'max'), percentiles(stamp_intervals))),
        'late_ticks': int((stamp_intervals > 1.5 * period_ms).sum()),
        'non_finite_messages': int(recorded['non_finite']),
        'node_cpu_percent': node_cpu, 'node_exit_code': node_exit,
        'rss': memory_figures(samples, span, window),
    }


# -- report -------------------------------------------------------------------------------------

def tables(entry):
    """Return the figures of an entry as the tables that bench/benchlib.py renders."""
    rss = entry['rss']
    iv, sv = entry['interval_ms'], entry['stamp_interval_ms']
    slope = rss['slope_kb_per_min']
    rows = [
        ['rate', f'{entry["rate_hz"]:.1f} Hz (target {entry["target_hz"]:g})'],
        ['rate per minute', ', '.join(f'{r:g}' for r in entry['rate_per_minute_hz'])],
        ['interval p50 / p99 / max (receive)',
         f'{iv["p50"]:.3f} / {iv["p99"]:.3f} / {iv["max"]:.1f} ms'],
        ['interval p50 / p99 / max (stamps)',
         f'{sv["p50"]:.3f} / {sv["p99"]:.3f} / {sv["max"]:.1f} ms'],
        ['ticks later than 1.5 periods', f'{entry["late_ticks"]} of {entry["messages"]}'],
        ['non-finite references', str(entry['non_finite_messages'])],
        ['node CPU', '' if entry['node_cpu_percent'] is None
         else f'{entry["node_cpu_percent"]:.1f} %'],
        [f'VmRSS first {rss["window_s"]:g} s (median / max)',
         f'{rss["first_window_kb"]["median"]:.0f} / {rss["first_window_kb"]["max"]:.0f} kB'],
        [f'VmRSS last {rss["window_s"]:g} s (median / max)',
         f'{rss["last_window_kb"]["median"]:.0f} / {rss["last_window_kb"]["max"]:.0f} kB'],
        ['VmRSS growth', f'{rss["growth_kb"]:+.0f} kB ({rss["growth_percent"]:+.2f} %), '
         + ('' if slope is None else f'slope {slope:+.1f} kB/min, ')
         + ('GREW' if rss['grew'] else 'no growth')],
        ['node exit code', str(entry['node_exit_code'])],
    ]
    return [{'title': entry['title'], 'columns': ['figure', 'value'], 'rows': rows}]


def store(entry, path, started, quick, machine_at_start):
    """Merge ``entry`` under ``soak`` in the results file (read, update, write back)."""
    now = datetime.datetime.now(datetime.timezone.utc)
    record = {'date': now.isoformat(timespec='seconds'), 'machine': machine_at_start,
              'quick': quick, 'runtime_s': round(time.monotonic() - started, 1)}
    record.update(entry)
    record['tables'] = tables(entry)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(path) as f:
            data = json.load(f)
        if not isinstance(data, dict):
            data = {}
    except (OSError, ValueError):
        data = {}
    data[KEY] = record
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=1)
        f.write('\n')
    os.replace(tmp, path)
    return record


def main(argv=None):
    """Run the soak (or, with ``--subscribe``, be its subscriber); return the exit status."""
    parser = argparse.ArgumentParser(prog='bench_soak', description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=600.0, help='seconds (600)')
    parser.add_argument('--rate', type=float, default=1000.0, help='publish_rate [Hz]')
    parser.add_argument('--executor', choices=('single', 'events'), default='single')
    parser.add_argument('--window', type=float, default=60.0,
                        help='first and last window of the RSS figures [s] (60)')
    parser.add_argument('--domain', type=int, default=150 + os.getpid() % 80,
                        help='ROS_DOMAIN_ID (default: from the process id, 150-229)')
    parser.add_argument('--results', type=Path, default=RESULTS)
    parser.add_argument('--subscribe', help=argparse.SUPPRESS)
    parser.add_argument('--output', help=argparse.SUPPRESS)
    options = parser.parse_args(argv)
    if options.subscribe:
        return subscribe(options.subscribe, options.duration, options.output)
    if options.duration <= 0 or options.rate <= 0 or not 0 <= options.domain <= 232:
        parser.error('--duration and --rate must be > 0, --domain in 0-232')
    started, machine_at_start = time.monotonic(), machine()
    entry = run(options)
    record = store(entry, options.results, started, options.duration < 600.0,
                   machine_at_start)
    for table in record['tables']:
        print(f'\n{table["title"]}')
        width = max(len(row[0]) for row in table['rows'])
        for name, value in table['rows']:
            print(f'  {name:<{width}}  {value}')
    print(f'\nwrote {options.results} [{KEY}]')
    return 0 if entry['node_exit_code'] == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
