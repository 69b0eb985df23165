"""
Cost and accuracy of the core: one RK4 step, ``advance_to``, the simulator, the error.

* one dynamics ``step`` of the 3-oscillator hip-knee network (scalar path), and
  ``PatternGenerator.advance_to`` by 1 ms (one step, as the node's 1 kHz tick does) and by
  10 ms (ten steps, a 100 Hz tick);
* simulated seconds per wall second: ``cpg_sim simulate --duration 300 --dt 0.001 --csv``
  end to end (a fresh process: interpreter, imports, CSV) and ``simulation.simulate`` in
  process; target: 300 s of gait at 1 ms in under 3 s;
* accuracy after 100 hip cycles (T = 100 * 2 pi / omega) against
  ``reference_trajectory(..., rtol=1e-10, atol=1e-10)``: max |d theta| in degrees over the
  run and at its end, for dt = 1 ms (2 and 5 ms for context). The reference's own error is
  estimated against a tighter one (rtol 1e-13, atol 1e-12).

Run: ``.venv/bin/python bench/bench_core.py [--quick]``.
"""

import argparse
import math
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

import benchlib
from cpg_gait.core.network import load_network
from cpg_gait.core.network import unit_factor
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.pattern_generator import reference_trajectory
from cpg_gait.core.simulation import simulate
import numpy as np

TARGET_SIM_WALL_S = 3.0  # 300 s of gait at dt = 1 ms in under 3 s
SIM_DURATION = 300.0


def bench_steps(quick):
    """Return µs per step and per ``advance_to`` call (best and median of rounds)."""
    gen = PatternGenerator(load_network())
    coefficients = gen.coefficients[0]
    y = gen.y
    step = gen.dynamics.step
    number, repeat = (5000, 3) if quick else (50000, 7)
    out = {}
    best, median = benchlib.per_call_us(lambda: step(y, 1e-3, coefficients), number, repeat)
    out['step_us'] = {'best': best, 'median': median}
    for label, dt in (('advance_1ms_us', 1e-3), ('advance_10ms_us', 1e-2)):
        gen = PatternGenerator(load_network())
        clock = [0.0]

        def advance(gen=gen, clock=clock, dt=dt):
            clock[0] += dt
            gen.advance_to(clock[0])
        calls = number if dt < 5e-3 else number // 10
        best, median = benchlib.per_call_us(advance, calls, repeat)
        out[label] = {'best': best, 'median': median,
                      'per_step_best': best / round(dt / 1e-3)}
    return out


def bench_simulator(quick):
    """Return wall times of 300 s (30 s quick) of gait: cpg_sim end to end and in process."""
    duration = 30.0 if quick else SIM_DURATION
    repeat = 1 if quick else 3
    cpg_sim = Path(sys.executable).parent / 'cpg_sim'
    cli, startup = [], []
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / 'x.csv'
        for runs, span in ((cli, duration), (startup, 0.01)):
            for _ in range(repeat):
                t0 = time.perf_counter()
                proc = subprocess.run(
                    [str(cpg_sim), 'simulate', '--duration', f'{span:g}', '--dt', '0.001',
                     '--csv', str(csv)], capture_output=True, text=True)
                runs.append(time.perf_counter() - t0)
                if proc.returncode != 0:
                    raise RuntimeError(f'cpg_sim failed ({proc.returncode}): {proc.stderr}')
            if runs is cli:
                rows = sum(1 for _ in open(csv)) - 1
    inproc = []
    for _ in range(repeat):
        gen = PatternGenerator(load_network(), dt=1e-3)
        t0 = time.perf_counter()
        simulate(gen, duration, sample=0.01)
        inproc.append(time.perf_counter() - t0)
    return {
        'duration_s': duration, 'csv_rows': rows,
        'cli_wall_s': cli, 'inprocess_wall_s': inproc, 'cli_startup_wall_s': startup,
        'cli_startup_median_s': statistics.median(startup),
        # a quick (30 s) run: start-up once plus the integration scaled to 300 s
        'cli_300s_estimate_s': statistics.median(startup) + (
            statistics.median(cli) - statistics.median(startup)) * SIM_DURATION / duration,
        'inprocess_300s_estimate_s': statistics.median(inproc) * SIM_DURATION / duration,
        'cli_median_s': statistics.median(cli),
        'inprocess_median_s': statistics.median(inproc),
        'cli_sim_per_wall': duration / statistics.median(cli),
        'inprocess_sim_per_wall': duration / statistics.median(inproc),
    }


