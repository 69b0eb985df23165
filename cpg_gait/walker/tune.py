"""
The search of the free walker's settings (``cpg_sim tune``): Optuna over the shipped files.

A trial takes the package's free-walking files as they are (the robot map ``walker`` with its
``feedback`` and ``gait`` blocks, the network it names and ``walker_controller_free.yaml``),
overrides the values in :data:`SPACE` and walks the MuJoCo walker free from standing through
:func:`~cpg_gait.walker.body.run_walk`, the node's code path, over the in-process DDS link by
default (cpg_node's and walker_sim's rates, messages late: :data:`~cpg_gait.walker.body.DDS`),
so that what is found walks over DDS too. Its score (:func:`score`) rewards distance walked
before a fall and the time stood, and, with ``speeds``, the speed held at each commanded
speed; ``pushes`` add pushed walks.

The study lives in an Optuna storage (an SQLite file by default), so that a search can be
stopped, resumed and shared by several machines (``--storage URL``); locally ``workers``
processes run trials side by side. :func:`write_settings` writes a trial's values back into
the files' copies under a directory, the way the shipped ones were made.
"""

from dataclasses import dataclass
import multiprocessing
import os
from pathlib import Path
import time

from cpg_gait.core.network import config_dir, ConfigError, network_from_dict, parse_yaml
from cpg_gait.core.network import read_bounded
import yaml

#: name: (low, high, where, key). ``where`` is the file the value belongs to and ``key`` its
#: place there: ``parameters`` is the robot map's block of cpg_node parameters (node units:
#: rad, rad/s, m), ``map`` and ``network`` the map's and the network's own values (degrees),
#: ``controller`` the free walker's controller file (degrees): its torso target and stance
#: ankle only; its gains are SIMBICON's, the baseline's (bench/simbicon.py), not searched.
SPACE = {
    'omega': (3.5, 9.0, 'parameters', 'omega'),
    'hip_amplitude': (0.35, 0.8, 'parameters', 'hip_amplitude'),
    'phase_reset_gain': (0.0, 1.0, 'parameters', 'phase_reset_gain'),
    'max_phase_reset': (0.1, 1.5, 'parameters', 'max_phase_reset'),
    'feedback_entrainment': (0.0, 3.0, 'parameters', 'feedback_entrainment'),
    'feedback_hold': (0.05, 1.0, 'parameters', 'feedback_hold'),
    'feedback_earliest_touchdown': (0.3, 0.9, 'parameters', 'feedback_earliest_touchdown'),
    'feedback_placement_offset': (-1.5, 1.5, 'parameters', 'feedback_placement_offset'),
    'feedback_placement_speed': (-0.5, 0.5, 'parameters', 'feedback_placement_speed'),
    'feedback_placement_fade': (0.05, 0.8, 'parameters', 'feedback_placement_fade'),
    'feedback_liftoff_blend': (0.0, 1.0, 'parameters', 'feedback_liftoff_blend'),
    'knee_double_support': (2.0, 20.0, 'network', 'd'),
    'knee_swing': (30.0, 80.0, 'network', 'S'),
    'knee_stance': (5.0, 25.0, 'network', 's'),
    'lean_deg': (-5.0, 5.0, 'map', 'lean'),
    'toe_deg': (-15.0, 5.0, 'map', 'toe'),
    'touchdown_lag_deg': (0.0, 40.0, 'map', 'touchdown_lag'),
    'torso_pitch_deg': (3.0, 20.0, 'controller', 'torso_pitch_deg'),
    'stance_ankle_deg': (-10.0, 20.0, 'controller', 'stance_ankle_deg'),
}


#: A trial starts at rest in the standing posture and walks after this long [s].
STAND_FIRST = 0.5


