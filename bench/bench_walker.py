"""
The physical client's targets, measured: dm_control's walker driven by the references.

* hung: tracking RMS per joint at omega = 1 ... 4 rad/s, A_h = 50 deg (target <= 2 deg);
* boom, walking preset, from rest, omega in {2, 3, 4} x A_h in {30, 40, 50}, without and with
  touchdown phase resetting (gain 0.5, at most 0.1 rad a touchdown): 30 s without a fall,
  speed >= 80 % of the predicted, swing scuffing <= 5 %, stance slip <= 0.05 m/s (the sole
  sliding at its centre of pressure; the foot centre's speed, rolling included, beside it);
* the swing foot's clearance: in those boom runs, the worst swing's centred part over which
  the foot is >= 1 cm above the floor (each swing from the foot going light to its next
  loaded edge) and the fraction of all swing time it is; on the simulated cycle at
  A_h = 20 ... 50 deg, how much of the swing (centred) clears 1 cm in the paper's kinematics
  and on the walker's legs (timed from the robot map's touchdown lag), for the walking preset
  and the paper's knee sets;
* the A_h = 50 deg gaits started at A_h = 30 deg and ramped (the start-up matters);
* pushes of +-150 N x 0.2 s at mid-run (omega 3, A_h 40), without and with phase resetting:
  distance >= 90 % of the unpushed run's;
* free (the moonshot): the stance hip balancing the torso, phase resetting; a few variants,
  their distance and fall time;
* real_time_factor of the in-process runs (target >= 10).

Run: ``nice -n 10 .venv/bin/python bench/bench_walker.py [--quick]``. Prints the tables,
writes ``bench/walker_results.json``, merges the ``walker`` entry (its tables: the walker
section of ``bench/RESULTS.md``) into ``bench/results.json`` and draws
``docs/img/walker_boom.png`` (poses and both legs around the +150 N push, with resetting)
and ``docs/img/walker_speed.png``; with --quick (10 s runs) everything goes to
``bench/scratch/``.
"""

import argparse
import dataclasses
import json
import math
from pathlib import Path
import statistics
import sys
import time

import benchlib
from cpg_gait.core.network import config_dir, load_network
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.walker.body import load_controller, load_model, run_walk
from cpg_gait.walker.walk_preset import clear_spans, walker_parameters

BENCH = Path(__file__).resolve().parent
IMG = BENCH.parent / 'docs' / 'img'
RESET = 0.5
MAX_STEP = 0.1
GRID = [(w, a) for w in (2.0, 3.0, 4.0) for a in (30.0, 40.0, 50.0)]
PUSH = (3.0, 40.0)
AMPLITUDES = (20.0, 30.0, 40.0, 50.0)
FREE = ((5.0, 0.0, 3.0, 40.0), (15.0, 1.0, 4.0, 30.0), (10.0, 1.0, 4.0, 30.0),
        (15.0, 1.0, 3.0, 40.0))  # torso pitch [deg], start speed [m/s], omega, A_h


def verdict(ok):
    """Return 'PASS' or 'MISS'."""
    return 'PASS' if ok else 'MISS'


def boom_row(result, omega):
    """Return the figures and verdicts of one boom run at ``omega`` [rad/s]."""
    s = result.summary()
    ratio = s['speed_mps'] / s['predicted_speed_mps']
    ok = (not s['fell'] and ratio >= 0.8 and s['swing_scuff_fraction'] <= 0.05
          and s['stance_slip_mps'] <= 0.05)
    return {'fell': s['fell'], 'speed_mps': round(s['speed_mps'], 3),
            'predicted_speed_mps': round(s['predicted_speed_mps'], 3),
            'speed_ratio': round(ratio, 3),
            'swing_scuff_fraction': round(s['swing_scuff_fraction'], 3),
            'stance_slip_mps': round(s['stance_slip_mps'], 3),
            'stance_foot_speed_mps': round(result.stance_foot_speed_mps, 3),
            'distance_m': round(s['distance_m'], 2),
            'max_saturation': round(max(s['torque_saturation_fraction'].values()), 3),
            'torque_saturation_fraction': {k: round(v, 3) for k, v in
                                           s['torque_saturation_fraction'].items()},
            'boom_torque_rms': round(result.boom_torque_rms, 1),
            'swing_clear_span': round(result.swing_clear_span, 2),
            'swing_clear_fraction': round(result.swing_clear_fraction, 3),
            # each foot swings once a cycle; the second half of the run is measured
            'swing_count': result.swing_count,
            'swings_expected': round(result.duration_s * omega / (2 * math.pi), 1),
            'real_time_factor': round(s['real_time_factor'], 1), 'verdict': verdict(ok)}


