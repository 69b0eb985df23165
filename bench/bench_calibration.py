"""
How close the limit cycle comes to its targets, harmonic balance against the calibration.

Over a grid of (ω, A_h) spanning the advertised range (``cpg_gait.robot.inputs.PARAMETERS``), the
pattern generator runs at the node's step (1 ms) onto its limit cycle, with the paper's
harmonic balance (``correction=None``) and with the calibration table (the default); after
600 s of settling, each run's worst errors over two hip cycles are measured with
``cpg_gait.core.calibration.measure`` / ``errors``: hip amplitude, every knee half-cycle
amplitude, period. Targets: 0.5 %, 1 %, 0.5 %. Also what calibrating costs: one gait from
scratch, a table look-up, ``resolve`` (what a parameter change runs) and a step during
a ramp.

Run: ``.venv/bin/python bench/bench_calibration.py [--quick] [--harmonic-range]``
(``--harmonic-range`` also measures harmonic balance over the former range,
ω 0.1 … 20 rad/s × A_h 1° … 80°).
"""

import argparse
import math
import sys
import time
import timeit

import benchlib
from cpg_gait.core.calibration import calibrate, errors, measure
from cpg_gait.core.calibration_table import table_for
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.inputs import SPECS
import numpy as np

TARGETS = {'hip': 0.005, 'other': 0.01, 'period': 0.005}

#: Integration [s] from the target state before measuring: the slowest mode (knees, large
#: A_h, low ω) decays in about 150 s.
SETTLE = 600.0


def grid(low, high, count):
    """Return ``count`` points from ``low`` to ``high``, evenly spaced in log."""
    return [float(v) for v in np.geomspace(low, high, count)]


def gait_errors(net, omega, amplitude, correction):
    """Return the worst errors of the gait run at 1 ms (None if it has no hip cycle)."""
    try:
        gen = PatternGenerator(net, omega=omega, hip_amplitude=amplitude, dt=1e-3,
                               max_gap=math.inf, correction=correction)
        table = measure(gen, settle=max(SETTLE, 4 * math.pi / omega))
    except Exception as err:  # noqa: B902 - a gait that has no regular cycle is a figure
        return str(err)
    return errors(table, net.with_hip_amplitude(amplitude), omega, amplitude)


def cell(e):
    """Return one table cell: hip / knee / period in %."""
    if isinstance(e, str):
        return 'no cycle'
    return f"{100 * e['hip']:.2f} / {100 * e['other']:.2f} / {100 * e['period']:.2f}"


def error_table(title, net, omegas, amplitudes, correction):
    """Measure a grid; return (markdown table, worst errors, all errors)."""
    rows, worst, runs = [], dict.fromkeys(TARGETS, 0.0), []
    for w in omegas:
        row = [f'{w:.3g}']
        for a in amplitudes:
            e = gait_errors(net, w, a, correction)
            runs.append({'omega': w, 'hip_amplitude_deg': a, 'errors': e})
            row.append(cell(e))
            for k in TARGETS:
                worst[k] = max(worst[k], math.inf if isinstance(e, str) else e[k])
        rows.append(row)
        print(f'  {title[:30]}: omega {w:.3g} done', flush=True)
    columns = ['ω [rad/s] \\ A_h'] + [f'{a:.3g}°' for a in amplitudes]
    return {'title': title + ' — hip / knee / period error [%]', 'columns': columns,
            'rows': rows}, worst, runs


def costs(net, quick):
    """Return the timings [s] of calibrating, looking up and changing a gait."""
    out = {}
    gaits = [(1.0, 50.0), (4.0, 60.0)]
    if not quick:
        gaits += [(0.5, 20.0), (20.0, 80.0), (0.7, 10.0)]
    for w, a in gaits:
        t0 = time.perf_counter()
        _, _, count = calibrate(net, w, a)
        out[f'calibrate ω {w:g}, A_h {a:g}°'] = (time.perf_counter() - t0, count)
    table = table_for(net)
    best, _ = benchlib.per_call_us(lambda: table.correction(1.3, 37.0), 2000, 5)
    out['table look-up'] = best * 1e-6
    gen = PatternGenerator(net)
    best, _ = benchlib.per_call_us(lambda: gen.resolve(2.0, 30.0), 200, 5)
    out['check_target'] = best * 1e-6
    for name, correction in (('ramp step, harmonic balance', None), ('ramp step', 'auto')):
        gen = PatternGenerator(net, correction=correction, transition_time=1000.0)
        gen.set_target(omega=2.0, hip_amplitude=30.0)
        timer = timeit.Timer(lambda: gen.advance_to(gen.t + 1e-3))
        out[name] = min(timer.repeat(repeat=5, number=500)) / 500
    t0 = time.perf_counter()
    PatternGenerator(net)
    out['PatternGenerator()'] = time.perf_counter() - t0
    return out


