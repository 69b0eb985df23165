"""
How fast the free walker's commands move: the velocity contract between two commands.

Run: ``nice -n 10 .venv/bin/python bench/bench_command_rates.py [--quick]``. The robot map
``walker``'s free walk from standing (bench_free.py's ``Free``: ``~/walk`` after 0.5 s, 20 s;
--quick 8 s), in process at 1 kHz (``ideal``) and over the in-process DDS link (``dds``:
commands at 100 Hz). Every command the body receives is recorded, and each joint's fastest
|Δq|/Δt between two of them is set against the map's velocity limit; a command beyond a
limit is one in which any joint moved faster than its limit from the command before. Three
variants of the same walk:

- ``shipped``: the engagement (the feedback's shifts fade in over ``ENGAGE_S`` when the walk's
  laws begin) and the slew guard (each command within its velocity limit of the last one);
- ``no guard``: the engagement alone (``GaitSkill.joint_commands`` replaced by
  ``joint_references`` in this process);
- ``neither``: no guard and an engagement of 1e-9 s (the shifts switch in one tick).

Prints the table, writes the ``command_rates`` entry of results.json / RESULTS.md.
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
from cpg_gait.walker.body import DDS  # noqa: E402
import numpy as np  # noqa: E402

LINKS = (('ideal', None), ('dds', DDS))
VARIANTS = ('shipped', 'no guard', 'neither')
#: Joints in the table, as the figures group them.
GROUPS = (('hips', ('right_hip', 'left_hip')), ('knees', ('right_knee', 'left_knee')),
          ('ankles', ('right_ankle', 'left_ankle')))


def walk(spec):
    """Walk one (variant, link name, duration); return its row of fastest rates."""
    variant, link, duration = spec
    import cpg_gait.robot.feedback as feedback
    import cpg_gait.walker.body as body
    from cpg_gait.robot.skill import GaitSkill
    if variant != 'shipped':
        GaitSkill.joint_commands = GaitSkill.joint_references
    if variant == 'neither':
        feedback.ENGAGE_S = 1e-9
    sent = []
    references = body._references

    def recorded(skill, robot):
        out = references(skill, robot)
        sent.append((skill.gen.t, list(out[0])))
        return out

    body._references = recorded
    free = Free()
    result = free.walk(duration, link=dict(LINKS)[link])
    t = np.array([s[0] for s in sent])
    q = np.array([s[1] for s in sent])
    later = np.diff(t) > 0.0   # a command again at the same time (none on these links)
    rate = np.abs(np.diff(q, axis=0))[later] / np.diff(t)[later][:, None]
    limit = np.asarray(free.robot.velocity_limit)
    names = list(free.robot.joint_names)
    fastest = dict(zip(names, rate.max(axis=0).round(2).tolist()))
    over = int((rate > limit * (1.0 + 1e-9)).any(axis=1).sum())   # commands, any joint
    return {'variant': variant, 'link': link, 'fell': result.fell,
            'distance_m': round(result.distance_m, 2), 'fastest_rad_s': fastest,
            'commands_over_limit': over, 'commands': len(sent),
            'limit_rad_s': float(limit.max())}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    benchlib.add_common_options(parser)
    args = parser.parse_args(argv)
    started = time.time()
    duration = 8.0 if args.quick else 20.0
    specs = [(v, link, duration) for v in VARIANTS for link, _ in LINKS]
    # one process per walk: the variants patch the process they run in
    with multiprocessing.get_context('spawn').Pool(2, maxtasksperchild=1) as pool:
        rows = pool.map(walk, specs)
    table = {'title': f"Fastest |Δq|/Δt [rad/s] between the free walker's commands, "
                      f'{duration:g} s from standing (limit {rows[0]["limit_rad_s"]:.3g})',
             'columns': ['variant', 'link', *(g for g, _ in GROUPS),
                         'commands beyond a limit', 'distance'],
             'rows': [[r['variant'], r['link'],
                       *(f'{max(r["fastest_rad_s"][n] for n in joints):.2f}'
                         for _, joints in GROUPS),
                       f'{r["commands_over_limit"]} of {r["commands"] - 1}',
                       f'{r["distance_m"]:.2f} m' + (' (fell)' if r['fell'] else '')]
                      for r in rows]}
    benchlib.print_table(table)
    shipped = [r for r in rows if r['variant'] == 'shipped']
    worst = max(max(r['fastest_rad_s'].values()) for r in shipped)
    benchlib.update_results('command_rates', {
        'title': 'The velocity contract between commands (bench_command_rates.py)',
        'summary': [['free walker, fastest joint command between two commands, both links',
                     f'{worst:.2f} rad/s', f'<= {rows[0]["limit_rad_s"]:.3g} (the map\'s limit)',
                     benchlib.verdict(all(r['commands_over_limit'] == 0 for r in shipped))]],
        'tables': [table],
        'walks': rows,
        'notes': ['"no guard" and "neither" patch the walk\'s process only: the code that '
                  'ships is "shipped".']}, args, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
