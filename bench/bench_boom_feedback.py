"""
The boom walker with the sensory feedback on, pushed up to 200 N.

Run: ``nice -n 10 .venv/bin/python bench/bench_boom_feedback.py [--quick]``. The walker on its
boom (``walker_boom`` map, the walking preset, ``config/walker_controller.yaml``) at ω 3, A_h
40° from rest, 30 s (--quick 10 s), a push of the torso × 0.2 s at mid-run; distance against
the same settings' unpushed run (target: ≥ 90 % at every force up to 200 N). Settings:

- open loop (no phase resetting, no feedback);
- the touchdown phase reset (gain 0.5, at most 0.1 rad a touchdown), spread as the map's
  ``phase_reset_spread`` says (0.25) and over the whole half cycle (1);
- the reset with entrainment to the measured hips (``feedback_entrainment`` K_e 0.5, 1, 1.25
  and 2 rad/s, ``joint_states``) at both spreads: the feedback that applies on a boom (the boom
  holds the pitch, so the gravity and placement terms have nothing to do);
- the best of these (most forces kept) again at ±200 N, pushed at five onsets across half a
  hip cycle (the mid-run one among them).

Prints the table, writes ``bench/boom_feedback_results.json`` and merges the
``boom_feedback`` entry into results.json / RESULTS.md.
"""

import argparse
import json
from pathlib import Path
import sys
import time

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))

import benchlib  # noqa: E402
from cpg_gait.core.network import config_dir, load_network  # noqa: E402
from cpg_gait.robot.feedback import FeedbackGains  # noqa: E402
from cpg_gait.robot.robot_map import load_robot_map  # noqa: E402
from cpg_gait.walker.body import load_controller, run_walk  # noqa: E402

GAIT = (3.0, 40.0)
FORCES = (100.0, -100.0, 150.0, -150.0, 200.0, -200.0)
#: (name, phase reset gain, entrainment K_e [rad/s], phase_reset_spread; None: the map's)
SETTINGS = (('open loop', 0.0, 0.0, None),
            ("phase reset 0.5, spread 0.25 (the map's)", 0.5, 0.0, None),
            ('phase reset 0.5, spread 1', 0.5, 0.0, 1.0),
            ('reset 0.5 + entrainment 0.5, spread 1', 0.5, 0.5, 1.0),
            ('reset 0.5 + entrainment 1, spread 1', 0.5, 1.0, 1.0),
            ('reset 0.5 + entrainment 1.25, spread 1', 0.5, 1.25, 1.0),
            ('reset 0.5 + entrainment 2, spread 1', 0.5, 2.0, 1.0),
            ('reset 0.5 + entrainment 1, spread 0.25', 0.5, 1.0, None),
            ('reset 0.5 + entrainment 2, spread 0.25', 0.5, 2.0, None))
