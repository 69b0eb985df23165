"""
How the cost of one RK4 step grows with the network: ``ring_network(n)``, n = 3 … 3000.

For each n, one dynamics ``step`` (``gen.dynamics.step(gen.y, 1e-3, gen.coefficients[0])``)
on the scalar path (the default for n <= ``SCALAR_LIMIT``; forced with
``vectorised=False`` for n = 30 to compare) and on the numpy path (``vectorised=True``).
Reports µs per step and the fits: µs per oscillator per step (least squares, and the
marginal slope between the two largest n) and the log-log exponent (1 = linear), and where
the two paths cost the same. Also the time to build the generator (``PatternGenerator``).

Run: ``.venv/bin/python bench/bench_scale.py [--quick]``.
"""

import argparse
import math
import sys
import time
import timeit

import benchlib
from cpg_gait.core.dynamics import SCALAR_LIMIT
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.presets import ring_network
import numpy as np

SIZES = (3, 30, 300, 3000)
SCALAR_SIZES = (3, 30)


def step_cost(n, vectorised, quick):
    """Return (best µs per step, median µs per step, build seconds, path name)."""
    t0 = time.perf_counter()
    gen = PatternGenerator(ring_network(n), vectorised=vectorised)
    build = time.perf_counter() - t0
    step, y, coefficients = gen.dynamics.step, gen.y, gen.coefficients[0]
    timer = timeit.Timer(lambda: step(y, 1e-3, coefficients))
    number, _ = timer.autorange()  # at least 0.2 s a round
    if not quick:
        number *= 2
    rounds = [r / number * 1e6 for r in timer.repeat(repeat=3 if quick else 7, number=number)]
    path = 'numpy' if gen.dynamics.vectorised else 'scalar'
    return min(rounds), float(np.median(rounds)), build, path


def fit(ns, costs):
    """Return the least-squares line, the marginal slope and the log-log exponents."""
    ns, costs = np.asarray(ns, float), np.asarray(costs, float)
    slope, intercept = np.polyfit(ns, costs, 1)
    exponent = np.polyfit(np.log(ns), np.log(costs), 1)[0]
    marginal = (costs[-1] - costs[-2]) / (ns[-1] - ns[-2])
    tail = math.log(costs[-1] / costs[-2]) / math.log(ns[-1] / ns[-2])
    return {'us_per_osc': float(slope), 'intercept_us': float(intercept),
            'marginal_us_per_osc': float(marginal), 'loglog_exponent': float(exponent),
            'loglog_exponent_last_pair': float(tail),
            'sizes': [int(n) for n in ns]}


def main(argv=None):
    """Run the scaling benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_scale', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    options = parser.parse_args(argv)
    started = time.time()
    runs = []
    for n in SIZES:
        for vectorised in ((None, True) if n <= SCALAR_LIMIT else
                           ((False, True) if n in SCALAR_SIZES else (True,))):
            best, median, build, path = step_cost(n, vectorised, options.quick)
            how = 'default' if vectorised is None or (vectorised and n > SCALAR_LIMIT) \
                else 'forced'
            runs.append({'n': n, 'path': path, 'how': how, 'step_us': best,
                         'step_us_median': median, 'build_s': build,
                         'us_per_osc': best / n})
            print(f'  n = {n:5d}  {path:6s} ({how:7s})  {best:9.2f} µs/step  '
                  f'(median {median:.2f}; build {build * 1e3:.0f} ms)', flush=True)
    scalar = [r for r in runs if r['path'] == 'scalar']
    vector = [r for r in runs if r['path'] == 'numpy']
    fits = {'scalar': fit([r['n'] for r in scalar], [r['step_us'] for r in scalar]),
            'numpy': fit([r['n'] for r in vector], [r['step_us'] for r in vector])}
    s, v = fits['scalar'], fits['numpy']
    # where the scalar line (through its points) meets the numpy one
    crossover = (v['intercept_us'] - s['intercept_us']) / (s['us_per_osc'] - v['us_per_osc']) \
        if s['us_per_osc'] > v['us_per_osc'] else float('nan')
    fits['crossover_n'] = crossover
    rows = [[r['n'], r['path'] + (' (forced)' if r['how'] == 'forced' else ''),
             f"{r['step_us']:.2f}", f"{r['us_per_osc']:.3f}", f"{r['build_s'] * 1e3:.0f}"]
            for r in runs]
    table = {'title': 'Cost of one RK4 step of `ring_network(n)`',
             'columns': ['n', 'path', 'µs / step', 'µs / oscillator', 'build ms'],
             'rows': rows}
    fit_table = {'title': 'Fits',
                 'columns': ['path', 'µs / oscillator / step (fit)', 'marginal (last pair)',
                             'fixed µs', 'log-log exponent (all / last pair)'],
                 'rows': [[name, f"{f['us_per_osc']:.3f}", f"{f['marginal_us_per_osc']:.3f}",
                           f"{f['intercept_us']:.1f}",
                           f"{f['loglog_exponent']:.2f} / "
                           f"{f['loglog_exponent_last_pair']:.2f}"]
                          for name, f in (('scalar (n = 3, 30)', s),
                                          ('numpy (n = 3 … 3000)', v))]}
    benchlib.print_table(table)
    benchlib.print_table(fit_table)
    notes = [f'the two paths cost the same at n ≈ {crossover:.0f} '
             f'(the scalar path is the default for n <= {SCALAR_LIMIT})']
    print(f'  note: {notes[0]}')
    summary = [
        ['RK4 step of `ring_network(n)`, numpy path, n = 3 … 3000',
         f"{v['us_per_osc']:.3f} µs per oscillator + {v['intercept_us']:.0f} µs "
         f"(log-log exponent {v['loglog_exponent_last_pair']:.2f} for n = 300 → 3000)", '', ''],
        ['RK4 step, scalar path (n = 3, 30)',
         f"{s['us_per_osc']:.2f} µs per oscillator (exponent {s['loglog_exponent']:.2f}); "
         f'same cost as numpy at n ≈ {crossover:.0f}', '', ''],
    ]
    benchlib.update_results('scale', {
        'summary': summary,
        'title': 'Scaling with the network size (bench_scale.py)',
        'runs': runs, 'fits': fits, 'scalar_limit': SCALAR_LIMIT,
        'tables': [table, fit_table], 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
