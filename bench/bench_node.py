"""
Rate, jitter, CPU, latency, start-up and memory of ``cpg_node`` against a bare publisher.

For each rate (100, 500, 1000, 2000 Hz), executor (``single``, ``events``) and process
(``cpg_node``, ``bare_publisher.py``): the publisher runs in its own process, and
``subscriber.py`` (another process, events executor) records every message of a window
(8 s after 1 s of warm-up; 2 s after 0.5 s with ``--quick``). From it: the achieved rate,
the receive intervals p50/p99/max, the publisher's CPU share over the window (utime + stime
of ``/proc/PID/stat``, % of one core) and per message, stamp-to-receive latency p50/p99,
and the ticks the publisher skipped (header-stamp gaps over 1.5 periods). Target at 1 kHz:
the node achieves >= 97 % of the best bare rate with <= 1.5x the bare CPU (same executor).

Start-up (100 Hz, single executor, 10 runs each, median): process start to the first message
at an already running subscriber, with the bench's fast-discovery Fast DDS profile and with
Fast DDS's defaults, and VmRSS (``/proc/PID/status``) 5 s after the start.

Last, the timer callbacks in process: ``CpgNode._tick`` against the bare one, timed and
under cProfile, to show where the node's time goes.

Every run has its own ROS_DOMAIN_ID (``--domain`` picks the first) and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``; publishers stop with SIGINT and are waited for.
"""

import argparse
import cProfile
import io
import json
import os
from pathlib import Path
import pstats
import select
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import benchlib

RATES = (100, 500, 1000, 2000)
EXECUTORS = ('single', 'events')
KINDS = ('node', 'bare')
TARGET_RATE_SHARE = 0.97
TARGET_CPU_RATIO = 1.5
STARTUP_RATE = 100.0
STARTUP_RUNS = 10
RSS_AFTER_S = 5.0
PROFILE = benchlib.BENCH_DIR.parent / 'config' / 'fastdds_fast_discovery.xml'
SUBSCRIBER = benchlib.BENCH_DIR / 'subscriber.py'
BARE = benchlib.BENCH_DIR / 'bare_publisher.py'
STOP_TIMEOUT_S = 10.0


class Domains:
    """Hand out a fresh ROS_DOMAIN_ID per run (0-232, wrapping)."""

    def __init__(self, first):
        self.next = first

    def take(self):
        """Return the next domain id."""
        domain = self.next % 233
        self.next = domain + 1
        return domain


def ros_env(domain, discovery='fast'):
    """Return the environment of a run: the whole current one plus its domain and DDS."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    if discovery == 'fast':
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(PROFILE)
    else:
        env.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
        env.pop('FASTDDS_DEFAULT_PROFILES_FILE', None)
    if not env.get('HOME') and not env.get('ROS_LOG_DIR'):
        env['ROS_LOG_DIR'] = str(Path(tempfile.gettempdir()) / 'cpg_gait_bench_ros_log')
    return env


def publisher_command(kind, executor, rate):
    """Return the command line of ``cpg_node`` or of the bare publisher."""
    if kind == 'node':
        head = [str(Path(sys.executable).parent / 'cpg_node')]
    else:
        head = [sys.executable, str(BARE)]
    return head + ['--executor', executor, '--ros-args', '-p', f'publish_rate:={rate:.1f}']


class Process:
    """A child process with its output in a file; :meth:`stop` is SIGINT, then wait."""

    def __init__(self, command, env, log, **kwargs):
        self.command = command
        self.log_path = log
        self._log = open(log, 'w')
        self.launched_ns = time.time_ns()
        self.popen = subprocess.Popen(command, env=env, stderr=self._log,
                                      stdout=kwargs.pop('stdout', self._log), **kwargs)
        self.pid = self.popen.pid
        self.stopped_by = None

    def stop(self):
        """SIGINT and wait; SIGTERM, then SIGKILL only if it does not exit. Return the code."""
        if self.popen.poll() is None:
            for sig, how in ((signal.SIGINT, 'SIGINT'), (signal.SIGTERM, 'SIGTERM'),
                             (signal.SIGKILL, 'SIGKILL')):
                self.popen.send_signal(sig)
                self.stopped_by = how
                try:
                    self.popen.wait(STOP_TIMEOUT_S)
                    break
                except subprocess.TimeoutExpired:
                    print(f'    {self.command[0]} ignored {how}', flush=True)
        self._log.close()
        return self.popen.returncode

    def tail(self, lines=8):
        """Return the last lines of its output."""
        try:
            return '\n'.join(Path(self.log_path).read_text().splitlines()[-lines:])
        except OSError:
            return ''


#: How long [s] the subscriber waits for the first message.
FIRST_TIMEOUT_S = 20


def start_subscriber(env, out, warmup, duration, pid, log, executor='events'):
    """Start ``subscriber.py``: a window of ``duration`` s after ``warmup``, CPU of ``pid``."""
    command = [sys.executable, str(SUBSCRIBER), '--output', str(out), '--duration',
               str(duration), '--warmup', str(warmup), '--cpu-pid', str(pid),
               '--first-timeout', str(FIRST_TIMEOUT_S)]
    return Process(command + (['--executor', executor] if executor else []), env, log)


def wait_window(sub, warmup, duration):
    """Wait for the subscriber's window to end; return its exit code ('timeout' if hung)."""
    try:
        return sub.popen.wait(FIRST_TIMEOUT_S + warmup + duration + 20)
    except subprocess.TimeoutExpired:
        return 'timeout'