def cell(row):
    """Return a boom row as 'speed %, scuff %, slip [m/s] (fell) — verdict'."""
    fell = ', FELL' if row['fell'] else ''
    return (f'{100 * row["speed_ratio"]:.0f} %, {100 * row["swing_scuff_fraction"]:.1f} %, '
            f'{row["stance_slip_mps"]:.3f}{fell} — {row["verdict"]}')


def clearance_cell(row):
    """Return a boom row's clearance as 'worst centred span %, share of swing time %'."""
    return (f'{100 * row["swing_clear_span"]:.0f} %, '
            f'{100 * row["swing_clear_fraction"]:.0f} %')


class Bench:
    """The runs of the benchmark, sharing the network, map, controller and duration."""

    def __init__(self, duration):
        self.duration = duration
        self.network = load_network(config_dir() / 'hip_knee_walk.yaml')
        self.robot = load_robot_map('walker_boom')
        self.controller = load_controller()
        self.rtf = []
        self.plotted = None
        self.plotted_push = None

    def walk(self, mode, omega, amplitude, duration=None, controller=None, **kw):
        """Run one walk; keep its real-time factor."""
        kw.setdefault('phase_reset_spread', self.robot.parameters['phase_reset_spread'])
        r = run_walk(self.network, self.robot, controller or self.controller, mode, omega,
                     amplitude, duration or self.duration, max_phase_step=MAX_STEP, **kw)
        self.rtf.append(r.real_time_factor)
        return r

    def hung(self):
        """Return the hung rows: tracking RMS per joint, A_h 50, omega 1 ... 4."""
        print('hung, A_h 50 deg: tracking RMS [deg] per joint (target <= 2)')
        rows = []
        for omega in (1.0, 2.0, 3.0, 4.0):
            r = self.walk('hung', omega, 50.0, 8.0, record=False)
            rms = {k: round(v, 3) for k, v in r.tracking_rms_deg.items()}
            rows.append({'omega': omega, 'tracking_rms_deg': rms,
                         'verdict': verdict(max(rms.values()) <= 2.0)})
            print(f'  omega {omega:g}: ' + ', '.join(f'{k} {v:.2f}' for k, v in rms.items())
                  + f'  {rows[-1]["verdict"]}', flush=True)
        return rows

    def boom(self):
        """Return the boom grid rows, without and with phase resetting, from rest."""
        print(f'boom, walking preset, from rest, {self.duration:g} s: speed / predicted, '
              'scuff, slip')
        rows = []
        for gain in (0.0, RESET):
            for omega, amplitude in GRID:
                keep = gain == RESET and (omega, amplitude) == PUSH
                r = self.walk('boom', omega, amplitude, phase_reset_gain=gain, record=keep)
                self.plotted = r if keep else self.plotted
                rows.append({'phase_reset_gain': gain, 'omega': omega,
                             'hip_amplitude_deg': amplitude, **boom_row(r, omega)})
                print(f'  reset {gain:g} omega {omega:g} A_h {amplitude:g}: '
                      f'{cell(rows[-1])}, sat {rows[-1]["max_saturation"]:.2f}, clearance '
                      f'{clearance_cell(rows[-1])}, {rows[-1]["swing_count"]} swings of '
                      f'~{rows[-1]["swings_expected"]:g}', flush=True)
        return rows

    def spans(self):
        """Return the centred part of the swing that clears 1 cm on the simulated cycles."""
        femur, tibia, bias = walker_parameters(self.robot, self.controller, load_model())[:3]
        geometry = ('walker', femur, tibia, bias)
        lag = self.robot.touchdown_lag
        print(f'clearance on the simulated cycle (omega 3): the centred part of the swing '
              f'>= 1 cm; walker legs at thigh bias {math.degrees(bias):g} deg, swing from the '
              f'touchdown lag {lag:.2f} rad')
        rows = []
        for name, network in (('walking preset', self.network), ('paper', load_network())):
            for amplitude, (paper, walker) in clear_spans(network, AMPLITUDES, geometry,
                                                          lag).items():
                rows.append({'network': name, 'hip_amplitude_deg': amplitude,
                             'paper_kinematics': paper, 'walker_legs': walker})
                print(f'  {name}, A_h {amplitude:g}: paper kinematics {100 * paper:.0f} %, '
                      f'walker legs {100 * walker:.0f} %', flush=True)
        return rows

    def ramped(self):
        """Return the A_h 50 gaits started at A_h 30 and ramped over two cycles."""
        print('boom, A_h 50 started at A_h 30 deg and ramped over two cycles')
        rows = []
        for gain in (0.0, RESET):
            for omega in (3.0, 4.0):
                r = self.walk('boom', omega, 50.0, phase_reset_gain=gain, record=False,
                              start_gait=(omega, 30.0))
                rows.append({'phase_reset_gain': gain, 'omega': omega,
                             'hip_amplitude_deg': 50.0, 'start_gait': [omega, 30.0],
                             **boom_row(r, omega)})
                print(f'  reset {gain:g} omega {omega:g}: {cell(rows[-1])}', flush=True)
        return rows

    def pushes(self, boom):
        """Return the push rows: distance over the unpushed run's (from ``boom``)."""
        print(f'pushes at mid-run, omega {PUSH[0]:g}, A_h {PUSH[1]:g}: distance / unpushed '
              '(target >= 0.9)')
        rows = []
        for gain in (0.0, RESET):
            base = next(row for row in boom if row['phase_reset_gain'] == gain
                        and (row['omega'], row['hip_amplitude_deg']) == PUSH)
            for force in (150.0, -150.0):
                keep = gain == RESET and force > 0  # the run docs/img/walker_boom.png draws
                push = [(self.duration / 2, force, 0.2)]
                r = self.walk('boom', *PUSH, pushes=push, phase_reset_gain=gain, record=keep)
                if keep:
                    self.plotted_push = (r, push)
                ratio = r.distance_m / base['distance_m'] if base['distance_m'] > 0 else 0.0
                rows.append({'phase_reset_gain': gain, 'force_n': force, 'fell': r.fell,
                             'distance_m': round(r.distance_m, 2),
                             'unpushed_m': base['distance_m'], 'ratio': round(ratio, 3),
                             'verdict': verdict(not r.fell and ratio >= 0.9)})
                print(f'  reset {gain:g} push {force:+g} N: {r.distance_m:.2f} m = '
                      f'{ratio:.2f} of {base["distance_m"]:.2f} m  {rows[-1]["verdict"]}',
                      flush=True)
        return rows

    def free(self):
        """Return the free-mode rows (stance-hip balance, phase resetting)."""
        print('free: stance-hip torso balance, phase resetting')
        rows = []
        for pitch, speed, omega, amplitude in FREE:
            c = dataclasses.replace(self.controller, torso_pitch=math.radians(pitch),
                                    balance=(1000.0, 100.0))
            r = self.walk('free', omega, amplitude, 10.0, controller=c, record=False,
                          phase_reset_gain=RESET, start_speed=speed)
            rows.append({'torso_pitch_deg': pitch, 'start_speed_mps': speed, 'omega': omega,
                         'hip_amplitude_deg': amplitude, 'fell': r.fell,
                         'fall_time_s': r.fall_time_s, 'distance_m': round(r.distance_m, 2)})
            print(f'  pitch {pitch:g} deg, start {speed:g} m/s, omega {omega:g}, A_h '
                  f'{amplitude:g}: fell at {r.fall_time_s} s, {r.distance_m:.2f} m', flush=True)
        return rows

    def real_time(self):
        """Return the real-time factor's median, range and verdict over the runs."""
        median = statistics.median(self.rtf)
        return {'median': round(median, 1), 'min': round(min(self.rtf), 1),
                'max': round(max(self.rtf), 1), 'verdict': verdict(median >= 10.0)}


