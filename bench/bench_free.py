"""
The free walker in process, with the shipped defaults, against SIMBICON on the same body.

Run: ``nice -n 10 .venv/bin/python bench/bench_free.py [--quick]``. Every run starts at rest
in the standing posture and walks after 0.5 s (``~/walk``'s blend), through
:func:`cpg_gait.walker.body.run_walk_with_map`: the robot map ``walker``'s network, gait and
feedback gains, ``walker_controller_free.yaml``. Measured:

- the walk with the map's own gait (60 s; --quick 20 s): distance, fall, speed over the
  second half; in one process at 1 kHz (``--link ideal``) and over the in-process DDS link
  (``--link dds``: the node's 100 Hz, the simulation's 200 Hz states, 1 ms latency; the real
  DDS loop is bench_free_dds.py's);
- commanded speeds (``cpg_sim walk --speed``, as cmd_vel: the map keeps its gait and foot
  placement holds the speed, ``placement_speed_max`` and ``feedback_speed_integral``), as
  long, on both links: the second half's speed against the command (target within 10 %);
- pushes of ±100 and ±150 N × 0.2 s on the torso at four onsets across one step, 10 s in;
- the moonshot: ±150 N × 0.2 s every 40 s (alternating sign, the onset moving through the
  step) until 100 m or a fall;
- SIMBICON (bench/simbicon.py) on the same body, the same trials.

Prints the tables, writes ``bench/free_results.json`` and merges the ``free`` entry into
results.json / RESULTS.md.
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
from cpg_gait.core.network import load_network  # noqa: E402
from cpg_gait.robot.robot_map import load_robot_map  # noqa: E402
from cpg_gait.walker.body import DDS, load_controller, run_walk_with_map  # noqa: E402
import simbicon  # noqa: E402

STAND_FIRST = 0.5
SPEEDS = (0.25, 0.3, 0.35, 0.4)
PUSH_FORCES = (100.0, -100.0, 150.0, -150.0)
PUSH_AT, PUSH_EVERY = 10.0, 40.0
#: Simulated time [s] the moonshot may take to its 100 m.
MOONSHOT_S = 400.0


class Free:
    """The free walker of the package's files."""

    def __init__(self):
        self.robot = load_robot_map('walker')
        self.network = load_network(self.robot.parameters['network_file'])
        self.controller = load_controller(mode='free')

    def walk(self, duration, pushes=(), speed=None, record=False, link=None,
             stand_first=STAND_FIRST):
        return run_walk_with_map(self.network, self.robot, self.controller, 'free', duration,
                                 pushes=pushes, speed=speed, record=record,
                                 stand_first=stand_first, link=link)


def _row(result):
    return {'distance_m': round(result.distance_m, 2), 'fell': result.fell,
            'fall_time_s': result.fall_time_s, 'speed_mps': round(result.speed_mps, 3)}


def pushes_survived(walk, force, step_s, onsets=4):
    """Return how many of ``onsets`` pushes across one step ``walk`` survives."""
    survived = 0
    for k in range(onsets):
        result = walk(PUSH_AT + 6.0, [(PUSH_AT + step_s * k / onsets, force, 0.2)])
        survived += not result[1]
    return survived


