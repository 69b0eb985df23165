"""
``cpg_sim tune``: the search of the free walker's settings (:mod:`cpg_gait.walker.tune`).

Runs an Optuna study of free walks from standing, ``--workers`` local processes side by side
with a progress bar, in ``--storage`` (an SQLite file by default: stop and rerun to resume;
give several machines one URL to share the study). Prints the best trial, writes its values
to ``--output`` (YAML) and, with ``--write DIR``, the robot map, network and controller
files with them, the way the package's were made.
"""

import os

from cpg_gait.cli.arguments import number as _number
from cpg_gait.cli.arguments import UsageError

DEFAULT_STORAGE = 'sqlite:///tune_free.db'


def add_parser(sub):
    """Add ``tune`` to the ``cpg_sim`` sub-parsers ``sub``."""
    tune = sub.add_parser('tune', help="search the free walker's settings (Optuna)")
    tune.add_argument('--trials', default='300', help='finished trials the study ends at')
    tune.add_argument('--workers', default=str(os.cpu_count() or 1),
                      help='local worker processes (default: one per CPU)')
    tune.add_argument('--storage', default=DEFAULT_STORAGE,
                      help=f'Optuna storage URL (default {DEFAULT_STORAGE}); one URL shared '
                           'by several machines runs one study')
    tune.add_argument('--study', default='walker_free', help='study name in the storage')
    tune.add_argument('--duration', default='12', help='simulated seconds of a trial')
    tune.add_argument('--speed', action='append', default=[], metavar='V',
                      help='walk each trial at these commanded speeds [m/s] and score the '
                           "speed held (repeat; default: the map's own gait)")
    tune.add_argument('--start', action='append', default=[], metavar='S',
                      help='seconds stood before walking, or "cycle" to start on the limit '
                           'cycle (repeat: a trial scores its worst start; default 0.5)')
    tune.add_argument('--link', action='append', default=[], metavar='L',
                      help='walk each trial over this link: dds (as cpg_node and walker_sim '
                           'over DDS), dds:MS (with MS ms of latency), dds~S (its ticks late '
                           'as over real DDS, seed S) or ideal (1 kHz in lockstep); repeat: a '
                           'trial scores its worst (default dds)')
    tune.add_argument('--push', action='append', default=[], metavar='T:FX:DUR',
                      help='walk each trial once more with this push on the torso (FX [N] '
                           'forward from T for DUR [s], as cpg_sim walk --push); repeat: '
                           "each is a walk of its own, their mean score adds to the rest's")
    tune.add_argument('--seed', default='0', help="the first worker's sampler seed")
    tune.add_argument('--sampler', default='tpe', help='tpe (explore the whole space) or '
                      "cmaes (refine around the study's best trial)")
    tune.add_argument('--output', default='tune_free_best.yaml',
                      help="the best trial's values (YAML)")
    tune.add_argument('--write', default=None, metavar='DIR',
                      help='write the robot map, network and controller files of the best '
                           'trial into DIR')
    tune.add_argument('--no-progress', action='store_true', help='no progress bar')
    tune.set_defaults(run=_tune)


def _tune(args):
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise UsageError("cpg_sim tune needs Optuna: pip install '.[tune]'") from None
    import yaml
    from cpg_gait.walker.tune import Budget, rounded, SAMPLERS, search, STAND_FIRST
    from cpg_gait.walker.tune import write_settings
    trials = int(_number(args.trials, 'trials', 1.0, 1e6))
    workers = int(_number(args.workers, 'workers', 1.0, 512.0))
    duration = _number(args.duration, 'duration [s]', 0.0, 600.0, low_open=True)
    speeds = tuple(_number(v, 'speed [m/s]', 0.0, 3.0, low_open=True) for v in args.speed)
    seed = int(_number(args.seed, 'seed', 0.0, 2 ** 31))
    starts = tuple(None if text == 'cycle' else _number(text, 'start [s]', 0.0, 60.0)
                   for text in args.start) or (STAND_FIRST,)
    from cpg_gait.core.network import ConfigError
    from cpg_gait.walker.body import parse_link
    links = tuple(args.link) or ('dds',)
    for text in links:
        try:
            parse_link(text)
        except ConfigError as err:
            raise UsageError(f'--link: {err}') from None
    if args.sampler not in SAMPLERS:
        raise UsageError(f'--sampler must be one of {", ".join(SAMPLERS)}, got {args.sampler!r}')
    from cpg_gait.cli.walk import parse_push
    pushes = tuple(parse_push(text) for text in args.push)
    budget = Budget(duration, speeds, starts, links, pushes)
    study = search(args.storage, args.study, trials, budget, workers,
                   progress=not args.no_progress, seed=seed, sampler=args.sampler)
    best = study.best_trial
    values = rounded(best.params)
    try:
        with open(args.output, 'w', encoding='utf-8') as out:
            yaml.safe_dump({'study': args.study, 'storage': args.storage,
                            'trial': best.number, 'score': round(best.value, 3),
                            'duration_s': duration, 'speeds_mps': list(speeds),
                            'starts_s': list(starts), 'links': list(links),
                            'pushes': [list(p) for p in pushes],
                            'values': values}, out, sort_keys=False)
    except OSError as err:
        raise UsageError(f'cannot write --output {args.output!r}: {err.strerror}') from None
    print(f'best trial {best.number}: score {best.value:.3f} of {len(study.trials)} trials; '
          f'values in {args.output}')
    if args.write:
        for path in write_settings(values, args.write).values():
            print(f'wrote {path}')
    return 0