@dataclass(frozen=True)
class Budget:
    """
    What one trial costs: its simulated seconds, the speeds and the starts it is walked at.

    ``starts`` are the seconds stood before walking (``~/walk`` after them; None: on the
    gait's limit cycle from rest): a trial scores its worst start, so that the gait does not
    depend on when the walk begins (over DDS it begins when the node's clock says).
    ``links`` are the links between generator and body (:func:`~cpg_gait.walker.body.
    parse_link` texts) a trial is walked over, its worst counting too: ``dds`` walks as
    ``cpg_node`` and ``walker_sim`` do over DDS. ``pushes`` are (start [s], force [N],
    duration [s]) pushes on the torso, each walked once more on its own (the first start
    and link): their mean score is added to the worst of the rest, so that each push
    survived counts (the worst alone is as flat as the hardest push).
    """

    duration: float = 12.0
    speeds: tuple = ()        # m/s; () walks the map's own gait
    starts: tuple = (STAND_FIRST,)
    links: tuple = ('dds',)
    pushes: tuple = ()


#: Fastest speed [m/s] a trial's distance is rewarded for: beyond it, only standing counts.
REWARDED_SPEED = 0.7
#: Score of a walk without a fall, on top of its time and distance.
NO_FALL = 10.0


def score(result, duration):
    """
    Return a trial's score: the seconds stood, the metres walked and a bonus for no fall.

    The distance counts up to :data:`REWARDED_SPEED` × the time stood: a gait that runs
    ahead and falls scores below a steady one. A walk backwards scores its negative
    distance, so that standing still beats falling but not walking.
    """
    stood = result.fall_time_s if result.fell else duration
    distance = min(float(result.distance_m), REWARDED_SPEED * stood)
    return float(stood) + distance + (0.0 if result.fell else NO_FALL)


def speed_score(result, duration, speed):
    """Return :func:`score` less 10 m per 10 % of error of the second half's speed."""
    error = abs(result.speed_mps - speed) / max(speed, 1e-3)
    return score(result, duration) - (100.0 * error if not result.fell else 100.0)


#: The robot map whose free walk is tuned.
ROBOT = 'walker'


def _base_files(robot=ROBOT):
    """Return the shipped free-walking files as dicts: {'map', 'network', 'controller'}."""
    from cpg_gait.robot.robot_map import robot_map_path
    path = robot_map_path(robot)
    robot = parse_yaml(read_bounded(path, 1 << 20, 'robot map'), 'robot map', path)
    network_path = (path.parent / robot['parameters']['network_file']).resolve()
    network = parse_yaml(read_bounded(network_path, 1 << 20, 'network file'), 'network file',
                         network_path)
    controller_path = config_dir() / 'walker_controller_free.yaml'
    controller = parse_yaml(read_bounded(controller_path, 1 << 20, 'controller file'),
                            'controller file', controller_path)
    return {'map': robot, 'network': network, 'controller': controller, 'map_dir': path.parent}


def apply(values, base):
    """Return copies of ``base``'s dicts with ``values`` (names of :data:`SPACE`) put in."""
    from cpg_gait.walker.walk_preset import preset_dict
    files = {k: yaml.safe_load(yaml.safe_dump(v)) for k, v in base.items() if k != 'map_dir'}
    robot, network, controller = files['map'], files['network'], files['controller']
    knees = {}
    for name, value in values.items():
        if name not in SPACE:
            raise ConfigError(f'{name!r} is not a tuned value ({", ".join(SPACE)})')
        _, _, where, key = SPACE[name]
        if where == 'parameters':
            robot.setdefault('parameters', {})[key] = float(value)
        elif where == 'network':
            knees[key] = float(value)
        elif where == 'map':
            _set_map(robot, key, float(value))
        else:
            _set(controller, key, float(value))
    if knees:
        d, swing, stance = _knee_shape(network)
        files['network'] = preset_dict(network, knees.get('d', d), knees.get('S', swing),
                                       knees.get('s', stance))
    return files


def _knee_shape(network):
    """Return (d, S, s) [deg] of a network's θ3 knee sets (the inverse of ``knee_sets``)."""
    osc = next(o for o in network['oscillators'] if o['name'] == 'theta3')
    (a_sw, a_st), (o_sw, o_st) = osc['amplitude'], osc['offset']
    return a_sw + o_sw, o_sw - a_sw, o_st - a_st