def tables(out):
    """Return the RESULTS.md tables and summary rows of the walker's results."""
    grid = {'title': f'Boom, walking preset, from rest, {out["duration_s"]:g} s: speed / '
                     'predicted, swing scuff, stance slip [m/s] (targets 80 %, 5 %, 0.05)',
            'columns': ['omega [rad/s]', 'A_h [deg]', 'no phase reset', 'phase reset 0.5'],
            'rows': []}
    for omega, amplitude in GRID:
        cells = [cell(next(r for r in out['boom'] if r['phase_reset_gain'] == g
                           and (r['omega'], r['hip_amplitude_deg']) == (omega, amplitude)))
                 for g in (0.0, RESET)]
        grid['rows'].append([f'{omega:g}', f'{amplitude:g}', *cells])
    ramped = {'title': 'Boom, A_h 50 deg started at A_h 30 deg, ramped over two cycles',
              'columns': ['omega [rad/s]', 'phase reset gain', 'speed, scuff, slip'],
              'rows': [[f'{r["omega"]:g}', f'{r["phase_reset_gain"]:g}', cell(r)]
                       for r in out['boom_ramped_start']]}
    push = {'title': f'Pushes at mid-run (omega {PUSH[0]:g}, A_h {PUSH[1]:g}): distance / '
                     'unpushed (target 0.9)',
            'columns': ['push', 'phase reset gain', 'distance [m]', 'ratio', 'verdict'],
            'rows': [[f'{r["force_n"]:+g} N x 0.2 s', f'{r["phase_reset_gain"]:g}',
                      f'{r["distance_m"]:.2f} of {r["unpushed_m"]:.2f}', f'{r["ratio"]:.2f}',
                      r['verdict']] for r in out['push']]}
    hung = {'title': 'Hung, A_h 50 deg: worst tracking RMS over the joints (target 2 deg)',
            'columns': ['omega [rad/s]', 'worst RMS [deg]', 'verdict'],
            'rows': [[f'{r["omega"]:g}', f'{max(r["tracking_rms_deg"].values()):.2f}',
                      r['verdict']] for r in out['hung']]}
    clear = {'title': "Swing clearance on the boom (the runs above): the worst swing's centred "
                      'part >= 1 cm up, share of all swing time >= 1 cm up',
             'columns': ['omega [rad/s]', 'A_h [deg]', 'no phase reset', 'phase reset 0.5'],
             'rows': []}
    for omega, amplitude in GRID:
        cells = [clearance_cell(next(
            r for r in out['boom'] if r['phase_reset_gain'] == g
            and (r['omega'], r['hip_amplitude_deg']) == (omega, amplitude)))
            for g in (0.0, RESET)]
        clear['rows'].append([f'{omega:g}', f'{amplitude:g}', *cells])
    spans = {'title': 'Simulated cycle (omega 3): centred share of the swing clearing 1 cm',
             'columns': ['network', 'A_h [deg]', "paper's kinematics", "walker's legs"],
             'rows': [[r['network'], f'{r["hip_amplitude_deg"]:g}',
                       f'{100 * r["paper_kinematics"]:.0f} %',
                       f'{100 * r["walker_legs"]:.0f} %'] for r in out['clearance_spans']]}
    free = {'title': 'Free (stance-hip balance kp 1000, kd 100; phase reset 0.5), 10 s',
            'columns': ['torso pitch [deg]', 'start [m/s]', 'omega', 'A_h', 'fell at [s]',
                        'distance [m]'],
            'rows': [[f'{r["torso_pitch_deg"]:g}', f'{r["start_speed_mps"]:g}',
                      f'{r["omega"]:g}', f'{r["hip_amplitude_deg"]:g}', r['fall_time_s'],
                      f'{r["distance_m"]:.2f}'] for r in out['free']]}
    passed = {g: sum(r['verdict'] == 'PASS' for r in out['boom']
                     if r['phase_reset_gain'] == g) for g in (0.0, RESET)}
    rtf = out['real_time_factor']
    summary = [
        ['walker on the boom, 3 x 3 grid from rest: gaits passing, no reset / reset 0.5',
         f'{passed[0.0]} / {passed[RESET]} of {len(GRID)}', f'{len(GRID)} / {len(GRID)}',
         verdict(min(passed.values()) == len(GRID))],
        ['walker pushes +-150 N x 0.2 s, distance / unpushed (reset 0.5)',
         ', '.join(f'{r["ratio"]:.2f}' for r in out['push'] if r['phase_reset_gain'] == RESET),
         '>= 0.9', verdict(all(r['verdict'] == 'PASS' for r in out['push']
                               if r['phase_reset_gain'] == RESET))],
        ['walker real-time factor in process (median)', f'{rtf["median"]}', '>= 10',
         rtf['verdict']]]
    return [grid, clear, spans, ramped, push, hung, free], summary