def read_window(out, sub_code):
    """Return the subscriber's record, or ``{'error': why}``."""
    try:
        record = json.loads(out.read_text())
    except (OSError, ValueError):
        return {'error': 'no subscriber output'}
    if 'error' not in record and sub_code != 0:
        return {'error': f'subscriber exit {sub_code}'}
    return record


def wait_printed(path, process, prefix, timeout):
    """Wait until ``process`` wrote a line starting ``prefix`` first in ``path``; say if so."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.popen.poll() is not None:
            return False
        try:
            if path.read_text().startswith(prefix):
                return True
        except OSError:
            pass
        time.sleep(0.05)
    return False


def add_domain_option(parser):
    """Add ``--domain``: the first ROS_DOMAIN_ID (``$BENCH_ROS_DOMAIN_ID`` by default)."""
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('BENCH_ROS_DOMAIN_ID', 0)) or None,
                        help='first ROS_DOMAIN_ID (default: from the process id)')


def best_by_rate(runs):
    """
    Return the run of the highest rate, marked with how many it is the best of.

    The verdicts are on the best run: the machine may be shared, and what is measured is what
    the node can do, not what other processes do.
    """
    best = max(runs, key=lambda run: run['rate_hz'])
    best['best_of'] = len(runs)
    return best


def rate_cell(best, runs):
    """Return the table cell of the best rate and of every run's."""
    return f'{best["rate_hz"]:.1f} (' + ', '.join(f'{run["rate_hz"]:.1f}' for run in runs) + ')'


#: The note on what a node's CPU figure is.
CPU_NOTE = ('CPU is utime + stime of the node process (all threads, DDS included), % of one '
            'core')


def loadavg_note(runs):
    """Return the note of the load average at each run's start."""
    return 'load average at the start of each run: ' + ', '.join(
        f'{run["loadavg_1min"]:.1f}' for run in runs)


