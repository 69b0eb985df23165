"""
Run the benchmarks (``make bench``): core, scale, calibration, node; then regenerate RESULTS.md.

::

    .venv/bin/python bench/run_all.py [--quick] [--only core|scale|calibration|node ...]

Each benchmark runs in its own process (``bench/bench_NAME.py``), prints its figures with
PASS/MISS against its targets and merges its entry into ``bench/results.json``
(``bench/scratch/results.json`` with ``--quick``, so that a smoke run never replaces the
full figures). These are benchmarks, not tests: a MISS is reported, not failed; the exit
status is non-zero only when a benchmark could not run.
"""

import argparse
import subprocess
import sys
import time

import benchlib

NAMES = benchlib.ORDER


def verdict_lines(data, names):
    """Return one line per target verdict found in the results of ``names``."""
    lines = []
    for name in names:
        entry = data.get(name, {})
        for table in entry.get('tables', []):
            columns = table['columns']
            if 'verdict' not in columns:
                continue
            k = columns.index('verdict')
            for row in table['rows']:
                if row[k] in ('PASS', 'MISS'):
                    lines.append(f'  {row[k]}  {name}: {row[0]} — {row[1]}')
    return lines


def main(argv=None):
    """Run the selected benchmarks; return 0 unless one of them failed to run."""
    parser = argparse.ArgumentParser(prog='run_all', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    parser.add_argument('--only', action='append', choices=NAMES, metavar='NAME',
                        help=f'run only this benchmark (repeatable): {", ".join(NAMES)}')
    options = parser.parse_args(argv)
    names = [n for n in NAMES if not options.only or n in options.only]
    extra = (['--quick'] if options.quick else []) + \
        (['--results', options.results] if options.results else [])
    started = time.monotonic()
    failed = []
    for name in names:
        print(f'=== bench_{name}{" (quick)" if options.quick else ""}', flush=True)
        t0 = time.monotonic()
        code = subprocess.call(
            [sys.executable, str(benchlib.BENCH_DIR / f'bench_{name}.py')] + extra)
        print(f'=== bench_{name}: {time.monotonic() - t0:.1f} s'
              + (f', FAILED (exit {code})' if code else '') + '\n', flush=True)
        if code:
            failed.append(name)
    path = benchlib.results_path(options)
    markdown = benchlib.write_markdown(path)
    print('Verdicts:')
    for line in verdict_lines(benchlib.load_results(path), names) or ['  (none)']:
        print(line)
    print(f'\n{path} and {markdown} written; total {time.monotonic() - started:.1f} s'
          + (f'; failed: {", ".join(failed)}' if failed else ''))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