def _set_map(robot, key, value):
    if key == 'touchdown_lag':
        robot['touchdown_lag'] = value
        return
    for joint in robot['joints']:
        if key == 'lean' and 'oscillators' in joint and joint['name'].endswith('_hip'):
            joint['offset'] = value
        if key == 'toe' and 'foot' in joint:
            joint['foot']['angle'] = value


def _set(data, key, value):
    if isinstance(key, str):
        data[key] = value
        return
    *path, last = key
    for part in path:
        data = data.setdefault(part, {})
    data[last] = value


def build(files, map_dir):
    """Return (network, robot, controller) of the dicts ``files``."""
    from cpg_gait.robot.robot_map import robot_map_from_dict
    from cpg_gait.walker.body import controller_from_dict
    robot = robot_map_from_dict(files['map'], name='walker (tuned)', base=map_dir)
    network = network_from_dict(files['network'])
    controller = controller_from_dict(files['controller'], 'controller (tuned)')
    return network, robot, controller


def walk_trial(values, budget, base=None, record=False, pushes=(), speed=None,
               stand_first=STAND_FIRST, link='dds'):
    """Walk the walker free with ``values`` put into the shipped files; return a WalkResult."""
    from cpg_gait.walker.body import parse_link, run_walk_with_map
    base = base or _base_files()
    network, robot, controller = build(apply(values, base), base['map_dir'])
    return run_walk_with_map(network, robot, controller, mode='free', duration=budget.duration,
                             record=record, pushes=pushes, speed=speed,
                             stand_first=stand_first, link=parse_link(link))


#: Score of a trial whose settings are refused (a gait without a limit cycle, a joint limit).
REFUSED = -20.0


def objective(values, budget, base=None):
    """
    Return the score of one trial: its worst over the budget's links, starts and speeds.

    Plus, with pushes, the mean score of the pushed walks (see :class:`Budget`).

    :func:`score` each, or :func:`speed_score` with speeds.

    Settings the package refuses (ConfigError: no limit cycle, a joint beyond its limits)
    score :data:`REFUSED`, below any walk, so that the sampler learns to avoid them.
    """
    try:
        return _objective(values, budget, base)
    except ValueError:   # ConfigError, LimitError, SpeedRefused
        return REFUSED


def _objective(values, budget, base):
    scores = []
    for link in budget.links:
        for start in budget.starts:
            if not budget.speeds:
                result = walk_trial(values, budget, base, stand_first=start, link=link)
                scores.append(score(result, budget.duration))
            for speed in budget.speeds:
                result = walk_trial(values, budget, base, speed=speed, stand_first=start,
                                    link=link)
                scores.append(speed_score(result, budget.duration, speed))
    pushed = [score(walk_trial(values, budget, base, pushes=[push],
                               stand_first=budget.starts[0], link=budget.links[0]),
                    budget.duration)
              for push in budget.pushes]
    return min(scores) + (sum(pushed) / len(pushed) if pushed else 0.0)


def shipped_values(base=None):
    """Return the values of :data:`SPACE` in the shipped files (the search's first trial)."""
    base = base or _base_files()
    robot, controller = base['map'], base['controller']
    d, swing, stance = _knee_shape(base['network'])
    hip = next(j for j in robot['joints'] if j['name'].endswith('_hip'))
    foot = next(j for j in robot['joints'] if 'foot' in j)
    values = {'knee_double_support': d, 'knee_swing': swing, 'knee_stance': stance,
              'lean_deg': hip.get('offset', 0.0), 'toe_deg': foot['foot'].get('angle', 0.0),
              'touchdown_lag_deg': robot.get('touchdown_lag', 0.0)}
    for name, (_, _, where, key) in SPACE.items():
        if where == 'parameters':
            values[name] = robot.get('parameters', {}).get(key)
        elif where == 'controller':
            data = controller
            for part in ((key,) if isinstance(key, str) else key):
                data = data.get(part) if isinstance(data, dict) else None
            values[name] = data
    return {k: float(v) for k, v in values.items()
            if v is not None and SPACE[k][0] <= float(v) <= SPACE[k][1]}


# -- the study -------------------------------------------------------------------------------

def _suggest(trial):
    return {name: trial.suggest_float(name, low, high)
            for name, (low, high, _, _) in SPACE.items()}