def analyse(record, rate, publisher_pid):
    """Return the figures of one window recorded by the subscriber."""
    start, end = record['window_start_ns'], record['window_end_ns']
    receive, stamp = record['receive_ns'], record['stamp_ns']
    inside = [k for k, r in enumerate(receive) if start <= r <= end]
    span = (end - start) * 1e-9
    recv = [receive[k] for k in inside]
    stamps = [stamp[k] for k in inside]
    intervals = [(b - a) * 1e-6 for a, b in zip(recv, recv[1:])]  # ms
    stamp_gaps = [(b - a) * 1e-6 for a, b in zip(stamps, stamps[1:])]
    latency = [(r - s) * 1e-3 for r, s in zip(recv, stamps)]  # µs
    period_ms = 1e3 / rate
    skipped = sum(round(g / period_ms) - 1 for g in stamp_gaps if g > 1.5 * period_ms)
    tck = record['clk_tck']

    def share(pid):
        a, b = record['cpu_start'].get(str(pid)), record['cpu_end'].get(str(pid))
        return None if a is None or b is None else (b - a) / tck / span

    busy0, total0 = record['cpu_start']['machine']
    busy1, total1 = record['cpu_end']['machine']
    machine = (busy1 - busy0) / max(total1 - total0, 1) * (os.cpu_count() or 1)
    cpu = share(publisher_pid)
    sub_cpu = share(record['self_pid'])
    count = len(inside)
    return {
        'window_s': span, 'messages': count, 'rate_hz': count / span,
        'interval_ms': {'p50': benchlib.percentile(intervals, 50),
                        'p99': benchlib.percentile(intervals, 99),
                        'max': max(intervals) if intervals else float('nan')},
        'stamp_interval_ms': {'p50': benchlib.percentile(stamp_gaps, 50),
                              'p99': benchlib.percentile(stamp_gaps, 99),
                              'max': max(stamp_gaps) if stamp_gaps else float('nan')},
        'skipped_ticks': skipped,
        'latency_us': {'p50': benchlib.percentile(latency, 50),
                       'p99': benchlib.percentile(latency, 99)},
        'cpu_share': cpu, 'cpu_us_per_message': cpu * span / count * 1e6 if count else None,
        'subscriber_cpu_share': sub_cpu,
        # /proc/stat is tick-sampled: it undercounts a load that wakes every ms (it read
        # less than publisher + subscriber at 1 kHz here), so this is only a rough hint
        # of other processes' load; utime + stime of /proc/PID/stat are exact run times
        'machine_busy_cores_procstat': machine,
        'publishers_on_topic': record.get('publishers'),
        'stamps_monotonic': all(b > a for a, b in zip(stamps, stamps[1:])),
    }


def throughput_run(kind, executor, rate, domain, tmp, warmup, duration):
    """Run one publisher and the subscriber; return the figures (or an error)."""
    env = ros_env(domain)
    tag = f'{kind}-{executor}-{rate}'
    out = Path(tmp) / f'{tag}.json'
    loadavg = os.getloadavg()[0]
    pub = Process(publisher_command(kind, executor, rate), env, Path(tmp) / f'{tag}.pub.log')
    sub = None
    try:
        sub = start_subscriber(env, out, warmup, duration, pub.pid,
                               Path(tmp) / f'{tag}.sub.log')
        sub_code = wait_window(sub, warmup, duration)
        alive = pub.popen.poll() is None
    finally:
        if sub is not None:
            sub.stop()
        pub_code = pub.stop()
    result = {'kind': kind, 'executor': executor, 'target_hz': rate, 'domain': domain,
              'loadavg_1min': round(loadavg, 2), 'publisher_exit': pub_code,
              'publisher_stopped_by': pub.stopped_by, 'subscriber_exit': sub_code,
              'publisher_alive_at_end': alive}
    record = read_window(out, sub_code)
    if 'error' in record:
        result['error'] = record['error']
        result['publisher_log'] = pub.tail()
        result['subscriber_log'] = sub.tail() if sub else ''
        return result
    result.update(analyse(record, rate, pub.pid))
    return result


def wait_line(popen, text, timeout):
    """Wait until ``popen`` prints the line ``text`` on stdout; return whether it did."""
    deadline = time.monotonic() + timeout
    buffer = b''
    fd = popen.stdout.fileno()
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            break
        chunk = os.read(fd, 4096)
        if not chunk:
            return False
        buffer += chunk
        if text.encode() in buffer.split(b'\n'):
            return True
    return False


def startup_run(kind, domain, tmp, discovery, rss_after):
    """Start the subscriber, then the publisher; return start-to-first-message and VmRSS."""
    env = ros_env(domain, discovery)
    tag = f'start-{kind}-{discovery}-{domain}'
    out = Path(tmp) / f'{tag}.json'
    sub = Process([sys.executable, str(SUBSCRIBER), '--output', str(out), '--duration', '0',
                   '--warmup', '0', '--first-timeout', '20', '--executor', 'events'],
                  env, Path(tmp) / f'{tag}.sub.log', stdout=subprocess.PIPE)
    pub = None
    result = {'kind': kind, 'discovery': discovery, 'domain': domain}
    try:
        if not wait_line(sub.popen, 'ready', 20.0):
            result['error'] = 'subscriber not ready'
            return result
        pub = Process(publisher_command(kind, 'single', STARTUP_RATE), env,
                      Path(tmp) / f'{tag}.pub.log')
        try:
            sub.popen.wait(30.0)
        except subprocess.TimeoutExpired:
            pass
        if rss_after:
            time.sleep(max(0.0, pub.launched_ns * 1e-9 + rss_after - time.time()))
            result['rss_kb'] = benchlib.read_rss_kb(pub.pid)
    finally:
        sub.popen.stdout.close()
        sub.stop()
        if pub is not None:
            result['publisher_exit'] = pub.stop()
            result['publisher_stopped_by'] = pub.stopped_by
    try:
        record = json.loads(out.read_text())
        result['first_message_s'] = (record['receive_ns'][0] - pub.launched_ns) * 1e-9
    except (OSError, ValueError, KeyError, IndexError):
        result['error'] = 'no first message'
        result['publisher_log'] = pub.tail() if pub else ''
    return result