MAX_STEP = 0.1
#: Onsets [s] of the best setting's ±200 N pushes, the mid-run one among them: the walk is
#: chaotic in the push's phase (ω 3: a half hip cycle is 1.05 s), so one onset decides little.
ONSETS = (14.25, 14.5, 14.75, 15.0, 15.25)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    args = parser.parse_args(argv)
    started = time.time()
    duration = 10.0 if args.quick else 30.0
    network = load_network(config_dir() / 'hip_knee_walk.yaml')
    robot = load_robot_map('walker_boom')
    controller = load_controller()

    def walk(gain, entrainment, spread, pushes=()):
        """Walk the boom with these settings (spread None: the map's)."""
        spread = map_spread if spread is None else spread
        feedback = FeedbackGains(entrainment=entrainment) if entrainment else None
        return run_walk(network, robot, controller, 'boom', *GAIT, duration, pushes=pushes,
                        phase_reset_gain=gain, max_phase_step=MAX_STEP, feedback=feedback,
                        phase_reset_spread=spread, record=False)

    rows, map_spread = [], robot.parameters['phase_reset_spread']
    for name, gain, entrainment, spread in SETTINGS:
        base = walk(gain, entrainment, spread)
        print(f'{name}: unpushed {base.distance_m:.2f} m' + (' FELL' if base.fell else ''),
              flush=True)
        for force in FORCES:
            r = walk(gain, entrainment, spread, [(duration / 2, force, 0.2)])
            ratio = r.distance_m / base.distance_m if base.distance_m > 0 else 0.0
            rows.append({'setting': name, 'phase_reset_gain': gain, 'entrainment': entrainment,
                         'phase_reset_spread': map_spread if spread is None else spread,
                         'force_n': force, 'fell': r.fell,
                         'distance_m': round(r.distance_m, 2),
                         'unpushed_m': round(base.distance_m, 2), 'ratio': round(ratio, 3),
                         'verdict': benchlib.verdict(not r.fell and ratio >= 0.9)})
            print(f'  {force:+g} N: {r.distance_m:.2f} m = {ratio:.2f}  {rows[-1]["verdict"]}',
                  flush=True)
    out = {'duration_s': duration, 'gait': list(GAIT), 'push_s': 0.2, 'rows': rows}
    target = (BENCH / 'scratch' if args.quick else BENCH) / 'boom_feedback_results.json'
    table = {'title': f'Boom, ω {GAIT[0]:g}, A_h {GAIT[1]:g}°, {duration:g} s, a push × 0.2 s '
                      'at mid-run: distance / unpushed (target 0.9)',
             'columns': ['setting'] + [f'{f:+g} N' for f in FORCES],
             'rows': [[name] + [f'{r["ratio"]:.2f}' + (' (fell)' if r['fell'] else '')
                                for r in rows if r['setting'] == name]
                      for name, _, _, _ in SETTINGS]}
    passed = {name: sum(r['verdict'] == 'PASS' for r in rows if r['setting'] == name)
              for name, _, entrainment, _ in SETTINGS if entrainment}
    best = max(passed, key=passed.get)
    # the best setting's ±200 N across half a hip cycle of onsets
    first = next(r for r in rows if r['setting'] == best)
    gain, entrainment, spread, unpushed = (first[k] for k in (
        'phase_reset_gain', 'entrainment', 'phase_reset_spread', 'unpushed_m'))
    onsets, times = [], ONSETS if not args.quick else (duration / 2,)
    for force in (200.0, -200.0):
        for onset in times:
            r = walk(gain, entrainment, spread, [(onset, force, 0.2)])
            onsets.append({'force_n': force, 'onset_s': onset,
                           'fell': r.fell, 'ratio': round(r.distance_m / unpushed, 3)})
            print(f'  {best}, {force:+g} N at {onsets[-1]["onset_s"]:g} s: '
                  f'{onsets[-1]["ratio"]:.2f}', flush=True)
    out['onsets'] = {'setting': best, 'rows': onsets}
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(out, indent=1) + '\n')
    kept = sum(o['ratio'] >= 0.9 and not o['fell'] for o in onsets)
    onset_table = {
        'title': f'The best setting ({best}) at ±200 N, pushed at {len(times)} onsets across '
                 'half a hip cycle: distance / unpushed',
        'columns': ['force'] + [f'{o:g} s' for o in times],
        'rows': [[f'{f:+g} N'] + [f'{o["ratio"]:.2f}' + (' (fell)' if o['fell'] else '')
                                  for o in onsets if o['force_n'] == f] for f in (200.0, -200.0)]}
    benchlib.update_results('boom_feedback', {
        'title': 'The boom walker pushed, with the feedback on (bench_boom_feedback.py)',
        'summary': [['boom pushes up to ±200 N with reset + entrainment, the best setting: '
                     'pushes leaving >= 0.9 of the distance',
                     f'{passed[best]} of {len(FORCES)} ({best})', f'{len(FORCES)} of '
                     f'{len(FORCES)}', benchlib.verdict(passed[best] == len(FORCES))],
                    ['the same setting at ±200 N over half a hip cycle of onsets: pushes '
                     'leaving >= 0.9 of the distance', f'{kept} of {len(onsets)}',
                     f'{len(onsets)} of {len(onsets)}', benchlib.verdict(kept == len(onsets))]],
        'tables': [table, onset_table],
        'notes': ['Full figures: bench/boom_feedback_results.json.']}, args, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
