"""
What the benchmarks share: machine info, timing, verdicts, results.json and RESULTS.md.

Each benchmark stores one entry under its own key of ``results.json`` (merged: the other
keys are kept) with the date, the machine, whether it was a quick run, its figures, and the
``tables`` that :func:`render_markdown` turns into ``RESULTS.md``: a list of
``{'title', 'columns', 'rows'}`` with the cells already formatted, and ``summary`` rows
(figure, value, target, verdict) for the short table at the top that the README quotes.
A quick run (``--quick``) writes to ``bench/scratch/`` (git-ignored) so that it never
replaces the full figures.
"""

import datetime
import json
import os
from pathlib import Path
import platform
import statistics
import sys
import time
import timeit

BENCH_DIR = Path(__file__).resolve().parent
RESULTS = BENCH_DIR / 'results.json'
#: Hand-kept measurement notes appended to RESULTS.md.
NOTES = BENCH_DIR / 'measurement_notes.md'
QUICK_RESULTS = BENCH_DIR / 'scratch' / 'results.json'
ORDER = ('core', 'scale', 'calibration', 'node', 'flood', 'sim_clock', 'robot')


def cpu_model():
    """Return the CPU model name from /proc/cpuinfo ('' if unknown)."""
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return ''


def reference_loop_ms():
    """
    Return the median of five timings [ms] of a fixed pure-Python loop on this machine.

    The same cloud VM runs at different speeds from day to day and from second to second; a
    figure in microseconds or a real-time factor is comparable across days only beside this.
    """
    times = []
    for _ in range(5):
        start = time.perf_counter()
        sum(i * i for i in range(10 ** 6))
        times.append(time.perf_counter() - start)
    return round(1e3 * statistics.median(times), 1)


def machine_info():
    """Return the machine a figure was measured on (its load and speed when it was)."""
    return {
        'processor': platform.processor(),
        'cpu_model': cpu_model(),
        'cpu_count': os.cpu_count(),
        'python': platform.python_version(),
        'platform': platform.platform(),
        'loadavg_1min': round(os.getloadavg()[0], 2),
        'reference_loop_ms': reference_loop_ms(),
    }


_START_MACHINE = machine_info()


def machine_info_at_start():
    """Return the machine info sampled when the benchmark module was imported."""
    return dict(_START_MACHINE)


def machine_words(machine):
    """Return the one-line description of a machine entry."""
    cpu = machine.get('processor') or machine.get('cpu_model') or 'unknown CPU'
    if machine.get('processor') and machine.get('cpu_model'):
        cpu = f"{machine['cpu_model']} ({machine['processor']})"
    speed = machine.get('reference_loop_ms')
    speed = f', reference loop {speed} ms' if speed is not None else ''
    return (f"{cpu}, {machine.get('cpu_count')} CPUs, Python {machine.get('python')}, "
            f"{machine.get('platform')}, load {machine.get('loadavg_1min')} at start{speed}")


def results_path(options):
    """Return the results file a run writes: ``--results``, else by ``--quick``."""
    if getattr(options, 'results', None):
        return Path(options.results)
    return QUICK_RESULTS if options.quick else RESULTS


def add_common_options(parser):
    """Add ``--quick`` and ``--results`` to a benchmark's argument parser."""
    parser.add_argument('--quick', action='store_true', help='short smoke run')
    parser.add_argument('--results', help='results JSON to merge into (default: '
                        'bench/results.json, bench/scratch/results.json with --quick)')


