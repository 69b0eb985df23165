"""
The physical client's targets, measured: dm_control's walker driven by the references.

* hung: tracking RMS per joint at omega = 1 ... 4 rad/s, A_h = 50 deg (target <= 2 deg);
* boom, walking preset, omega in {2, 3, 4} x A_h in {30, 40, 50}, without and with touchdown
  phase resetting (gain 0.5, at most 0.1 rad a touchdown): 30 s without a fall, speed >= 80 %
  of the predicted, swing scuffing <= 5 %, stance slip <= 0.05 m/s;
* the two A_h = 50 deg gaits started at A_h = 30 deg and ramped (the start-up matters);
* pushes of +-150 N x 0.2 s at mid-run (omega 3, A_h 40): distance >= 90 % of the unpushed;
* free (the moonshot): the stance hip balancing the torso, phase resetting; the best of a few
  variants, its distance and fall time;
* real_time_factor of the in-process runs (target >= 10).

Run: ``nice -n 10 .venv/bin/python bench/bench_walker.py [--quick]``. Prints the tables,
writes ``bench/walker_results.json`` (``bench/scratch/`` with --quick) and the figures
``docs/img/walker_boom.png`` (a pose strip and tracking) and ``docs/img/walker_speed.png``.
"""

import argparse
import dataclasses
import json
import math
from pathlib import Path
import statistics
import sys

from cpg_gait.network import config_dir, load_network
from cpg_gait.robot_map import load_robot_map
from cpg_gait.walker import load_controller, run_walk

BENCH = Path(__file__).resolve().parent
IMG = BENCH.parent / 'docs' / 'img'
RESET = 0.5
MAX_STEP = 0.1


def verdict(ok):
    """Return 'PASS' or 'MISS'."""
    return 'PASS' if ok else 'MISS'


def boom_row(result):
    """Return the figures and verdicts of one boom run."""
    s = result.summary()
    ratio = s['speed_mps'] / s['predicted_speed_mps']
    ok = (not s['fell'] and ratio >= 0.8 and s['swing_scuff_fraction'] <= 0.05
          and s['stance_slip_mps'] <= 0.05)
    return {'fell': s['fell'], 'speed_mps': round(s['speed_mps'], 3),
            'predicted_speed_mps': round(s['predicted_speed_mps'], 3),
            'speed_ratio': round(ratio, 3),
            'swing_scuff_fraction': round(s['swing_scuff_fraction'], 3),
            'stance_slip_mps': round(s['stance_slip_mps'], 3),
            'distance_m': round(s['distance_m'], 2),
            'max_saturation': round(max(s['torque_saturation_fraction'].values()), 3),
            'torque_saturation_fraction': {k: round(v, 3) for k, v in
                                           s['torque_saturation_fraction'].items()},
            'boom_torque_rms': round(result.boom_torque_rms, 1),
            'real_time_factor': round(s['real_time_factor'], 1), 'verdict': verdict(ok)}


