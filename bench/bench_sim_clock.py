"""
The publish rate of ``cpg_node`` on a simulated clock: plain and managed (``--lifecycle``).

``walker_sim`` publishes ``/clock`` at every MuJoCo step (1 kHz). A plain ``cpg_node`` serves
its callbacks on one thread; a managed one on two (``MultiThreadedExecutor``, so that
``/clock`` keeps coming while deactivate waits for the stand), and rclpy's two-thread executor
costs more per callback. For each kind and ``/clock`` rate (``clock_publisher.py``, simulated
time paced on the wall), ``cpg_node`` publishes at 100 Hz with ``use_sim_time`` and
``subscriber.py`` records ``joint_references`` over a window (5 s after 1 s of warm-up; 2 s
after 0.5 s with ``--quick``). Figures: achieved rate (target >= 95 % of publish_rate), the
largest gap between stamps [ms of simulated time] and the ticks it skipped, the node's CPU.
Each configuration runs REPEATS times (once with ``--quick``); the verdict is on the best run,
because the machine may be shared.

Run: ``.venv/bin/python bench/bench_sim_clock.py [--quick] [--domain N]``.
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from bench_node import analyse
from bench_node import Domains
from bench_node import Process
from bench_node import ros_env
from bench_node import SUBSCRIBER
import benchlib

RATE = 100.0
KINDS = ('plain', 'lifecycle')
CLOCK_RATES = (250.0, 1000.0)
TARGET_SHARE = 0.95
REPEATS = 2
#: The clock runs this long [s] beyond warm-up and window (start-up and activation).
CLOCK_SLACK_S = 25.0
CLOCK = benchlib.BENCH_DIR / 'clock_publisher.py'
NODE = Path(sys.executable).parent / 'cpg_node'


def wait_started(path, process, timeout):
    """Wait until the clock publisher printed ``active``; return whether it did."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.popen.poll() is not None:
            return False
        try:
            if path.read_text().startswith('active'):
                return True
        except OSError:
            pass
        time.sleep(0.05)
    return False


def clock_run(kind, clock_rate, domain, tmp, warmup, duration):
    """Run the node, the clock and the subscriber; return the figures (or an error)."""
    env = ros_env(domain)
    tag = f'{kind}-{clock_rate:g}'
    out = Path(tmp) / f'{tag}.json'
    loadavg = os.getloadavg()[0]
    managed = ['--lifecycle'] if kind == 'lifecycle' else []
    node = Process([str(NODE), *managed, '--ros-args', '-p', 'use_sim_time:=true', '-p',
                    f'publish_rate:={RATE:.1f}'], env, Path(tmp) / f'{tag}.node.log')
    activate = ['--activate', '/cpg_node'] if managed else []
    clock_out = Path(tmp) / f'{tag}.clock.out'
    with open(clock_out, 'w') as f:
        clock = Process([sys.executable, str(CLOCK), '--rate', str(clock_rate), '--duration',
                         str(warmup + duration + CLOCK_SLACK_S), *activate],
                        env, Path(tmp) / f'{tag}.clock.log', stdout=f)
    sub = None
    result = {'kind': kind, 'clock_hz': clock_rate, 'target_hz': RATE, 'domain': domain,
              'loadavg_1min': round(loadavg, 2)}
    try:
        if not wait_started(clock_out, clock, 60.0):
            result['error'] = 'the clock (or the activation) did not start'
            result['node_log'] = node.tail()
            return result
        sub = Process([sys.executable, str(SUBSCRIBER), '--output', str(out),
                       '--duration', str(duration), '--warmup', str(warmup),
                       '--cpu-pid', str(node.pid), '--first-timeout', '20',
                       '--executor', 'events'], env, Path(tmp) / f'{tag}.sub.log')
        try:
            sub_code = sub.popen.wait(20 + warmup + duration + 20)
        except subprocess.TimeoutExpired:
            sub_code = 'timeout'
        result['node_alive_at_end'] = node.popen.poll() is None
    finally:
        if sub is not None:
            sub.stop()
        result['node_exit'] = node.stop()
        clock.stop()
    try:
        record = json.loads(out.read_text())
    except (OSError, ValueError):
        record = {'error': 'no subscriber output'}
    if 'error' in record or sub_code != 0:
        result['error'] = record.get('error', f'subscriber exit {sub_code}')
        result['node_log'] = node.tail()
        return result
    result.update(analyse(record, RATE, node.pid))
    return result