def profile_ticks(domain, quick):
    """Time and profile ``CpgNode._tick`` and the bare publisher's tick in this process."""
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(PROFILE)
    import rclpy
    from cpg_gait.ros.node import CpgNode
    sys.path.insert(0, str(benchlib.BENCH_DIR))
    from bare_publisher import BarePublisher
    number = 2000 if quick else 20000
    rclpy.init()
    out = {}
    try:
        for name, make in (('node', CpgNode), ('bare', BarePublisher)):
            node = make()
            try:
                tick = node._tick
                for _ in range(200):
                    tick()
                best, median = benchlib.per_call_us(tick, number, 5)
                profiler = cProfile.Profile()
                profiler.enable()
                for _ in range(number):
                    tick()
                profiler.disable()
                stream = io.StringIO()
                stats = pstats.Stats(profiler, stream=stream)
                top = []
                for (path, line, func), (_cc, calls, tt, ct, _callers) in sorted(
                        stats.stats.items(), key=lambda kv: -kv[1][3])[:14]:
                    where = f'{Path(path).name}:{line}({func})' if line else func
                    top.append({'function': where, 'calls_per_tick': calls / number,
                                'own_us_per_tick': tt / number * 1e6,
                                'cumulative_us_per_tick': ct / number * 1e6})
                out[name] = {'tick_us': best, 'tick_us_median': median, 'profile': top}
            finally:
                node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return out


def _f(value, fmt):
    return 'n/a' if value is None else format(value, fmt)


