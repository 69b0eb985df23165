"""
``cpg_sim``: the offline simulator of the pattern generator.

Sub-commands: ``simulate`` (a run to CSV and/or a rosbag2 bag, optionally a plot),
``step-length`` (Table 3 kinematics) and ``figures`` (the paper's Figs 10-16 and a
perturbation-recovery figure).
Wrong input exits with status 2 and one line naming the bad value.
"""

import json
import math
from pathlib import Path
import sys

from cpg_gait.cli.arguments import hip_amplitude_deg as _hip_amplitude
from cpg_gait.cli.arguments import number as _number
from cpg_gait.cli.arguments import omega as _omega
from cpg_gait.cli.arguments import Parser as _Parser
from cpg_gait.cli.arguments import remove_ros_args
from cpg_gait.cli.arguments import UsageError
from cpg_gait.core.network import ConfigError, load_network
from cpg_gait.core.pattern_generator import PatternGenerator, STARTS
from cpg_gait.core.phase_reset import check_gain, check_max_step, PhaseReset, TOUCHDOWN_PHASE
from cpg_gait.core.phase_warp import check_spread
from cpg_gait.core.simulation import perturbation, retarget, simulate
from cpg_gait.robot.skill import GaitSkill, SpeedRefused
import numpy as np


def parse_perturb(text, network):
    """Parse ``T:J:DTHETA:DTHETADOT`` (s, paper joint index, rad, rad/s) into an event."""
    parts = text.split(':')
    if len(parts) != 4:
        raise UsageError(f'--perturb {text!r}: expected T:J:DTHETA:DTHETADOT')
    t = _number(parts[0], f'--perturb {text!r}: time', 0.0)
    try:
        index = network.index(int(parts[1]))
    except (ValueError, KeyError):
        raise UsageError(f'--perturb {text!r}: unknown joint {parts[1]!r} '
                         f'(joints are {", ".join(map(str, network.joints))})') from None
    delta_theta = _number(parts[2], f'--perturb {text!r}: DTHETA')
    delta_theta_dot = _number(parts[3], f'--perturb {text!r}: DTHETADOT')
    return t, perturbation(index, delta_theta, delta_theta_dot, unit='rad')


AT_SETTINGS = 'omega=W, hip_amplitude_deg=A, walk=true|false or speed=V'


def parse_at(text):
    """Parse ``T:omega=W``, ``T:hip_amplitude_deg=A``, ``T:walk=B`` or ``T:speed=V``."""
    time_text, sep, assignment = text.partition(':')
    key, eq, value = assignment.partition('=')
    if not sep or not eq:
        raise UsageError(f'--at {text!r}: expected T:SETTING=VALUE ({AT_SETTINGS})')
    t = _number(time_text, f'--at {text!r}: time', 0.0)
    if key == 'omega':
        return t, retarget(omega=_omega(value))
    if key == 'hip_amplitude_deg':
        return t, retarget(hip_amplitude=_hip_amplitude(value), unit='deg')
    if key == 'walk':
        if value.lower() not in ('true', 'false'):
            raise UsageError(f'--at {text!r}: walk must be true or false, got {value!r}')
        return t, walk_action(value.lower() == 'true')
    if key == 'speed':
        return t, speed_action(_number(value, f'--at {text!r}: speed [m/s]', 0.0))
    raise UsageError(f'--at {text!r}: unknown setting {key!r} ({AT_SETTINGS})')


def walk_action(walking):
    """Return an event action asking a :class:`~cpg_gait.robot.skill.GaitSkill` to walk, stand."""
    def action(skill):
        skill.walk(walking)
    return action


def speed_action(v):
    """Return an event action commanding the speed ``v`` [m/s] (0 stands)."""
    def action(skill):
        used, _ = skill.command_speed(v)
        if used != v:
            print(f'cpg_sim: warning: speed {v:g} m/s is beyond the reachable range '
                  f'{skill.speed_policy.reachable[0]:.4g} .. '
                  f'{skill.speed_policy.reachable[1]:.4g} m/s: clamped to {used:.4g}',
                  file=sys.stderr)
    action.speed = v
    return action


def parse_touchdown(text):
    """Parse ``T:LEG`` (s; a, b, leg_a or leg_b) into a touchdown event."""
    time_text, sep, leg = text.partition(':')
    leg = {'a': 'leg_a', 'b': 'leg_b'}.get(leg, leg)
    if not sep or leg not in TOUCHDOWN_PHASE:
        raise UsageError(f'--touchdown {text!r}: expected T:LEG with LEG a or b')
    t = _number(time_text, f'--touchdown {text!r}: time', 0.0)

    def action(skill):
        skill.touchdown(leg)
    return t, action