#: The samplers of ``--sampler``: TPE explores the whole space; CMA-ES refines around the
#: study's best trial so far (the shipped values in a new study), steps of SIGMA0 of each range.
SAMPLERS = ('tpe', 'cmaes')
SIGMA0 = 0.1


def _sampler(kind, study, seed):
    import optuna
    if kind == 'tpe':
        return optuna.samplers.TPESampler(multivariate=True, seed=seed, n_startup_trials=40)
    done = [t for t in study.get_trials(deepcopy=False)
            if t.state == optuna.trial.TrialState.COMPLETE and set(t.params) == set(SPACE)]
    start = max(done, key=lambda t: t.value).params if done else shipped_values()
    start = {name: start.get(name, 0.5 * (low + high))
             for name, (low, high, _, _) in SPACE.items()}
    return optuna.samplers.CmaEsSampler(x0=start, sigma0=SIGMA0, seed=seed,
                                        warn_independent_sampling=False)


def _worker(storage, study_name, trials, budget, seed, sampler='tpe', parent=None):
    """
    Run trials of the study until it holds ``trials`` finished ones (one process).

    Stops, too, once ``parent`` (the search's process) is gone: a killed search leaves no
    workers behind.
    """
    import warnings
    import optuna
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    warnings.filterwarnings('ignore', category=FutureWarning)   # CMA-ES's x0, sigma0
    study = optuna.load_study(study_name=study_name, storage=storage)
    study.sampler = _sampler(sampler, study, seed)
    base = _base_files()

    def run(trial):
        return objective(_suggest(trial), budget, base)

    done = optuna.trial.TrialState.COMPLETE
    while len(study.get_trials(deepcopy=False, states=(done,))) < trials:
        if parent is not None and os.getppid() != parent:
            return
        study.optimize(run, n_trials=1)


def search(storage, study_name, trials, budget, workers, progress=True, seed=0,
           sampler='tpe'):
    """
    Run the study ``study_name`` in ``storage`` to ``trials`` trials with ``workers`` processes.

    ``sampler`` is one of :data:`SAMPLERS`. A new study starts with the shipped values as its
    first trial. Returns the study.
    """
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=study_name, storage=storage, direction='maximize',
                                load_if_exists=True)
    if not study.trials:
        study.enqueue_trial(shipped_values())
    context = multiprocessing.get_context('spawn')
    procs = [context.Process(target=_worker,
                             args=(storage, study_name, trials, budget, seed + i, sampler,
                                   os.getpid()))
             for i in range(max(1, workers))]
    for p in procs:
        p.start()
    bar = _progress(trials, progress)
    try:
        while any(p.is_alive() for p in procs):
            time.sleep(1.0)
            bar(study)
    finally:
        for p in procs:
            if p.is_alive():
                p.terminate()
            p.join()
    bar(study, last=True)
    return study


def _progress(total, on):
    """Return a callable that draws the study's progress (tqdm) as trials finish."""
    import optuna
    from tqdm import tqdm
    bar = tqdm(total=total, unit='trial', disable=not on, dynamic_ncols=True)
    state = optuna.trial.TrialState.COMPLETE

    def draw(study, last=False):
        done = study.get_trials(deepcopy=False, states=(state,))
        bar.n = min(len(done), total)
        if done:
            bar.set_postfix_str(f'best {max(t.value for t in done):.2f}')
        bar.refresh()
        if last:
            bar.close()
    return draw


def write_settings(values, directory, base=None):
    """Write the free-walking files with ``values`` into ``directory``; return their paths."""
    base = base or _base_files()
    files = apply(values, base)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    network_name = Path(files['map']['parameters']['network_file']).name
    files['map']['parameters']['network_file'] = network_name
    out = {'map': directory / 'walker.yaml', 'network': directory / network_name,
           'controller': directory / 'walker_controller_free.yaml'}
    for key, path in out.items():
        path.write_text(yaml.safe_dump(files[key], sort_keys=False))
    return out


def rounded(values, digits=4):
    """Return ``values`` rounded for a file a person reads."""
    return {k: float(f'{v:.{digits}g}') for k, v in values.items()}