def main(argv=None):
    """Run the benchmark, print the tables and merge them into the results."""
    parser = argparse.ArgumentParser(prog='bench_calibration',
                                     description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    parser.add_argument('--harmonic-range', action='store_true',
                        help='also harmonic balance over ω 0.1 … 20 × A_h 1° … 80°')
    options = parser.parse_args(argv)
    started = time.time()
    net = load_network()
    count = 3 if options.quick else 7
    w_spec, a_spec = SPECS['omega'], SPECS['hip_amplitude']
    omegas = grid(w_spec.low, w_spec.high, count)
    amplitudes = grid(math.degrees(a_spec.low), math.degrees(a_spec.high), count)
    tables, worst = [], {}
    for name, correction in (('harmonic balance', None), ('calibrated', 'auto')):
        table, worst[name], _ = error_table(
            f'{name.capitalize()}, advertised range', net, omegas, amplitudes, correction)
        tables.append(table)
        benchlib.print_table(table)
    if options.harmonic_range:
        table, _, _ = error_table('Harmonic balance, former range 0.1 … 20 rad/s × 1 … 80°',
                                  net, grid(0.1, 20.0, count), grid(1.0, 80.0, count), None)
        tables.append(table)
        benchlib.print_table(table)
    timing = costs(net, options.quick)
    rows = []
    for name, value in timing.items():
        if isinstance(value, tuple):
            rows.append([name, f'{value[0] * 1e3:.0f} ms ({value[1]} runs)'])
        else:
            rows.append([name, f'{value * 1e6:.1f} µs' if value < 1e-3
                         else f'{value * 1e3:.1f} ms'])
    cost_table = {'title': 'What calibrating costs', 'columns': ['operation', 'time'],
                  'rows': rows}
    tables.append(cost_table)
    benchlib.print_table(cost_table)
    after = worst['calibrated']
    ok = all(after[k] <= TARGETS[k] for k in TARGETS)
    words = ' / '.join(f'{100 * worst["harmonic balance"][k]:.2f}' for k in TARGETS)
    summary = [
        [f'worst hip / knee / period error over {count} x {count} gaits of the advertised '
         f'range (ω {w_spec.low:g} … {w_spec.high:g} rad/s × A_h '
         f'{math.degrees(a_spec.low):.0f} … {math.degrees(a_spec.high):.0f}°), 1 ms step',
         ' / '.join(f'{100 * after[k]:.2f}' for k in TARGETS) + f' % (harmonic balance: '
         f'{words} %)', '0.5 / 1 / 0.5 %', benchlib.verdict(ok)],
        ['check_target with the calibration (a parameter change)',
         f"{timing['check_target'] * 1e3:.2f} ms", '< 50 ms',
         benchlib.verdict(timing['check_target'] < 0.05)],
    ]
    verdicts = {'title': 'Against the targets',
                'columns': ['figure', 'value', 'target', 'verdict'], 'rows': summary}
    tables.insert(0, verdicts)
    benchlib.print_table(verdicts)
    benchlib.update_results('calibration', {
        'summary': summary,
        'title': 'Limit cycle against its targets (bench_calibration.py)',
        'worst': worst, 'timing_s': {k: (v[0] if isinstance(v, tuple) else v)
                                     for k, v in timing.items()},
        'tables': tables,
        'notes': [f'errors are the worst over two hip cycles after {SETTLE:g} s (at least two '
                  'cycles) of settling from the target state, integrated at 1 ms'],
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
