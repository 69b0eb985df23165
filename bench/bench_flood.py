"""
The publish rate of ``cpg_node`` under a flood of oversized perturbation messages (issue 8).

For each executor (``single``, ``events``) and flood: none, 90 messages a second (the top of
the 53–91 msg/s of issue 8) and as fast as one process can send, each message a JointState
of 100 000 names (800 044 bytes, ``test/flood_publisher.py --mode oversized``, serialized
once and sent as bytes). ``cpg_node`` publishes at 100 Hz; ``subscriber.py`` records its
messages over a window (5 s after 1 s of warm-up; 2 s after 0.5 s with ``--quick``) that
starts once the flood runs. Figures: achieved rate (target >= 95 % of publish_rate),
receive intervals p99 / max, the node's CPU over the window and its extra CPU per flood
message (against the run without a flood), messages sent by the flood. Each configuration
runs REPEATS times (once with ``--quick``); the verdict is on the best run, because the
machine may be shared: what is measured is what the flood costs the node, not what other
processes do.

Run: ``.venv/bin/python bench/bench_flood.py [--quick] [--domain N]``.
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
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
EXECUTORS = ('single', 'events')
#: Flood rates [msg/s]: None = no flood, 0 = as fast as the sender can.
FLOODS = (None, 90.0, 0.0)
TARGET_SHARE = 0.95
REPEATS = 2
#: The flood lasts this long [s] beyond warm-up and window (the subscriber's own start-up).
FLOOD_SLACK_S = 4.0
FLOOD = benchlib.BENCH_DIR.parent / 'test' / 'flood_publisher.py'
NODE = Path(sys.executable).parent / 'cpg_node'


def flood_words(flood):
    """Return how a flood rate is shown."""
    if flood is None:
        return 'none'
    return 'max' if flood == 0 else f'{flood:g}/s'


def flood_run(executor, flood, domain, tmp, warmup, duration):
    """Run the node, the flood and the subscriber; return the figures (or an error)."""
    env = ros_env(domain)
    tag = f'{executor}-{flood_words(flood).replace("/", "")}'
    out = Path(tmp) / f'{tag}.json'
    loadavg = os.getloadavg()[0]
    node = Process([str(NODE), '--executor', executor, '--ros-args', '-p',
                    f'publish_rate:={RATE:.1f}'], env, Path(tmp) / f'{tag}.node.log')
    sender = sub = None
    result = {'executor': executor, 'flood_msg_per_s': flood, 'target_hz': RATE,
              'domain': domain, 'loadavg_1min': round(loadavg, 2)}
    try:
        if flood is not None:
            flood_out = Path(tmp) / f'{tag}.flood.out'
            with open(flood_out, 'w') as f:
                sender = Process([sys.executable, str(FLOOD), '--topic', 'perturbation',
                                  '--mode', 'oversized', '--rate', str(flood), '--duration',
                                  str(warmup + duration + FLOOD_SLACK_S), '--match-timeout',
                                  '20'],
                                 env, Path(tmp) / f'{tag}.flood.log', stdout=f)
            if not wait_printed(flood_out, sender, 'flooding ', 30.0):
                result['error'] = 'the flood did not start'
                return result
        sub = start_subscriber(env, out, warmup, duration, node.pid,
                               Path(tmp) / f'{tag}.sub.log')
        sub_code = wait_window(sub, warmup, duration)
        result['node_alive_at_end'] = node.popen.poll() is None
        if sender is not None:  # it ends by itself, after the window, with its summary
            try:
                sender.popen.wait(FLOOD_SLACK_S + 20)
            except subprocess.TimeoutExpired:
                pass
    finally:
        if sub is not None:
            sub.stop()
        if sender is not None:
            sender.stop()
        result['node_exit'] = node.stop()
    if sender is not None:
        try:
            stats = json.loads(flood_out.read_text().strip().splitlines()[-1])
            result['flood_sent'] = stats['sent']
            result['flood_rate_hz'] = stats['rate_hz']
        except (OSError, ValueError, KeyError, IndexError):
            result['flood_rate_hz'] = None  # stopped before it printed its summary
    record = read_window(out, sub_code)
    if 'error' in record:
        result['error'] = record['error']
        result['node_log'] = node.tail()
        return result
    result.update(analyse(record, RATE, node.pid))
    log = Path(node.log_path).read_text(errors='replace')
    result['refusal_lines'] = log.count('perturbation refused')
    result['refused_from_length'] = log.count('not deserialised')
    return result


def _f(value, spec):
    return '-' if value is None else format(value, spec)


def main(argv=None):
    """Run the flood benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_flood', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    add_domain_option(parser)
    options = parser.parse_args(argv)
    started = time.time()
    domains = Domains(options.domain if options.domain is not None
                      else 40 + os.getpid() % 80)
    warmup, duration = (0.5, 2.0) if options.quick else (1.0, 5.0)
    runs = []
    repeats = 1 if options.quick else REPEATS
    with tempfile.TemporaryDirectory(prefix='cpg_bench_flood_') as tmp:
        for executor, flood, _ in [(e, f, k) for k in range(repeats) for e in EXECUTORS
                                   for f in FLOODS]:
            r = flood_run(executor, flood, domains.take(), tmp, warmup, duration)
            runs.append(r)
            if 'error' in r:
                print(f'  {executor:6s} flood {flood_words(flood):6s}  ERROR {r["error"]}'
                      f'\n{r.get("node_log", "")}', flush=True)
                continue
            print(f'  {executor:6s} flood {flood_words(flood):6s}'
                  f'  sent {_f(r.get("flood_rate_hz"), ".0f"):>5s} msg/s'
                  f'  node {r["rate_hz"]:6.1f} Hz'
                  f'  p99 {r["interval_ms"]["p99"]:6.2f} ms'
                  f'  max {r["interval_ms"]["max"]:6.1f} ms'
                  f'  CPU {r["cpu_share"] * 100:5.1f} %'
                  f'  (load average {r["loadavg_1min"]:.2f})', flush=True)
    rows, summary = [], []
    for executor in EXECUTORS:
        quiet = [r['cpu_share'] for r in runs if r['executor'] == executor
                 and r['flood_msg_per_s'] is None and 'error' not in r]
        for flood in FLOODS:
            mine = [r for r in runs if r['executor'] == executor
                    and r['flood_msg_per_s'] == flood]
            good = [r for r in mine if 'error' not in r]
            if not good:
                rows.append([executor, flood_words(flood), '-', 'ERROR', '-', '-', '-', '-',
                             mine[0].get('error') if mine else 'no run'])
                continue
            r = best_by_rate(good)
            share = r['rate_hz'] / RATE
            ok = share >= TARGET_SHARE
            extra = None
            if flood is not None and quiet and r.get('flood_rate_hz'):
                extra = (r['cpu_share'] - min(quiet)) / r['flood_rate_hz'] * 1e6
            rows.append([executor, flood_words(flood), _f(r.get('flood_rate_hz'), '.0f'),
                         rate_cell(r, good),
                         f'{share * 100:.1f} %',
                         f'{r["interval_ms"]["p99"]:.2f} / {r["interval_ms"]["max"]:.1f}',
                         f'{r["cpu_share"] * 100:.1f} %', _f(extra, '.0f'),
                         benchlib.verdict(ok)])
            if flood is not None:
                summary.append([
                    f'publish rate under a flood of 800 kB perturbations '
                    f'({flood_words(flood)}, {executor} executor, best of {len(good)})',
                    f'{r["rate_hz"]:.1f} Hz of {RATE:g} ({share * 100:.1f} %, flood '
                    f'{_f(r.get("flood_rate_hz"), ".0f")} msg/s)',
                    f'>= {TARGET_SHARE * 100:.0f} %', benchlib.verdict(ok)])
    table = {'title': f'cpg_node at {RATE:g} Hz under a flood of 100 000-name perturbations',
             'columns': ['executor', 'flood', 'sent msg/s', 'node Hz: best (all runs)',
                         'of publish_rate', 'interval p99 / max ms', 'node CPU',
                         'extra CPU µs / flood msg', 'verdict'],
             'rows': rows}
    benchlib.print_table(table)
    notes = ['each flood message is refused from its serialized length (raw subscription, '
             'inputs.MAX_PERTURBATION_BYTES) before any deserialisation; before that check '
             '(issue 8) such a flood cut the rate to 37–64 Hz',
             CPU_NOTE + '; the extra CPU per flood message is against the quietest run '
             'without a flood (Fast DDS receiving 800 kB, and the raw take copying it, are the '
             'part that no check in the node can avoid)',
             loadavg_note(runs)]
    benchlib.update_results('flood', {
        'summary': summary, 'title': 'Flood of oversized perturbations (bench_flood.py)',
        'runs': runs, 'tables': [table], 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
