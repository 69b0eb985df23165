"""
The ``cpg_sim`` sub-commands of the physical client: ``walk``, ``walk-preset`` and ``urdf``.

``walk`` runs the CPG, the robot map ``walker`` and dm_control's walker in MuJoCo together
(:func:`cpg_gait.walker.body.run_walk`); ``walk-preset`` reruns the search of the walking preset
(:mod:`cpg_gait.walker.walk_preset`); ``urdf`` writes the walker's URDF from the MJCF
(:mod:`cpg_gait.walker.urdf`). All need the walker extra (``pip install .[walker]``).
"""

import json
import math

from cpg_gait.cli.arguments import hip_amplitude_deg as _hip_amplitude
from cpg_gait.cli.arguments import number as _number
from cpg_gait.cli.arguments import omega as _omega
from cpg_gait.cli.arguments import UsageError
from cpg_gait.core.network import config_dir, load_network

MAX_DURATION = 3600.0
DEFAULT_NETWORK = 'hip_knee_walk.yaml'
#: The robot map of each mode: the free walker's names its own gait, network and feedback.
ROBOTS = {'free': 'walker', 'boom': 'walker_boom', 'hung': 'walker_boom'}
#: Free, a walk starts at rest in the standing posture and walks after this long [s].
STAND_FIRST = 0.5
#: The gait of a map that names none (the boom's).
OMEGA, AMPLITUDE_DEG = 3.0, 40.0


def add_parsers(sub):
    """Add ``walk`` and ``walk-preset`` to the ``cpg_sim`` sub-parsers ``sub``."""
    walk = sub.add_parser('walk', help='drive the MuJoCo walker with the references')
    walk.add_argument('--mode', default='boom', help='hung|boom|free (default boom)')
    walk.add_argument('--robot', default=None,
                      help=f'robot map (default: {ROBOTS["free"]} free, {ROBOTS["boom"]} on the '
                           'boom or hung); its parameters give the gait, network and feedback')
    walk.add_argument('--omega', default=None,
                      help=f"hip frequency [rad/s] (default: the map's, else {OMEGA})")
    walk.add_argument('--hip-amplitude-deg', default=None,
                      help=f"A_h [deg] (default: the map's, else {AMPLITUDE_DEG})")
    walk.add_argument('--speed', default=None, metavar='V',
                      help='walk at V [m/s] through the speed policy, as cmd_vel does (sets ω '
                           'and A_h)')
    walk.add_argument('--network', default=None,
                      help=f"network YAML (default: the map's, else the walking preset "
                           f'{DEFAULT_NETWORK})')
    walk.add_argument('--controller', default=None,
                      help='controller YAML (default: config/walker_controller.yaml, free: '
                           'config/walker_controller_free.yaml)')
    walk.add_argument('--duration', default='10', help='simulated time [s]')
    walk.add_argument('--push', action='append', default=[], metavar='T:FX:DUR',
                      help='push the torso with FX [N] (+ forward) from T for DUR [s]')
    walk.add_argument('--phase-reset-gain', default=None,
                      help="touchdown phase resetting gain in [0, 1] (default: the map's, "
                           'else 0: off)')
    walk.add_argument('--phase-reset-spread', default=None,
                      help="a touchdown's shift spreads over at least this share of half a "
                           "hip cycle, (0, 1] (default: the map's, else 1)")
    walk.add_argument('--link', default='ideal', metavar='L',
                      help='how the generator and the body talk: ideal (one process, 1 kHz '
                           'lockstep), dds (as cpg_node and walker_sim over DDS: references '
                           'at 100 Hz, states at 200 Hz, 1 ms latency), dds:MS (MS ms of '
                           'latency, 0-100), dds~S (the ticks late as over real DDS, seed S, '
                           '0-1000000) or dds:MS~S (default ideal)')
    walk.add_argument('--json', default=None, help='write the figures to this JSON file')
    walk.add_argument('--plot', default=None, help='write a PNG: poses and joint tracking')
    walk.add_argument('--plot-window', default=None, metavar='A:B',
                      help='seconds A to B of the run in the plot (default: the whole run if '
                           'under 20 s, else the last 4 s and every push)')
    walk.add_argument('--bag', default=None,
                      help='write a rosbag2 directory (MCAP): /joint_states, /joint_commands, '
                      '/odom, /tf, /robot_description, /clock')
    walk.set_defaults(run=_walk)
    preset = sub.add_parser('walk-preset', help='search the walking preset, write its YAML')
    preset.add_argument('--output', default=str(config_dir() / DEFAULT_NETWORK))
    preset.add_argument('--omega', default='3.0', help='hip frequency of the cycles [rad/s]')
    preset.add_argument('--amplitudes', nargs='+', default=['20', '25', '30', '35', '40',
                                                            '45', '50'], help='A_h [deg]')
    preset.add_argument('--knee-torque-fraction', default='0.25',
                        help="stance knee's static torque budget, fraction of the limit")
    preset.add_argument('--thigh-bias-deg', default=None,
                        help='forward bias of the thigh pair [deg] (default: robot map lean - '
                             'controller torso pitch)')
    preset.set_defaults(run=_walk_preset)
    urdf = sub.add_parser('urdf', help="write the walker's URDF, generated from the MJCF")
    urdf.add_argument('--output', default=None,
                      help='URDF file to write (default: the shipped config/urdf/walker.urdf)')
    urdf.set_defaults(run=_urdf)