def main():
    """Run the benchmark and print its tables."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='10 s runs, scratch output')
    args = parser.parse_args()
    duration = 10.0 if args.quick else 30.0
    network = load_network(config_dir() / 'hip_knee_walk.yaml')
    robot = load_robot_map('walker')
    controller = load_controller()
    out = {'duration_s': duration, 'controller': 'config/walker_controller.yaml',
           'network': 'config/hip_knee_walk.yaml'}
    rtf = []

    print('hung, A_h 50 deg: tracking RMS [deg] per joint (target <= 2)')
    out['hung'] = []
    for omega in (1.0, 2.0, 3.0, 4.0):
        r = run_walk(network, robot, controller, 'hung', omega, 50.0, 8.0, record=False)
        worst = max(r.tracking_rms_deg.values())
        rtf.append(r.real_time_factor)
        row = {'omega': omega, 'tracking_rms_deg': {k: round(v, 3) for k, v in
                                                    r.tracking_rms_deg.items()},
               'verdict': verdict(worst <= 2.0)}
        out['hung'].append(row)
        print(f'  omega {omega:g}: ' + ', '.join(f'{k} {v:.2f}' for k, v in
                                                 r.tracking_rms_deg.items())
              + f'  {row["verdict"]}')

    print(f'boom, walking preset, {duration:g} s: speed / predicted, scuff, slip')
    out['boom'] = []
    plotted = None
    for gain in (0.0, RESET):
        for omega in (2.0, 3.0, 4.0):
            for amplitude in (30.0, 40.0, 50.0):
                keep = gain == RESET and omega == 3.0 and amplitude == 40.0
                r = run_walk(network, robot, controller, 'boom', omega, amplitude, duration,
                             phase_reset_gain=gain, max_phase_step=MAX_STEP, record=keep)
                if keep:
                    plotted = r
                rtf.append(r.real_time_factor)
                row = {'phase_reset_gain': gain, 'omega': omega, 'hip_amplitude_deg': amplitude,
                       **boom_row(r)}
                out['boom'].append(row)
                print(f'  reset {gain:g} omega {omega:g} A_h {amplitude:g}: '
                      f'{"FELL " if row["fell"] else ""}{100 * row["speed_ratio"]:5.0f} % of '
                      f'{row["predicted_speed_mps"]:.2f} m/s, scuff '
                      f'{100 * row["swing_scuff_fraction"]:4.1f} %, slip '
                      f'{row["stance_slip_mps"]:.3f} m/s, sat {row["max_saturation"]:.2f}, '
                      f'{row["verdict"]}', flush=True)

    print('boom, started at A_h 30 deg and ramped over two cycles (no phase reset)')
    out['boom_ramped_start'] = []
    for omega, amplitude in ((3.0, 50.0), (4.0, 50.0)):
        r = run_walk(network, robot, controller, 'boom', omega, amplitude, duration,
                     record=False, start_gait=(omega, 30.0))
        row = {'omega': omega, 'hip_amplitude_deg': amplitude, 'start_gait': [omega, 30.0],
               **boom_row(r)}
        out['boom_ramped_start'].append(row)
        print(f'  omega {omega:g} A_h {amplitude:g}: {"FELL " if row["fell"] else ""}'
              f'{100 * row["speed_ratio"]:5.0f} % of {row["predicted_speed_mps"]:.2f} m/s, '
              f'scuff {100 * row["swing_scuff_fraction"]:4.1f} %, slip '
              f'{row["stance_slip_mps"]:.3f} m/s, {row["verdict"]}', flush=True)

    print('pushes at mid-run, omega 3, A_h 40: distance / unpushed (target >= 0.9)')
    out['push'] = []
    for gain in (0.0, RESET):
        base = next(row for row in out['boom'] if row['phase_reset_gain'] == gain
                    and row['omega'] == 3.0 and row['hip_amplitude_deg'] == 40.0)
        for force in (150.0, -150.0):
            r = run_walk(network, robot, controller, 'boom', 3.0, 40.0, duration,
                         pushes=[(duration / 2, force, 0.2)], phase_reset_gain=gain,
                         max_phase_step=MAX_STEP, record=False)
            ratio = r.distance_m / base['distance_m'] if base['distance_m'] > 0 else 0.0
            row = {'phase_reset_gain': gain, 'force_n': force, 'fell': r.fell,
                   'distance_m': round(r.distance_m, 2), 'ratio': round(ratio, 3),
                   'verdict': verdict(not r.fell and ratio >= 0.9)}
            out['push'].append(row)
            print(f'  reset {gain:g} push {force:+g} N: {row["distance_m"]:.2f} m = '
                  f'{ratio:.2f} of {base["distance_m"]:.2f} m  {row["verdict"]}')

    print('free: stance-hip torso balance, phase resetting (best of the variants)')
    out['free'] = []
    for pitch, speed, omega, amplitude in ((5.0, 0.0, 3.0, 40.0), (15.0, 1.0, 4.0, 30.0),
                                           (10.0, 1.0, 4.0, 30.0), (15.0, 1.0, 3.0, 40.0)):
        c = dataclasses.replace(controller, torso_pitch=math.radians(pitch),
                                balance=(1000.0, 100.0))
        r = run_walk(network, robot, c, 'free', omega, amplitude, 10.0,
                     phase_reset_gain=RESET, max_phase_step=MAX_STEP, record=False,
                     start_speed=speed)
        row = {'torso_pitch_deg': pitch, 'start_speed_mps': speed, 'omega': omega,
               'hip_amplitude_deg': amplitude, 'fell': r.fell, 'fall_time_s': r.fall_time_s,
               'distance_m': round(r.distance_m, 2)}
        out['free'].append(row)
        print(f'  pitch {pitch:g} deg, start {speed:g} m/s, omega {omega:g}, A_h '
              f'{amplitude:g}: fell at {r.fall_time_s} s, {r.distance_m:.2f} m')

    out['real_time_factor'] = {'median': round(statistics.median(rtf), 1),
                               'min': round(min(rtf), 1), 'max': round(max(rtf), 1),
                               'verdict': verdict(statistics.median(rtf) >= 10.0)}
    print(f'real_time_factor in process: median {out["real_time_factor"]["median"]}, '
          f'{out["real_time_factor"]["min"]} ... {out["real_time_factor"]["max"]}  '
          f'{out["real_time_factor"]["verdict"]}')

    target = BENCH / ('scratch' if args.quick else '') / 'walker_results.json'
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(out, indent=1) + '\n')
    img = (BENCH / 'scratch') if args.quick else IMG
    img.mkdir(parents=True, exist_ok=True)
    from cpg_gait.walker_plot import plot_walk
    plot_walk(plotted, robot, img / 'walker_boom.png',
              title=f'boom, walking preset, phase reset {RESET:g}, omega 3 rad/s, A_h 40 deg')
    speed_figure(out['boom'], img / 'walker_speed.png')
    print(f'wrote {target}, {img / "walker_boom.png"}, {img / "walker_speed.png"}')
    return 0


def speed_figure(rows, path):
    """Write bars of speed / predicted per gait, without and with phase resetting."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 3.6), dpi=110)
    gaits = sorted({(r['omega'], r['hip_amplitude_deg']) for r in rows})
    for k, gain in enumerate((0.0, RESET)):
        values = [next(r['speed_ratio'] for r in rows if r['phase_reset_gain'] == gain
                       and (r['omega'], r['hip_amplitude_deg']) == g) for g in gaits]
        ax.bar([i + 0.4 * k for i in range(len(gaits))], values, width=0.4,
               label=f'phase reset gain {gain:g}')
    ax.axhline(0.8, color='k', ls='--', lw=1, label='target 0.8')
    ax.set_xticks([i + 0.2 for i in range(len(gaits))],
                  [f'ω {w:g}\nA {a:g}°' for w, a in gaits])
    ax.set(ylabel='speed / predicted', title='walker on the boom: walking preset')
    ax.legend(fontsize=8)
    ax.grid(True, axis='y', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == '__main__':
    sys.exit(main())