def tables(runs, startup, ticks):
    """Return the entry's display tables and the 1 kHz verdicts."""
    rows = []
    for r in runs:
        if 'error' in r:
            rows.append([r['target_hz'], r['executor'], r['kind'], 'ERROR', r['error'],
                         '', '', '', ''])
            continue
        iv, lat = r['interval_ms'], r['latency_us']
        rows.append([r['target_hz'], r['executor'], r['kind'], f"{r['rate_hz']:.1f}",
                     f"{iv['p50']:.2f} / {iv['p99']:.2f} / {iv['max']:.1f}",
                     f"{r['cpu_share'] * 100:.1f}", f"{r['cpu_us_per_message']:.0f}",
                     f"{lat['p50']:.0f} / {lat['p99']:.0f}", r['skipped_ticks']])
    rate_table = {'title': 'Rate, jitter, CPU and latency (subscriber in another process)',
                  'columns': ['target Hz', 'executor', 'process', 'achieved Hz',
                              'interval p50 / p99 / max ms', 'CPU % of a core',
                              'CPU µs / msg', 'latency p50 / p99 µs', 'skipped ticks'],
                  'rows': rows}
    ok = {(r['kind'], r['executor']): r for r in runs
          if r['target_hz'] == max(RATES) and 'error' not in r}
    bare = [r for (k, _e), r in ok.items() if k == 'bare']
    best_bare = max(bare, key=lambda r: r['rate_hz']) if bare else None
    verdict_rows, verdicts = [], {}
    for executor in EXECUTORS:
        node, same = ok.get(('node', executor)), ok.get(('bare', executor))
        if node is None or same is None or best_bare is None:
            verdict_rows.append([executor, 'n/a', '', 'n/a', '', 'MISS'])
            verdicts[executor] = {'verdict': 'MISS', 'reason': 'a run failed'}
            continue
        share = node['rate_hz'] / best_bare['rate_hz']
        ratio = node['cpu_share'] / same['cpu_share']
        ratio_best = node['cpu_share'] / best_bare['cpu_share']
        rate_ok, cpu_ok = share >= TARGET_RATE_SHARE, ratio <= TARGET_CPU_RATIO
        verdicts[executor] = {'rate_share': share, 'cpu_ratio_same_executor': ratio,
                              'cpu_ratio_vs_best_bare': ratio_best,
                              'best_bare_executor': best_bare['executor'],
                              'rate': benchlib.verdict(rate_ok),
                              'cpu': benchlib.verdict(cpu_ok),
                              'verdict': benchlib.verdict(rate_ok and cpu_ok)}
        verdict_rows.append([
            executor, f'{share * 100:.1f} % of {best_bare["rate_hz"]:.1f} Hz '
            f'(bare {best_bare["executor"]})', benchlib.verdict(rate_ok),
            f'{ratio:.2f}x ({node["cpu_share"] * 100:.1f} / {same["cpu_share"] * 100:.1f} %); '
            f'{ratio_best:.2f}x the best bare', benchlib.verdict(cpu_ok),
            benchlib.verdict(rate_ok and cpu_ok)])
    target_table = {'title': f'Target at {max(RATES)} Hz: rate >= {TARGET_RATE_SHARE:.0%} of '
                             f'the best bare, CPU <= {TARGET_CPU_RATIO:g}x the bare (same '
                             'executor)',
                    'columns': ['node executor', 'rate', 'rate ok', 'CPU', 'CPU ok', 'verdict'],
                    'rows': verdict_rows}
    start_rows = []
    for kind in KINDS:
        fast = [s['first_message_s'] for s in startup
                if s['kind'] == kind and s['discovery'] == 'fast' and 'first_message_s' in s]
        slow = [s['first_message_s'] for s in startup
                if s['kind'] == kind and s['discovery'] == 'default' and 'first_message_s' in s]
        rss = [s['rss_kb'] for s in startup if s['kind'] == kind and s.get('rss_kb')]
        start_rows.append([
            'cpg_node' if kind == 'node' else 'bare publisher',
            _f(statistics.median(fast) if fast else None, '.2f') + ' s ('
            + ', '.join(f'{v:.2f}' for v in fast) + ')',
            _f(statistics.median(slow) if slow else None, '.2f') + ' s ('
            + ', '.join(f'{v:.2f}' for v in slow) + ')',
            _f(statistics.median(rss) / 1024 if rss else None, '.1f') + ' MiB'])
    start_table = {'title': 'Start-up: process start to first message (median of runs), '
                            'VmRSS after the start',
                   'columns': ['process', 'fast-discovery profile', 'Fast DDS defaults',
                               'VmRSS'],
                   'rows': start_rows}
    tick_rows = [[name, f"{t['tick_us']:.1f} µs (median {t['tick_us_median']:.1f})"]
                 for name, t in ticks.items()]
    tick_table = {'title': 'Timer callback in process (no executor, no subscriber)',
                  'columns': ['callback', 'cost per tick'], 'rows': tick_rows}
    return [rate_table, target_table, start_table, tick_table], verdicts