def _build_parser():
    parser = _Parser(prog='cpg_sim', description=__doc__.strip().splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    run = sub.add_parser('simulate', help='integrate the network and write a CSV')
    run.add_argument('--omega', default=None, help='hip frequency [rad/s] (default: config)')
    run.add_argument('--hip-amplitude-deg', default=None, help='A_h [deg] (default: config)')
    run.add_argument('--duration', default='62.83', help='simulated time [s]')
    run.add_argument('--dt', default='0.001', help='integration step [s]')
    run.add_argument('--sample', default='0.01', help='CSV sampling interval [s], <= 0.01')
    run.add_argument('--start', default='limit-cycle', help='|'.join(STARTS))
    run.add_argument('--coupling-scale', default='1', help='factor on every coupling c')
    run.add_argument('--harmonic-balance', action='store_true',
                     help="q and Omega from the paper's harmonic balance alone, uncalibrated")
    run.add_argument('--perturb', action='append', default=[], metavar='T:J:DTHETA:DTHETADOT',
                     help='add DTHETA [rad] and DTHETADOT [rad/s] to joint J (3, 9, 12) at T')
    run.add_argument('--at', action='append', default=[], metavar='T:SETTING=VALUE',
                     help='at time T [s]: omega=W [rad/s], hip_amplitude_deg=A, walk=false '
                     '(stand) or walk=true, speed=V [m/s] (0 stands)')
    run.add_argument('--touchdown', action='append', default=[], metavar='T:LEG',
                     help='a touchdown of leg a or b at time T [s] (phase reset)')
    run.add_argument('--phase-reset-gain', default='1',
                     help='fraction of the phase error a touchdown corrects, 0..1')
    run.add_argument('--max-phase-reset', default='1',
                     help='largest phase shift of one touchdown [rad]')
    run.add_argument('--phase-reset-spread', default='1',
                     help="a touchdown's shift spreads over at least this share of half a "
                          'hip cycle, (0, 1]')
    run.add_argument('--config', default=None, help='network YAML (default: hip_knee.yaml)')
    run.add_argument('--csv', default=None, help='output CSV (rad, rad/s)')
    run.add_argument('--bag', default=None,
                     help='output rosbag2 directory (MCAP): /joint_references, /gait_phase')
    run.add_argument('--plot', default=None, help='also write a PNG plot of the angles')
    steps = sub.add_parser('step-length', help='step length at double support (Table 3)')
    steps.add_argument('--hip-amplitude-deg', nargs='+', required=True)
    steps.add_argument('--json', action='store_true', help='print JSON instead of a table')
    figs = sub.add_parser('figures', help="write PNGs of the paper's Figs 10-16")
    figs.add_argument('outdir')
    cal = sub.add_parser('calibrate', help='write the calibration table of a network')
    cal.add_argument('output', help='table YAML to write')
    cal.add_argument('--config', default=None, help='network YAML (default: hip_knee.yaml)')
    cal.add_argument('--omega', nargs='+', default=None, help='grid of omega [rad/s]')
    cal.add_argument('--hip-amplitude', nargs='+', default=None,
                     help="grid of A_h in the network's unit")
    cal.add_argument('--jobs', default='1', help='processes')
    from cpg_gait.cli.walk import add_parsers
    add_parsers(sub)
    from cpg_gait.cli.tune import add_parser as add_tune
    add_tune(sub)
    return parser


def _simulate(args):
    if not (args.csv or args.bag):
        raise UsageError('simulate needs --csv FILE, --bag DIR or both')
    network = load_network(args.config)
    if args.coupling_scale is not None:
        network = network.with_coupling_scale(_number(args.coupling_scale, 'coupling scale', 0))
    omega = _omega(args.omega) if args.omega is not None else network.omega
    amplitude = None
    if args.hip_amplitude_deg is not None:
        amplitude = _hip_amplitude(args.hip_amplitude_deg)
    duration = _number(args.duration, 'duration [s]', 0.0, 1e6, low_open=True)
    dt = _number(args.dt, 'dt [s]', 0.0, 0.01, low_open=True)
    sample = _number(args.sample, 'sample [s]', 0.0, 0.01, low_open=True)
    if args.start not in STARTS:
        raise UsageError(f'--start must be one of {", ".join(STARTS)}, got {args.start!r}')
    events = [parse_perturb(p, network) for p in args.perturb]
    events += [parse_at(a) for a in args.at]
    events += [parse_touchdown(a) for a in args.touchdown]
    try:
        reset = PhaseReset(check_gain(_number(args.phase_reset_gain, 'phase-reset-gain')),
                           check_max_step(_number(args.max_phase_reset, 'max-phase-reset')),
                           spread=check_spread(_number(args.phase_reset_spread,
                                                       'phase-reset-spread')))
    except ValueError as err:
        raise UsageError(str(err)) from None
    gen = PatternGenerator(network, omega=omega, hip_amplitude=amplitude, unit='deg', dt=dt,
                           start=args.start, max_gap=math.inf,
                           correction=None if args.harmonic_balance else 'auto')
    skill = GaitSkill(gen, phase_reset=reset)
    for _, action in events:  # refuse an unreachable target before running, not midway
        if hasattr(action, 'target'):
            gen.resolve(**action.target)
        if getattr(action, 'speed', 0.0) > 0.0:
            omega_v, amplitude_v, _ = skill.speed_policy.split(action.speed)
            try:
                gen.resolve(omega_v, amplitude_v, unit='rad')
            except ConfigError as err:
                raise SpeedRefused(f'speed {action.speed:g} m/s: {err}') from None
    # what the plot marks and says, before the run moves the target
    words = ([('perturb', f'kick θ{p.split(":")[1]}') for p in args.perturb]
             + [('at', a.partition(':')[2]) for a in args.at]
             + [('touchdown', f'touchdown {d.partition(":")[2]}') for d in args.touchdown])
    marks = [(t, kind, text) for (t, _), (kind, text) in zip(events, words)]
    title = _plot_title(args, gen)
    traj = simulate(skill, duration, sample=sample, events=events).in_unit('rad')
    if args.csv:
        header = ','.join(['t'] + list(traj.names) + ['d' + name for name in traj.names])
        data = np.column_stack([traj.t, traj.theta, traj.dtheta])
        try:
            np.savetxt(args.csv, data, delimiter=',', header=header, comments='', fmt='%.9g')
        except OSError as err:
            raise UsageError(f'cannot write --csv {args.csv!r}: {err.strerror}') from None
    if args.bag:
        from cpg_gait.cli.bags import write_simulation_bag
        write_simulation_bag(args.bag, traj)
    if args.plot:
        from cpg_gait.cli.figures import plot_trajectory
        try:
            plot_trajectory(traj, args.plot, title=title, events=marks)
        except OSError as err:
            raise UsageError(f'cannot write --plot {args.plot!r}: {err.strerror}') from None
    outputs = ' and '.join(p for p in (args.csv, args.bag) if p)
    print(f'wrote {len(traj.t)} samples of {duration:g} s to {outputs}')
    return 0


def _plot_title(args, gen):
    """Say what the plot shows: the gait it starts at, how q and Ω were found, the start."""
    target = gen.target
    hip = math.degrees(target.hip_amplitude) if gen.network.unit == 'rad' \
        else target.hip_amplitude
    how = 'harmonic balance alone' if args.harmonic_balance else 'calibrated'
    scale = '' if float(args.coupling_scale) == 1.0 else \
        f', coupling × {float(args.coupling_scale):g}'
    start = {'limit-cycle': 'started on the limit cycle', 'rest': 'started from rest',
             'table2': "started from Table 2's values"}.get(args.start, args.start)
    return (f'Knee and hip references: ω = {target.omega:g} rad/s, A_h = {hip:.3g}° '
            f'({how}{scale}), {start}')


def _step_length(args):
    from cpg_gait.core.kinematics import step_length
    rows = []
    for text in args.hip_amplitude_deg:
        amplitude = _hip_amplitude(text)
        rows.append({'hip_amplitude_deg': amplitude,
                     'step_length_m': float(step_length(math.radians(amplitude)))})
    if args.json:
        print(json.dumps(rows))
    else:
        print('hip_amplitude_deg  step_length_m')
        for row in rows:
            print(f'{row["hip_amplitude_deg"]:17g}  {row["step_length_m"]:13.3f}')
    return 0


def _figures(args):
    from cpg_gait.cli.figures import make_figures
    outdir = Path(args.outdir)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f'cannot create {args.outdir!r}: {err.strerror}') from None
    for path in make_figures(outdir):
        print(path)
    return 0


