"""
The free walker's commanded-speed walks from several standing times: how often it falls.

Run: ``nice -n 10 .venv/bin/python bench/bench_free_starts.py [--quick] [--workers N]
[--starts 0.5,0.6,0.8,1.0]``. bench_free.py walks each commanded speed once, from one start
(``~/walk`` after 0.5 s); a walk is chaotic in its inputs (bench/tune_free.md: four digits of
a gain turned a 40 s walk into a fall), so one start says little of how often the shipped
settings fall. Here the same walks (the robot map ``walker``, 60 s, 0.25–0.4 m/s, in process
at 1 kHz and over the in-process DDS link) start after each standing time, one process per
walk. Prints every walk and the falls per link and speed, writes
``bench/free_starts_results.json`` and merges the ``free_starts`` entry into results.json /
RESULTS.md.
"""

import argparse
import json
import multiprocessing
import os
from pathlib import Path
import sys
import time

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))

from bench_free import _row, Free, SPEEDS  # noqa: E402
import benchlib  # noqa: E402
from cpg_gait.walker.body import DDS  # noqa: E402

STARTS = (0.5, 0.6, 0.8, 1.0)
LINKS = (('ideal', None), ('dds', DDS))


def walk(spec):
    """Walk one (speed, link name, start, duration); return its row."""
    speed, link, start, duration = spec
    result = Free().walk(duration, speed=speed, link=dict(LINKS)[link], stand_first=start)
    return {'command_mps': speed, 'link': link, 'start_s': start, **_row(result)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    parser.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                        help='walks at once, one process each (default: one per CPU)')
    parser.add_argument('--starts', default=','.join(f'{s:g}' for s in STARTS),
                        help='standing times [s] before ~/walk, comma-separated')
    args = parser.parse_args(argv)
    started = time.time()
    starts = [float(s) for s in args.starts.split(',')]
    duration = 20.0 if args.quick else 60.0
    specs = [(v, link, s, duration) for s in starts for link, _ in LINKS for v in SPEEDS]
    with multiprocessing.Pool(max(1, args.workers)) as pool:
        rows = []
        for row in pool.imap(walk, specs):
            print(row, flush=True)
            rows.append(row)
    out = {'duration_s': duration, 'starts_s': starts, 'walks': rows}
    target = (BENCH / 'scratch' if args.quick else BENCH) / 'free_starts_results.json'
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(out, indent=1) + '\n')
    falls = sum(r['fell'] for r in rows)
    print(f'falls: {falls} of {len(rows)}')
    benchlib.update_results('free_starts', {
        'title': 'The free walker at commanded speeds from several standing times '
                 '(bench_free_starts.py)',
        'summary': [['free walker at commanded speeds, 0.25-0.4 m/s on both links, '
                     f'from {len(starts)} standing times: walks without a fall',
                     f'{len(rows) - falls} of {len(rows)} ({duration:g} s each)',
                     'all', benchlib.verdict(falls == 0)]],
        'tables': [{'title': f'Falls of {duration:g} s walks by link and command (of '
                             f'{len(starts)} starts: {", ".join(f"{s:g}" for s in starts)} s)',
                    'columns': ['link', *(f'{v:g} m/s' for v in SPEEDS)],
                    'rows': [[link, *(_falls(rows, link, v) for v in SPEEDS)]
                             for link, _ in LINKS]}],
        'notes': ['Every walk: bench/free_starts_results.json.']}, args, started)
    return 0


def _falls(rows, link, speed):
    """Return the cell of one link and command: falls, and when."""
    cell = [r for r in rows if r['link'] == link and r['command_mps'] == speed]
    when = [f'{r["fall_time_s"]:.1f} s' for r in cell if r['fell']]
    return f'{len(when)} of {len(cell)}' + (f' ({", ".join(when)})' if when else '')


if __name__ == '__main__':
    sys.exit(main())