def main(argv=None):
    """Run the node benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_node', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    add_domain_option(parser)
    options = parser.parse_args(argv)
    started = time.time()
    first = options.domain if options.domain is not None else 120 + os.getpid() % 80
    domains = Domains(first)
    warmup, duration = (0.5, 2.0) if options.quick else (1.0, 8.0)
    runs, startup = [], []
    with tempfile.TemporaryDirectory(prefix='cpg_bench_node_') as tmp:
        for rate in RATES:
            for executor in EXECUTORS:
                for kind in KINDS:
                    r = throughput_run(kind, executor, rate, domains.take(), tmp, warmup,
                                       duration)
                    runs.append(r)
                    if 'error' in r:
                        print(f'  {rate:5d} Hz {executor:6s} {kind:4s}  ERROR {r["error"]}\n'
                              f'{r.get("publisher_log", "")}', flush=True)
                    else:
                        print(f'  {rate:5d} Hz {executor:6s} {kind:4s}  {r["rate_hz"]:7.1f} Hz'
                              f'  p99 {r["interval_ms"]["p99"]:5.2f} ms'
                              f'  CPU {r["cpu_share"] * 100:5.1f} %'
                              f'  lat p50 {r["latency_us"]["p50"]:4.0f} µs'
                              f'  (load average {r["loadavg_1min"]:.2f})', flush=True)
        plan = [('fast', 1 if options.quick else STARTUP_RUNS)]
        if not options.quick:
            plan.append(('default', STARTUP_RUNS))
        for discovery, count in plan:
            for _ in range(count):
                for kind in KINDS:
                    rss_after = (2.0 if options.quick else RSS_AFTER_S) \
                        if discovery == 'fast' else None
                    s = startup_run(kind, domains.take(), tmp, discovery, rss_after)
                    startup.append(s)
                    print(f'  start-up {kind:4s} ({discovery} discovery): '
                          f'{_f(s.get("first_message_s"), ".2f")} s'
                          + (f', VmRSS {s["rss_kb"] / 1024:.1f} MiB' if s.get('rss_kb') else '')
                          + (f'  ERROR {s["error"]}' if 'error' in s else ''), flush=True)
    print('  timer callbacks in process ...', flush=True)
    ticks = profile_ticks(domains.take(), options.quick)
    entry_tables, verdicts = tables(runs, startup, ticks)
    for table in entry_tables:
        benchlib.print_table(table)
    for name in ('node', 'bare'):
        print(f'\n  cProfile of the {name} tick (µs per tick; cProfile inflates small calls):')
        for p in ticks[name]['profile'][:10]:
            print(f"    {p['cumulative_us_per_tick']:7.2f} cum  {p['own_us_per_tick']:7.2f} own"
                  f"  {p['calls_per_tick']:4.1f}x  {p['function']}")
    notes = [
        'CPU is utime + stime of the publishing process (all its threads) over the window, '
        'in % of one core; intervals are between receive times at the subscriber',
        f'VmRSS {RSS_AFTER_S if not options.quick else 2.0:g} s after the start; '
        f'start-up runs at {STARTUP_RATE:g} Hz, single-threaded executor',
    ]
    exits = [(r['kind'], r.get('publisher_exit'), r.get('publisher_stopped_by'))
             for r in runs + startup if 'publisher_exit' in r]
    bad = [e for e in exits if e[1] != 0 or e[2] not in (None, 'SIGINT')]
    notes.append(f'{len(exits) - len(bad)} of {len(exits)} publishers exited 0 on SIGINT'
                 + (': ' + ', '.join(f'{k} exit {c} after {how}' for k, c, how in bad)
                    if bad else ''))
    slow = [s for s in startup if s.get('first_message_s', 0) > 2.5]
    if slow:
        notes.append(f'{len(slow)} start-up run(s) over 2.5 s: the match waited for the Fast DDS '
                     '3 s periodic participant announcement (see the platform notes)')
    loads = [r['loadavg_1min'] for r in runs]
    notes.append(f'1-minute load average at the start of the runs: {min(loads):.2f} to '
                 f'{max(loads):.2f} (other sessions share this {os.cpu_count()}-CPU machine)')
    summary = []
    for row in entry_tables[1]['rows']:
        summary.append([f'cpg_node at {max(RATES)} Hz, {row[0]} executor: rate, CPU vs bare',
                        f'{row[1]}; CPU {row[3]}',
                        f'>= {TARGET_RATE_SHARE:.0%}, <= {TARGET_CPU_RATIO:g}x', row[5]])
    start = entry_tables[2]['rows']
    summary.append(['start to first message, cpg_node / bare (fast discovery, median)',
                    f"{start[0][1].split(' (')[0]} / {start[1][1].split(' (')[0]}", '', ''])
    summary.append([f'VmRSS after {RSS_AFTER_S if not options.quick else 2.0:g} s, '
                    'cpg_node / bare', f'{start[0][3]} / {start[1][3]}', '', ''])
    benchlib.update_results('node', {
        'summary': summary,
        'title': 'cpg_node against a bare rclpy publisher (bench_node.py)',
        'window_s': duration, 'warmup_s': warmup, 'runs': runs, 'startup': startup,
        'ticks': ticks, 'verdicts_1khz': verdicts,
        'targets': {'rate_share': TARGET_RATE_SHARE, 'cpu_ratio': TARGET_CPU_RATIO},
        'tables': entry_tables, 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