def read_rss_kb(pid):
    """Return VmRSS [kB] of a process, or None."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def per_call_us(fn, number, repeat):
    """Return (best, median) µs per call of ``fn`` over ``repeat`` rounds of ``number``."""
    rounds = timeit.Timer(fn).repeat(repeat=repeat, number=number)
    per = [r / number * 1e6 for r in rounds]
    return min(per), statistics.median(per)


def percentile(values, q):
    """Return the percentile q (0 to 100, linear interpolation) of a sequence."""
    data = sorted(values)
    if not data:
        return float('nan')
    pos = (len(data) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(data) - 1)
    return data[lo] + (data[hi] - data[lo]) * (pos - lo)


def verdict(ok):
    """Return 'PASS' or 'MISS'."""
    return 'PASS' if ok else 'MISS'


def load_results(path):
    """Return the parsed results file, or {} if it is missing or unreadable."""
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def update_results(key, entry, options, started):
    """Merge ``entry`` under ``key`` (with date and machine) and regenerate RESULTS.md."""
    path = results_path(options)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = load_results(path)
    now = datetime.datetime.now(datetime.timezone.utc)
    record = {
        'date': now.isoformat(timespec='seconds'),
        'machine': machine_info_at_start(),
        'quick': bool(options.quick),
        'runtime_s': round(now.timestamp() - started, 1),
    }
    record.update(entry)
    data[key] = record
    tmp = path.with_suffix('.json.tmp')
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=1, sort_keys=False)
        f.write('\n')
    os.replace(tmp, path)
    markdown = write_markdown(path)
    print(f'\nwrote {path} [{key}] and {markdown}')
    return path


def render_markdown(data):
    """Return RESULTS.md for a parsed results file."""
    lines = ['# Benchmark results', '',
             'Generated by `bench/run_all.py` (`make bench`) from `bench/results.json`; '
             'do not edit by hand. Figures are from one machine and noisy.', '']
    keys = [k for k in ORDER if k in data] + sorted(k for k in data if k not in ORDER)
    summary = [(k, data[k]) for k in keys if data[k].get('summary')]
    if summary:
        dates = sorted({e.get('date', '?')[:10] for _k, e in summary})
        machines = {machine_words(e.get('machine', {})).rsplit(', load', 1)[0]
                    for _k, e in summary}
        quick = ' (quick run)' if any(e.get('quick') for _k, e in summary) else ''
        lines += [f'## Summary{quick}', '',
                  f'Measured {", ".join(dates)} on {"; ".join(sorted(machines))}.', '',
                  '| figure | value | target | verdict |', '|---|---|---|---|']
        for _key, entry in summary:
            for row in entry['summary']:
                lines.append('| ' + ' | '.join(str(c) for c in row) + ' |')
        lines.append('')
    for key in keys:
        entry = data[key]
        quick = ' (quick run)' if entry.get('quick') else ''
        lines += [f'## {entry.get("title", key)}{quick}', '',
                  f'{entry.get("date", "?")} on {machine_words(entry.get("machine", {}))}.',
                  '']
        for table in entry.get('tables', []):
            if table.get('title'):
                lines += [f'**{table["title"]}**', '']
            lines.append('| ' + ' | '.join(table['columns']) + ' |')
            lines.append('|' + '---|' * len(table['columns']))
            for row in table['rows']:
                lines.append('| ' + ' | '.join(str(c) for c in row) + ' |')
            lines.append('')
        for note in entry.get('notes', []):
            lines.append(f'- {note}')
        if entry.get('notes'):
            lines.append('')
    if NOTES.is_file():  # figures measured by tests and stress runs, kept by hand
        lines += ['', NOTES.read_text().strip(), '']
    return '\n'.join(lines).rstrip() + '\n'


def write_markdown(results_file):
    """Regenerate RESULTS.md beside ``results_file``; return its path."""
    results_file = Path(results_file)
    out = results_file.with_name('RESULTS.md')
    out.write_text(render_markdown(load_results(results_file)))
    return out


def print_table(table):
    """Print one of an entry's tables as aligned text."""
    rows = [table['columns']] + [[str(c) for c in row] for row in table['rows']]
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    if table.get('title'):
        print(f'\n{table["title"]}')
    for k, row in enumerate(rows):
        print('  ' + '  '.join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
        if k == 0:
            print('  ' + '  '.join('-' * w for w in widths))
    sys.stdout.flush()