def parse_push(text):
    """Parse ``T:FX:DUR`` (s, N, s) into (start, force, duration)."""
    parts = text.split(':')
    if len(parts) != 3:
        raise UsageError(f'--push {text!r}: expected T:FX:DUR')
    start = _number(parts[0], f'--push {text!r}: time', 0.0)
    force = _number(parts[1], f'--push {text!r}: force [N]', -5000.0, 5000.0)
    duration = _number(parts[2], f'--push {text!r}: duration', 0.0, 10.0, low_open=True)
    return start, force, duration


def parse_window(text, duration):
    """Parse ``A:B`` (s) into a span of the run, 0 <= A < B <= ``duration``."""
    parts = text.split(':')
    if len(parts) != 2:
        raise UsageError(f'--plot-window {text!r}: expected A:B (seconds of the run)')
    start = _number(parts[0], f'--plot-window {text!r}: A', 0.0, duration)
    end = _number(parts[1], f'--plot-window {text!r}: B', 0.0, duration)
    if end <= start:
        raise UsageError(f'--plot-window {text!r}: B must be after A')
    return start, end


def _walk(args):
    from cpg_gait.robot.robot_map import load_robot_map
    from cpg_gait.walker.body import load_controller, MODES, parse_link, run_walk_with_map
    if args.mode not in MODES:
        raise UsageError(f'--mode must be one of {", ".join(MODES)}, got {args.mode!r}')
    robot = load_robot_map(args.robot or ROBOTS[args.mode])
    named = robot.parameters
    omega = (_omega(args.omega) if args.omega is not None
             else named.get('omega', OMEGA))
    amplitude = (_hip_amplitude(args.hip_amplitude_deg) if args.hip_amplitude_deg is not None
                 else math.degrees(named['hip_amplitude']) if 'hip_amplitude' in named
                 else AMPLITUDE_DEG)
    duration = _number(args.duration, 'duration [s]', 0.0, MAX_DURATION, low_open=True)
    gain = (_number(args.phase_reset_gain, 'phase reset gain', 0.0, 1.0)
            if args.phase_reset_gain is not None else named.get('phase_reset_gain', 0.0))
    spread = (_number(args.phase_reset_spread, 'phase reset spread', 0.0, 1.0, low_open=True)
              if args.phase_reset_spread is not None
              else named.get('phase_reset_spread', 1.0))
    speed = None if args.speed is None else _number(args.speed, 'speed [m/s]', 0.0, 5.0)
    pushes = [parse_push(p) for p in args.push]
    try:
        link = parse_link(args.link)
    except ValueError as err:
        raise UsageError(f'--link: {err}') from None
    window = None if args.plot_window is None else parse_window(args.plot_window, duration)
    network = load_network(args.network or named.get('network_file')
                           or config_dir() / DEFAULT_NETWORK)
    controller = load_controller(args.controller, mode=args.mode)
    recorder = None
    if args.bag:
        from cpg_gait.cli.bags import WalkBag
        recorder = WalkBag(args.bag, robot.joint_names,
                           robot.urdf.read_text() if robot.urdf is not None else None)
    try:
        result = run_walk_with_map(network, robot, controller, args.mode, duration, omega=omega,
                                   hip_amplitude_deg=amplitude, pushes=pushes,
                                   phase_reset_gain=gain, phase_reset_spread=spread,
                                   record=args.plot is not None,
                                   observer=recorder, speed=speed, link=link,
                                   stand_first=STAND_FIRST if args.mode == 'free' else None)
    except ValueError as err:   # a gait or a speed the map refuses
        raise UsageError(str(err)) from None
    finally:
        if recorder is not None:
            recorder.close()
    summary = result.summary()
    if args.json:
        try:
            with open(args.json, 'w') as stream:
                json.dump(summary, stream, indent=2)
        except OSError as err:
            raise UsageError(f'cannot write --json {args.json!r}: {err.strerror}') from None
    if args.plot:
        from cpg_gait.walker.plot import plot_walk
        try:
            plot_walk(result, robot, args.plot, window=window, pushes=pushes, title=(
                f'{args.mode}, ω = {omega:g} rad/s, A_h = {amplitude:g}°'
                + (f', phase reset {gain:g}' if gain else '')))
        except OSError as err:
            raise UsageError(f'cannot write --plot {args.plot!r}: {err.strerror}') from None
    fall = f'fell at {result.fall_time_s} s' if result.fell else 'no fall'
    # against the command when one is given (held by placement, the gait's own kinematic
    # speed is not the aim), else against the kinematic prediction
    aim, of = ((speed, 'the command') if speed is not None
               else (result.predicted_speed_mps, 'the prediction'))
    ratio = result.speed_mps / aim if aim else math.nan
    print(f'{args.mode}: {duration:g} s, {fall}, {result.distance_m:.2f} m, '
          f'{result.speed_mps:.3f} m/s ({100 * ratio:.0f} % of {of} {aim:.3f}),'
          f' tracking RMS max {max(result.tracking_rms_deg.values()):.2f} deg, scuff '
          f'{100 * result.swing_scuff_fraction:.1f} %, slip {result.stance_slip_mps:.3f} m/s, '
          f'{result.real_time_factor:.1f}x real time')
    return 0


def _walk_preset(args):
    from cpg_gait.walker.walk_preset import search_preset
    omega = _omega(args.omega)
    amplitudes = [_hip_amplitude(a) for a in args.amplitudes]
    fraction = _number(args.knee_torque_fraction, 'knee torque fraction', 0.0, 1.0,
                       low_open=True)
    bias = (None if args.thigh_bias_deg is None
            else _number(args.thigh_bias_deg, 'thigh bias [deg]', -20.0, 20.0))
    try:
        search_preset(args.output, omega, amplitudes, fraction, thigh_bias_deg=bias)
    except OSError as err:
        raise UsageError(f'cannot write --output {args.output!r}: {err.strerror}') from None
    print(f'wrote {args.output}')
    return 0


def _urdf(args):
    from cpg_gait.walker.urdf import write_urdf
    try:
        path = write_urdf(args.output)
    except OSError as err:
        raise UsageError(f'cannot write --output {args.output!r}: {err.strerror}') from None
    print(f'wrote {path}')
    return 0