def moonshot(walk, limit_s):
    """Push ±150 N every 40 s (the onset moving by 0.13 s each time) to 100 m; return a row."""
    pushes = [(PUSH_AT + PUSH_EVERY * k + 0.13 * k, 150.0 * (-1) ** k, 0.2)
              for k in range(int(limit_s // PUSH_EVERY) + 1)]
    distance, fell, when = walk(limit_s, pushes)
    return {'distance_m': None if fell else round(distance, 1), 'fell': fell,
            'fall_time_s': when,
            'pushes_before_the_end': sum(a < (when or limit_s) for a, _, _ in pushes)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    args = parser.parse_args(argv)
    started = time.time()
    # the speed hold integrates over many steps: a minute of walking
    duration = 20.0 if args.quick else 60.0
    free = Free()

    def cpg(length, pushes=()):
        r = free.walk(length, pushes)
        return r.distance_m, r.fell, r.fall_time_s

    out = {'duration_s': duration, 'stand_first_s': STAND_FIRST}
    out['walk'] = _row(free.walk(duration))
    out['walk_dds_link'] = _row(free.walk(duration, link=DDS))
    out['speeds'] = [{'command_mps': v, 'link': name,
                      **_row(free.walk(duration, speed=v, link=link))}
                     for name, link in (('ideal', None), ('dds', DDS)) for v in SPEEDS]
    for row in out['speeds']:
        row['error'] = round(abs(row['speed_mps'] - row['command_mps']) / row['command_mps'], 3)
    distance, fell, when = simbicon.walk(duration)
    out['simbicon'] = {'distance_m': round(distance, 2), 'fell': fell, 'fall_time_s': when}
    if not args.quick:
        out['pushes'] = [{'force_n': f, 'cpg': pushes_survived(cpg, f, 0.5),
                          'simbicon': pushes_survived(simbicon.walk, f, 0.4)}
                         for f in PUSH_FORCES]
        out['moonshot'] = {'cpg': moonshot(cpg, MOONSHOT_S)}
    for key, value in out.items():
        print(f'{key}: {value}')
    target = (BENCH / 'scratch' if args.quick else BENCH) / 'free_results.json'
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(out, indent=1) + '\n')
    benchlib.update_results('free', {
        'title': 'The free walker in process, shipped defaults, against SIMBICON '
                 '(bench_free.py)',
        'summary': summary(out), 'tables': tables(out),
        'notes': ['Full figures: bench/free_results.json; the search: bench/tune_free.md.']},
        args, started)
    return 0


def summary(out):
    walk, speeds = out['walk'], out['speeds']
    return [
        ['free walker from standing, shipped defaults: distance without a fall',
         f'{walk["distance_m"]:.1f} m in {out["duration_s"]:g} s'
         + (f' (fell at {walk["fall_time_s"]} s)' if walk['fell'] else ''), '>= 10 m',
         benchlib.verdict(not walk['fell'] and walk['distance_m'] >= 10.0)],
        ['the same over the in-process DDS link (cpg_sim walk --link dds)',
         f'{out["walk_dds_link"]["distance_m"]:.1f} m in {out["duration_s"]:g} s'
         + (f' (fell at {out["walk_dds_link"]["fall_time_s"]} s)'
            if out['walk_dds_link']['fell'] else ''), '>= 10 m',
         benchlib.verdict(not out['walk_dds_link']['fell']
                          and out['walk_dds_link']['distance_m'] >= 10.0)],
        ['free walker at commanded speeds: error of the second half',
         ', '.join(f'{r["command_mps"]:g} m/s ({r["link"]}): {100 * r["error"]:.0f} %'
                   + (f' (fell at {r["fall_time_s"]:.1f} s)' if r['fell'] else '')
                   for r in speeds),
         '<= 10 %', benchlib.verdict(all(r['error'] <= 0.1 and not r['fell']
                                         for r in speeds))]]


def tables(out):
    rows = [[name, f'{out[key]["distance_m"]:.2f}', out[key]['fall_time_s'] or '-',
             f'{out[key]["speed_mps"]:.3f}']
            for name, key in (("CPG, the map's gait", 'walk'),
                              ('CPG, over the DDS link', 'walk_dds_link')) if key in out]
    rows += [[f'CPG, --speed {r["command_mps"]:g} --link {r["link"]}', f'{r["distance_m"]:.2f}',
              r['fall_time_s'] or '-', f'{r["speed_mps"]:.3f}'] for r in out['speeds']]
    rows.append(['SIMBICON', f'{out["simbicon"]["distance_m"]:.2f}',
                 out['simbicon']['fall_time_s'] or '-', ''])
    tabs = [{'title': f'Free from standing, {out["duration_s"]:g} s',
             'columns': ['controller', 'distance [m]', 'fell at [s]', '2nd half [m/s]'],
             'rows': rows}]
    if 'pushes' in out:
        tabs.append({'title': 'Pushes on the torso x 0.2 s at 10 s, four onsets across a step: '
                              'survived of 4',
                     'columns': ['force', 'CPG', 'SIMBICON'],
                     'rows': [[f'{r["force_n"]:+g} N', f'{r["cpg"]}/4', f'{r["simbicon"]}/4']
                              for r in out['pushes']]})
        m = out['moonshot']['cpg']
        tabs.append({'title': 'Moonshot: ±150 N x 0.2 s every 40 s, to 100 m',
                     'columns': ['controller', 'distance [m]', 'fell at [s]', 'pushes'],
                     'rows': [['CPG', f'{m["distance_m"]}', m['fall_time_s'] or '-',
                               m['pushes_before_the_end']]]})
    return tabs


if __name__ == '__main__':
    sys.exit(main())