def main():
    """Run the benchmark and print its tables."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    args = parser.parse_args()
    started = time.time()
    bench = Bench(10.0 if args.quick else 30.0)
    out = {'duration_s': bench.duration, 'controller': 'config/walker_controller.yaml',
           'network': 'config/hip_knee_walk.yaml'}
    out['hung'] = bench.hung()
    out['boom'] = bench.boom()
    out['clearance_spans'] = bench.spans()
    out['boom_ramped_start'] = bench.ramped()
    out['push'] = bench.pushes(out['boom'])
    out['free'] = bench.free()
    out['real_time_factor'] = bench.real_time()
    rtf = out['real_time_factor']
    print(f'real_time_factor in process: median {rtf["median"]}, {rtf["min"]} ... '
          f'{rtf["max"]}  {rtf["verdict"]}')
    scratch = BENCH / 'scratch'
    target = (scratch if args.quick else BENCH) / 'walker_results.json'
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(out, indent=1) + '\n')
    tabs, summary = tables(out)
    benchlib.update_results('walker', {
        'title': 'The MuJoCo walker driven by the references (bench_walker.py)',
        'summary': summary, 'tables': tabs,
        'notes': ['Full figures per run (saturation per joint, boom torque, real-time '
                  'factor): bench/walker_results.json.']}, args, started)
    figures(bench, out, scratch if args.quick else IMG)
    return 0


def figures(bench, out, img):
    """Draw the pose strip of the plotted run and the speed bars into ``img``."""
    img.mkdir(parents=True, exist_ok=True)
    from cpg_gait.walker.plot import plot_walk
    run, push = bench.plotted_push
    plot_walk(run, bench.robot, img / 'walker_boom.png', pushes=push,
              title=f'boom, walking preset, phase reset {RESET:g}, ω = {PUSH[0]:g} rad/s, '
                    f'A_h = {PUSH[1]:g}°, push {push[0][1]:+g} N at {push[0][0]:g} s')
    speed_figure(out['boom'], img / 'walker_speed.png')
    print(f'wrote {img / "walker_boom.png"}, {img / "walker_speed.png"}')


def speed_figure(rows, path):
    """Write bars of speed / predicted per gait, without and with phase resetting."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    fig, ax = plt.subplots(figsize=(10.5, 3.6), dpi=110)
    gaits = sorted({(r['omega'], r['hip_amplitude_deg']) for r in rows})
    for k, gain in enumerate((0.0, RESET)):
        values = [next(r['speed_ratio'] for r in rows if r['phase_reset_gain'] == gain
                       and (r['omega'], r['hip_amplitude_deg']) == g) for g in gaits]
        ax.bar([i + 0.4 * k for i in range(len(gaits))], values, width=0.4,
               label=f'phase reset gain {gain:g}')
    ax.axhline(0.8, color='k', ls='--', lw=1, label='pass mark 0.8')
    ax.set_xticks([i + 0.2 for i in range(len(gaits))],
                  [f'ω {w:g}\nA {a:g}°' for w, a in gaits])
    ax.set(ylabel='speed / predicted', title='walker on the boom: walking preset, from rest')
    ax.legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(True, axis='y', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == '__main__':
    sys.exit(main())
