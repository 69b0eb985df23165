"""
The free walker when the node's ticks come irregularly, as over real DDS on a simulated clock.

Run: ``nice -n 10 .venv/bin/python bench/bench_tick_jitter.py [--quick] [--seeds N]``. The
robot map ``walker``'s free walk from standing (bench_free.py's ``Free``), 60 s (--quick: 30 s
and 4 seeds), over the in-process DDS link (``--link dds``: ticks every 10 ms on time) and over
``dds~S``: each tick a random whole number of ms late, drawn from how late cpg_node's ticks
came over real DDS (``DDS_TICK_LATENESS`` in ``cpg_gait/walker/body.py``; bench_free_dds.py
measures them again in every run), S the seed; the commands carry their ticks' times and the
client takes the interval between two, as walker_sim does. Two variants, each in its own
process:

- ``laws at every step`` (what ships): the feedback's rate laws, the touchdown gate and the
  entrainment, taken at every step of the generator (``GaitSkill.advance_to``);
- ``laws once per tick``: the same laws taken once per tick and held over it (the code before:
  patched into this variant's process only).

The cost of the laws at every step is timed too: the mean time of a ``GaitSkill.advance_to``
call (ticks and touchdowns) in the walk over ``dds``. Prints the table, writes the
``tick_jitter`` entry of results.json / RESULTS.md.
"""

import argparse
import multiprocessing
from pathlib import Path
import sys
import time

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))

from bench_free import Free  # noqa: E402
import benchlib  # noqa: E402

VARIANTS = ('laws at every step', 'laws once per tick')


def _laws_once_per_tick():
    """Take the rate laws once per advance, held over it (this process only)."""
    from cpg_gait.robot.skill import GaitSkill

    def advance_to(self, t):
        gen = self.gen
        if self.feedback is not None and t > gen.t:
            if self.walking and not self.in_transition:
                self.feedback.update(gen.t, gen, t - gen.t)
            else:
                self.feedback.idle(gen)
        return gen.advance_to(t)
    GaitSkill.advance_to = advance_to


def _timed_advance():
    """Time every GaitSkill.advance_to of this process; return the [total s, calls] it adds to."""
    from cpg_gait.robot.skill import GaitSkill
    spent = [0.0, 0]
    advance = GaitSkill.advance_to

    def advance_to(self, t):
        start = time.perf_counter()
        try:
            return advance(self, t)
        finally:
            spent[0] += time.perf_counter() - start
            spent[1] += 1
    GaitSkill.advance_to = advance_to
    return spent


def walk(spec):
    """Walk one (variant, link text, duration); return its row."""
    from cpg_gait.walker.body import parse_link
    variant, link, duration = spec
    if variant == 'laws once per tick':
        _laws_once_per_tick()
    spent = _timed_advance()
    result = Free().walk(duration, link=parse_link(link))
    return {'variant': variant, 'link': link, 'fell': result.fell,
            'fall_time_s': result.fall_time_s, 'distance_m': round(result.distance_m, 2),
            'advance_us': round(1e6 * spent[0] / max(spent[1], 1), 1),
            'advances_per_s': round(spent[1] / duration, 1)}


def _jittered_cell(rows):
    falls = sorted(r['fall_time_s'] for r in rows if r['fell'])
    distances = [r['distance_m'] for r in rows if not r['fell']]
    cell = f'{len(rows) - len(falls)} of {len(rows)} without a fall'
    if distances:
        cell += f' ({min(distances):.2f}-{max(distances):.2f} m)'
    if falls:
        cell += '; fell at ' + ', '.join(f'{t:.1f}' for t in falls) + ' s'
    return cell


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    parser.add_argument('--seeds', type=int, default=16, help='jittered walks per variant')
    args = parser.parse_args(argv)
    started = time.time()
    seeds = 4 if args.quick else args.seeds
    duration = 30.0 if args.quick else 60.0
    specs = [(v, link, duration) for v in VARIANTS
             for link in ['dds'] + [f'dds~{s}' for s in range(1, seeds + 1)]]
    # one process per walk: a variant patches the process it runs in
    with multiprocessing.get_context('spawn').Pool(2, maxtasksperchild=1) as pool:
        rows = pool.map(walk, specs, chunksize=1)   # a chunk would share a process

    def mine(variant, jittered):
        return [r for r in rows if r['variant'] == variant and ('~' in r['link']) == jittered]

    table = {'title': f"Free from standing, {duration:g} s, the node's ticks on time (dds) and "
                      f'late as over real DDS (dds~S, {seeds} seeds)',
             'columns': ['variant', 'dds (ticks on time)', 'dds~S (ticks late as over DDS)',
                         'GaitSkill.advance_to over dds: µs per call (calls per s)'],
             'rows': []}
    for v in VARIANTS:
        (even,) = mine(v, False)
        table['rows'].append([v, f'{even["distance_m"]:.2f} m' + (
            f' (fell at {even["fall_time_s"]:.1f} s)' if even['fell'] else ''),
            _jittered_cell(mine(v, True)),
            f'{even["advance_us"]:.1f} ({even["advances_per_s"]:.0f})'])
    benchlib.print_table(table)
    shipped = mine(VARIANTS[0], True)
    kept = sum(not r['fell'] for r in shipped)
    benchlib.update_results('tick_jitter', {
        'title': "The free walker with the node's ticks late as over real DDS "
                 '(bench_tick_jitter.py)',
        'summary': [[f'free walker, {duration:g} s, ticks late as over DDS: walks without a '
                     'fall (laws at every step)', f'{kept} of {len(shipped)}', 'all',
                     benchlib.verdict(kept == len(shipped))]],
        'tables': [table],
        'walks': rows,
        'notes': ['"laws once per tick" is the code before the rate laws were taken at '
                  "every step of the generator, patched into its walks' processes only.",
                  'advance_to is timed with time.perf_counter around each call, in a walk '
                  'that runs its MuJoCo body in the same process (nice 10 beside the other '
                  'walk).']},
        args, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
