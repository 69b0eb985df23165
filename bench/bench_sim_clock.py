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
import os
from pathlib import Path
import sys
import tempfile
import time

from bench_node import add_domain_option
from bench_node import analyse
from bench_node import best_by_rate
from bench_node import CPU_NOTE
from bench_node import Domains
from bench_node import loadavg_note
from bench_node import Process
from bench_node import rate_cell
from bench_node import read_window
from bench_node import ros_env
from bench_node import start_subscriber
from bench_node import wait_printed
from bench_node import wait_window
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
        if not wait_printed(clock_out, clock, 'active', 60.0):
            result['error'] = 'the clock (or the activation) did not start'
            result['node_log'] = node.tail()
            return result
        sub = start_subscriber(env, out, warmup, duration, node.pid,
                               Path(tmp) / f'{tag}.sub.log')
        sub_code = wait_window(sub, warmup, duration)
        result['node_alive_at_end'] = node.popen.poll() is None
    finally:
        if sub is not None:
            sub.stop()
        result['node_exit'] = node.stop()
        clock.stop()
    record = read_window(out, sub_code)
    if 'error' in record:
        result['error'] = record['error']
        result['node_log'] = node.tail()
        return result
    result.update(analyse(record, RATE, node.pid))
    return result


def main(argv=None):
    """Run the benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_sim_clock',
                                     description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    add_domain_option(parser)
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
            r = best_by_rate(good)
            share = r['rate_hz'] / RATE
            ok = share >= TARGET_SHARE
            rows.append([kind, f'{clock_rate:g}',
                         rate_cell(r, good),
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
             CPU_NOTE, loadavg_note(runs)]
    benchlib.update_results('sim_clock', {
        'summary': summary, 'title': 'On a simulated clock (bench_sim_clock.py)',
        'runs': runs, 'tables': [table], 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
