"""
What throws the free walker when its torso is pushed: the shipped walk against four changes.

Run: ``nice -n 10 .venv/bin/python bench/bench_free_pushes.py [--quick]``. The robot map
``walker``'s free walk from standing (bench_free.py's ``Free``) at a commanded 0.3 m/s (the
speed policy, as ``cmd_vel``: the placement's v_ref), pushed on the torso × 0.2 s at 10 s and
at three more onsets across a step, ±100 and ±150 N (--quick: one onset). Each variant patches
the walk's process only (one process per walk); what ships is ``shipped``:

- ``shipped``: the package's files;
- ``speed filtered, c_v 0.35``: the placement's speed term on the forward speed low-passed
  with a 0.3 s time constant, and c_v 0.35 rad/(m/s) instead of the map's 0.07 (SIMBICON's
  c_v is 0.2; unfiltered, c_v 0.3 at 0.3 m/s fell at 15.9 s unpushed);
- ``torso x3``: the client's stance-hip torso gains 900/90 instead of SIMBICON's 300/30;
- ``hip torque x3``: the hips' actuators at 300 N·m instead of the model's 100 (beyond the
  body: a diagnosis, not a candidate);
- ``torso x3, hip torque x3``: both.

For each: the unpushed walk (60 s), the pushes survived, and the anatomy of the +150 N push
at 10 s: the torso's largest pitch within 0.3 s of the onset and its fall. Prints the tables,
writes the ``free_pushes`` entry of results.json / RESULTS.md.
"""

import argparse
from dataclasses import replace
import math
import multiprocessing
from pathlib import Path
import sys
import time

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))

from bench_free import Free, PUSH_AT  # noqa: E402
import benchlib  # noqa: E402

SPEED = 0.3
FORCES = (100.0, -100.0, 150.0, -150.0)
VARIANTS = ('shipped', 'speed filtered, c_v 0.35', 'torso x3', 'hip torque x3',
            'torso x3, hip torque x3')
#: Time constant [s] of the filtered speed, and its c_v [rad/(m/s)].
FILTER_S, FILTERED_CV = 0.3, 0.35
#: After a push's onset, the window [s] of the torso's largest pitch.
PITCH_WINDOW = 0.3


def _filter_speed():
    """Replace SensoryFeedback.odom by one that keeps the speed low-passed (this process)."""
    from cpg_gait.robot import feedback

    def odom(self, t, speed):
        v = feedback._finite(speed, 'forward speed', feedback.LIMITS['speed'])
        last = getattr(self, '_filtered', None)
        if last is not None:
            dt = min(max(t - last[0], 0.0), 0.1)
            v = last[1] + dt / max(FILTER_S, dt) * (v - last[1]) if dt > 0.0 else last[1]
        self._filtered = self._odom = (float(t), v)
    feedback.SensoryFeedback.odom = odom


def _stronger_hips(factor):
    """Scale the hips' actuator range and torque limit of every WalkerSim (this process)."""
    from cpg_gait.walker.body import WalkerSim
    made = WalkerSim.__init__

    def __init__(self, *args, **kwargs):
        made(self, *args, **kwargs)
        for j in self._hips.values():   # {side: the hip's index in the map's order}
            self.model.actuator_ctrlrange[self._act[j]] *= factor
            self.torque_limit[j] *= factor
        self._torque_floor = -self.torque_limit
    WalkerSim.__init__ = __init__


def walk(spec):
    """Walk one (variant, push or None, duration); return its row."""
    variant, push, duration = spec
    free = Free()
    if variant.startswith('speed filtered'):
        _filter_speed()
        free.robot.parameters['feedback_placement_speed'] = FILTERED_CV
    if 'torso x3' in variant:
        kp, kd = free.controller.balance
        free.controller = replace(free.controller, balance=(3.0 * kp, 3.0 * kd))
    if 'hip torque x3' in variant:
        _stronger_hips(3.0)
    result = free.walk(duration, pushes=[push] if push else (), speed=SPEED, record=True)
    row = {'variant': variant, 'push': push, 'fell': result.fell,
           'fall_time_s': result.fall_time_s, 'distance_m': round(result.distance_m, 2)}
    if push:
        t, pitch = result.record['t'], result.record['torso'][:, 2]
        window = (t >= push[0]) & (t <= push[0] + PITCH_WINDOW)
        row['largest_pitch_deg'] = round(math.degrees(float(pitch[window].max())), 1)
    return row


def _anatomy_cell(row):
    """Return the +150 N push's cell: its largest pitch and its fall, or a fall before it."""
    onset = row['push'][0]
    if row['fell'] and row['fall_time_s'] < onset:
        return f'fell before the push, at {row["fall_time_s"]:.2f} s'
    return (f'{row["largest_pitch_deg"]:+.0f}°, '
            + (f'fell at {row["fall_time_s"]:.2f} s' if row['fell'] else 'no fall'))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    args = parser.parse_args(argv)
    started = time.time()
    free = Free()
    step = math.pi / free.robot.parameters['omega']
    onsets = [PUSH_AT] if args.quick else [PUSH_AT + step * k / 4 for k in range(4)]
    specs = [(v, None, 60.0) for v in VARIANTS]
    specs += [(v, (onset, force, 0.2), PUSH_AT + 6.0)
              for v in VARIANTS for force in FORCES for onset in onsets]
    # one process per walk: the variants patch the process they run in
    with multiprocessing.get_context('spawn').Pool(2, maxtasksperchild=1) as pool:
        rows = pool.map(walk, specs, chunksize=1)   # a chunk would share a process
    pushed = [r for r in rows if r['push']]

    def survived(variant, force):
        mine = [r for r in pushed if r['variant'] == variant and r['push'][1] == force]
        return f'{sum(not r["fell"] for r in mine)}/{len(mine)}'

    def anatomy(variant):
        (r,) = [r for r in pushed if r['variant'] == variant and r['push'][:2] == (PUSH_AT, 150.0)]
        return r

    unpushed = {r['variant']: r for r in rows if not r['push']}
    table = {'title': f'Free from standing at {SPEED:g} m/s, pushed on the torso x 0.2 s at '
                      f'{len(onsets)} onset(s) across a step: survived',
             'columns': ['variant', 'unpushed, 60 s', *(f'{f:+g} N' for f in FORCES),
                         f'+150 N at {PUSH_AT:g} s: largest pitch within {PITCH_WINDOW:g} s'],
             'rows': [[v, f'{unpushed[v]["distance_m"]:.2f} m'
                       + (f' (fell at {unpushed[v]["fall_time_s"]:.1f} s)'
                          if unpushed[v]['fell'] else ''),
                       *(survived(v, f) for f in FORCES),
                       _anatomy_cell(anatomy(v))]
                      for v in VARIANTS]}
    benchlib.print_table(table)
    shipped = [r for r in pushed if r['variant'] == 'shipped']
    benchlib.update_results('free_pushes', {
        'title': 'What throws the free walker when pushed (bench_free_pushes.py)',
        'summary': [['free walker at 0.3 m/s, pushes ±100/±150 N survived (shipped)',
                     f'{sum(not r["fell"] for r in shipped)} of {len(shipped)}', 'all',
                     benchlib.verdict(all(not r['fell'] for r in shipped))]],
        'tables': [table],
        'walks': rows,
        'notes': ["The variants patch the walk's process only: the code that ships is "
                  '"shipped". "hip torque x3" goes beyond the model\'s actuators: a diagnosis.',
                  "The torso's pitch at rest in the walk: about +9° (the client's target)."]},
        args, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