def bench_accuracy(quick):
    """Return max |d theta| [deg] of the fixed-step core against the solve_ivp reference."""
    net = load_network()
    cycles = 10 if quick else 100
    period = 2.0 * math.pi / net.omega
    horizon = cycles * period
    y0 = np.asarray(PatternGenerator(net).y, float)
    n = net.size
    to_deg = unit_factor(net.unit, 'deg')
    t0 = time.perf_counter()
    probe = simulate(PatternGenerator(net, dt=1e-3), horizon, sample=0.01)
    t_eval = probe.t
    ref_t, ref_y = reference_trajectory(net, y0, (0.0, horizon), t_eval=t_eval,
                                        rtol=1e-10, atol=1e-10)
    ref_seconds = time.perf_counter() - t0
    tight_t, tight_y = reference_trajectory(net, y0, (0.0, horizon), t_eval=t_eval,
                                            rtol=1e-13, atol=1e-12)
    for t in (ref_t, tight_t):
        if t.shape != t_eval.shape or np.max(np.abs(t - t_eval)) > 1e-9:
            raise RuntimeError('the reference did not return the sample grid')
    ref_theta, tight_theta = ref_y[:, :n] * to_deg, tight_y[:, :n] * to_deg
    out = {'cycles': cycles, 'horizon_s': horizon, 'reference_s': ref_seconds,
           'reference_floor_deg': float(np.max(np.abs(ref_theta - tight_theta))),
           'dt': {}}
    for dt in (1e-3, 2e-3, 5e-3):
        traj = simulate(PatternGenerator(net, dt=dt), horizon, sample=0.01)
        theta = traj.theta * to_deg
        err = np.abs(theta - ref_theta)
        tight = np.abs(theta - tight_theta)
        out['dt'][f'{dt * 1e3:g}ms'] = {
            'max_deg': float(err.max()), 'end_deg': float(err[-1].max()),
            'max_vs_tight_deg': float(tight.max()),
            'per_joint_max_deg': dict(zip(net.names, err.max(axis=0).tolist())),
        }
    return out