def _calibrate(args):
    from cpg_gait.core import calibration
    from cpg_gait.core.calibration_table import write_table
    network = load_network(args.config)
    omegas = [_number(v, 'omega', 0.0, None, low_open=True)
              for v in (args.omega or calibration.GRID_OMEGA)]
    amplitudes = [_number(v, 'hip amplitude', 0.0, None, low_open=True)
                  for v in (args.hip_amplitude or calibration.GRID_HIP_AMPLITUDE)]
    jobs = int(_number(args.jobs, 'jobs', 1, 64))

    def progress(omega, amplitude, residual, runs):
        print(f'omega {omega:g}, A_h {amplitude:g}: {runs} runs, worst error '
              f'{100 * float(np.max(np.abs(np.expm1(residual)))):.3f} %', flush=True)
    table = calibration.build_table(network, omegas, amplitudes, jobs=jobs, progress=progress)
    try:
        write_table(table, args.output)
    except OSError as err:
        raise UsageError(f'cannot write {args.output!r}: {err.strerror}') from None
    print(f'wrote {args.output}')
    return 0


def main(argv=None):
    """Run ``cpg_sim``; return the exit status (2 for wrong input)."""
    argv = sys.argv[1:] if argv is None else argv
    argv = remove_ros_args(argv)
    try:
        args = _build_parser().parse_args(argv)
        command = {'simulate': _simulate, 'step-length': _step_length,
                   'figures': _figures, 'calibrate': _calibrate}.get(
                       args.command, getattr(args, 'run', None))
        return command(args)
    except (UsageError, ConfigError, SpeedRefused) as err:
        print(f'cpg_sim: error: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