def main(argv=None):
    """Run the benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_sim_clock',
                                     description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('BENCH_ROS_DOMAIN_ID', 0)) or None,
                        help='first ROS_DOMAIN_ID (default: from the process id)')
    options = parser.parse_args(argv)
    started = time.time()
    domains = Domains(options.domain if options.domain is not None
                      else 40 + os.getpid() % 80)
    warmup, duration = (0.5, 2.0) if options.quick else (1.0, 5.0)
    repeats = 1 if options.quick else REPEATS
    runs = []
    with tempfile.TemporaryDirectory(prefix='cpg_bench_sim_clock_') as tmp:
        for kind, clock_rate, _ in [(k, c, n) for n in range(repeats) for k in KINDS
                                    for c in CLOCK_RATES]:
            r = clock_run(kind, clock_rate, domains.take(), tmp, warmup, duration)
            runs.append(r)
            if 'error' in r:
                print(f'  {kind:9s} /clock {clock_rate:6g} Hz  ERROR {r["error"]}'
                      f'\n{r.get("node_log", "")}', flush=True)
                continue
            print(f'  {kind:9s} /clock {clock_rate:6g} Hz  node {r["rate_hz"]:6.1f} Hz'
                  f'  stamp gap max {r["stamp_interval_ms"]["max"]:6.1f} ms'
                  f'  skipped {r["skipped_ticks"]:4d}'
                  f'  CPU {r["cpu_share"] * 100:5.1f} %'
                  f'  (load average {r["loadavg_1min"]:.2f})', flush=True)
    rows, summary = [], []
    for kind in KINDS:
        for clock_rate in CLOCK_RATES:
            mine = [r for r in runs if r['kind'] == kind and r['clock_hz'] == clock_rate]
            good = [r for r in mine if 'error' not in r]
            if not good:
                rows.append([kind, f'{clock_rate:g}', 'ERROR', '-', '-', '-', '-',
                             mine[0].get('error') if mine else 'no run'])
                continue
            r = max(good, key=lambda g: g['rate_hz'])
            r['best_of'] = len(good)
            share = r['rate_hz'] / RATE
            ok = share >= TARGET_SHARE
            rows.append([kind, f'{clock_rate:g}',
                         f'{r["rate_hz"]:.1f} (' + ', '.join(
                             f'{g["rate_hz"]:.1f}' for g in good) + ')',
                         f'{share * 100:.1f} %',
                         f'{r["stamp_interval_ms"]["max"]:.1f} / {r["skipped_ticks"]}',
                         f'{r["cpu_share"] * 100:.1f} %', benchlib.verdict(ok)])
            summary.append([
                f'publish rate on a {clock_rate:g} Hz /clock ({kind}, best of {len(good)})',
                f'{r["rate_hz"]:.1f} Hz of {RATE:g} ({share * 100:.1f} %)',
                f'>= {TARGET_SHARE * 100:.0f} %', benchlib.verdict(ok)])
    table = {'title': f'cpg_node at {RATE:g} Hz on a simulated clock (use_sim_time)',
             'columns': ['node', '/clock Hz', 'node Hz: best (all runs)', 'of publish_rate',
                         'stamp gap max ms / ticks skipped', 'node CPU', 'verdict'],
             'rows': rows}
    benchlib.print_table(table)
    notes = ['simulated time is paced on the wall, so the rate is per simulated second too; '
             'the stamp gaps are simulated time',
             'CPU is utime + stime of the node process (all threads, DDS included), % of one '
             'core',
             'load average at the start of each run: ' + ', '.join(
                 f'{r["loadavg_1min"]:.1f}' for r in runs)]
    benchlib.update_results('sim_clock', {
        'summary': summary, 'title': 'On a simulated clock (bench_sim_clock.py)',
        'runs': runs, 'tables': [table], 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