def tables(steps, sim, acc):
    """Return the entry's display tables."""
    target = f'< {TARGET_SIM_WALL_S:g} s'
    cli_ok = sim['cli_300s_estimate_s'] < TARGET_SIM_WALL_S
    in_ok = sim['inprocess_300s_estimate_s'] < TARGET_SIM_WALL_S
    full = sim['duration_s'] == SIM_DURATION
    span = f"{sim['duration_s']:g} s at 1 ms"
    cli_est = '' if full else f" -> {sim['cli_300s_estimate_s']:.2f} s for 300 s"
    in_est = '' if full else f" -> {sim['inprocess_300s_estimate_s']:.2f} s for 300 s"
    cost = {'title': 'Cost (3-oscillator hip-knee network, scalar RK4)',
            'columns': ['figure', 'value', 'target', 'verdict'],
            'rows': [
                ['one dynamics `step`', f"{steps['step_us']['best']:.2f} µs "
                 f"(median {steps['step_us']['median']:.2f})", '', ''],
                ['`advance_to` +1 ms (1 step)', f"{steps['advance_1ms_us']['best']:.2f} µs "
                 f"(median {steps['advance_1ms_us']['median']:.2f})", '', ''],
                ['`advance_to` +10 ms (10 steps)',
                 f"{steps['advance_10ms_us']['best']:.1f} µs "
                 f"({steps['advance_10ms_us']['per_step_best']:.2f} µs/step)", '', ''],
                [f'{span}: `cpg_sim simulate` end to end',
                 f"{sim['cli_median_s']:.2f} s{cli_est} "
                 f"({sim['cli_sim_per_wall']:.0f} sim s / wall s)", target,
                 benchlib.verdict(cli_ok)],
                ['`cpg_sim simulate --duration 0.01` (process start-up)',
                 f"{sim['cli_startup_median_s']:.2f} s", '', ''],
                [f'{span}: `simulate()` in process',
                 f"{sim['inprocess_median_s']:.2f} s{in_est} "
                 f"({sim['inprocess_sim_per_wall']:.0f} sim s / wall s)", target,
                 benchlib.verdict(in_ok)],
            ]}
    accuracy = {'title': f"Accuracy after {acc['cycles']} hip cycles ({acc['horizon_s']:.0f} s) "
                         'against solve_ivp DOP853 rtol = atol = 1e-10',
                'columns': ['dt', 'max abs(dtheta) over the run', 'at the end',
                            'vs rtol 1e-13 reference'],
                'rows': [[k, f"{v['max_deg']:.2g}°", f"{v['end_deg']:.2g}°",
                          f"{v['max_vs_tight_deg']:.2g}°"] for k, v in acc['dt'].items()]}
    return [cost, accuracy]


def main(argv=None):
    """Run the core benchmarks, print them and merge them into the results."""
    parser = argparse.ArgumentParser(prog='bench_core', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    options = parser.parse_args(argv)
    started = time.time()
    print('bench_core: step and advance_to ...', flush=True)
    steps = bench_steps(options.quick)
    print('bench_core: simulator ...', flush=True)
    sim = bench_simulator(options.quick)
    print('bench_core: accuracy ...', flush=True)
    acc = bench_accuracy(options.quick)
    entry_tables = tables(steps, sim, acc)
    for table in entry_tables:
        benchlib.print_table(table)
    floor, one = acc['reference_floor_deg'], acc['dt']['1ms']
    notes = [
        f'the reference itself (rtol 1e-10) is off by up to {floor:.2g}° from one at rtol '
        f"1e-13; against that tighter one the 1 ms error is {one['max_vs_tight_deg']:.2g}°"
        + (': at 1 ms the specified reference is the larger error'
           if one['max_deg'] <= 2 * floor else ''),
        '`cpg_sim` end to end includes the process start, imports and writing '
        f"{sim['csv_rows']} CSV rows; median of {len(sim['cli_wall_s'])} runs",
    ]
    for note in notes:
        print(f'  note: {note}')
    cost = entry_tables[0]['rows']
    summary = [
        ['RK4 step, 3-oscillator network', cost[0][1].split(' (')[0], '', ''],
        ['`advance_to` by 1 ms', cost[1][1].split(' (')[0], '', ''],
        [cost[3][0], cost[3][1], cost[3][2], cost[3][3]],
        [cost[5][0], cost[5][1], cost[5][2], cost[5][3]],
        [f"max abs(dtheta) after {acc['cycles']} hip cycles, dt = 1 ms (2 / 5 ms)",
         f"{one['max_deg']:.2g}° ({acc['dt']['2ms']['max_deg']:.2g}° / "
         f"{acc['dt']['5ms']['max_deg']:.2g}°) vs solve_ivp rtol 1e-10", '', ''],
    ]
    benchlib.update_results('core', {
        'summary': summary,
        'title': 'Core: integrator step, simulator throughput, accuracy (bench_core.py)',
        'steps': steps, 'simulator': sim, 'accuracy': acc,
        'targets': {'sim_300s_wall_s': TARGET_SIM_WALL_S},
        'verdicts': {'cli': entry_tables[0]['rows'][3][3],
                     'inprocess': entry_tables[0]['rows'][5][3]},
        'tables': entry_tables, 'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
