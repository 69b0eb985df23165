"""
The walking preset: knee sets chosen by a rerunnable search so that the swing foot clears.

The paper's knee sets (Table 2) put the swing foot below the stance foot late in swing on both
the paper's legs and the walker's, so a real foot touches down early (Figs 12-14). This module
keeps the paper's network (couplings, damping, hip) and its form of the knee sets — one 2ω
cosine per half of the hip cycle, continuous at the switch — and searches their three free
numbers:

* ``d``: knee flexion at double support (the switch, hip at its extreme), both knees;
* ``S``: the swing knee's peak flexion (paper 61°);
* ``s``: the stance knee's peak flexion (paper 23°).

Leg A's θ3 in the half where it swings is ``offset (d + S)/2, amplitude (d − S)/2``, in its
stance half ``(d + s)/2, (d − s)/2``; θ12 is the mirror (eq 16), negated. The paper's numbers are
d = 3, S = 61, s = 23.

Clearance is measured on the *simulated* limit cycle of the :class:`PatternGenerator` (the
harmonic balance misses its targets a little at some gaits), one cycle after settling, at every
hip amplitude of the grid: the lowest point of the swing foot minus the lowest point of the
stance foot, where the stance leg is the one the half assigns (leg B in the first half). At the
switch both knees have the same angle (continuity) and both feet share the ground, so the
measure is taken over the swing's interior, the hip phase within ``[w, 1 − w]`` of the half
(``window``, default 0.25: the middle half of the swing). Two geometries:

* the paper's (Table 3, :mod:`cpg_gait.core.kinematics`): thighs at ±θ9/2 from the vertical, a
  rigid foot at right angles to the shank (its lowest point is the ankle or the toe);
* the walker's (the robot map's thigh and shank, level feet): thighs at ±θ9/2 + λ from the
  vertical, where λ = lean − torso pitch is the forward bias of the thigh pair that the walker's
  controller holds (``config/walker_controller.yaml``), soles level, so the ankles' heights.

The stance knee's peak flexion is capped by a torque budget: the static knee torque of the
body above the stance knee (hip over the ankle) must stay within ``knee_torque_fraction`` of the
walker's knee limit; the dynamic load at ω = 2–4 is several times the static one.

Why the swing interior and not the whole cycle: no continuous gait clears the whole swing
(:mod:`cpg_gait.core.swing_clearance`); :func:`clear_span` measures how much of the swing,
centred, does clear. For these knee sets: at the switch both knees have the same angle and,
with the thighs symmetric, the front foot then hangs lower than the rear one by
2 · shank · sin(A_h/2) · sin(d); near the switch the swing foot is lower as long as its shank
is closer to the vertical than the stance shank, which a 2ω cosine knee cannot avoid. On the
walker the forward bias λ of the thigh pair lifts the front foot at double support instead
(by 2 · leg · sin(A_h/2) · sin λ), so it lands after the hip's extreme. :func:`clear_spans`
therefore times the walker's swing from the robot map's ``touchdown_lag``, where its feet
land; the search's score keeps the middle half timed from the hip's extremes.

The shipped preset was searched with λ = 5° (``--thigh-bias-deg 5``: the controller's torso
pitch was 5° then). The controller now holds the torso upright, λ = 10° (see
``config/walker_controller.yaml``: at λ = 5 the boom walk stalled at ω = 2 and at A_h = 50°);
the search rerun at λ = 10 gives d, S, s = 4.9, 99.2, 13.0, which on the boom walked worse
(ω = 2, A_h = 40: 37 % of the predicted speed; ω = 4, A_h = 50: stalled) than the shipped
1.9, 98.6, 5.8 at the same λ, so the shipped numbers stay.

The score of (d, S, s) is the worst walker speed ceiling over the amplitudes (:func:
`speed_ceiling`, the lowest-ankle stance rule, capped at 1), minus 5 per metre of clearance
missing from 1 cm in the swing interior in either geometry, minus 0.001 per degree of
distance from the paper's numbers. A grid, then Nelder-Mead; the YAML says what was found.
"""

import math
from pathlib import Path

from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.network import config_dir, ConfigError, network_from_dict
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.swing_clearance import centred_span, MIN_CLEARANCE
import numpy as np
import yaml

PAPER_SHAPE = (3.0, 61.0, 23.0)  # d, S, s [deg] of Table 2
GRAVITY = 9.81


def knee_sets(d, swing, stance):
    """
    Return {name: (amplitude per half, offset per half)} of θ3 and θ12 for d, S, s [deg].

    Half 0 is Table 2's first row (leg A swings, leg B stands).
    """
    a_sw, o_sw = (d - swing) / 2.0, (d + swing) / 2.0
    a_st, o_st = (d - stance) / 2.0, (d + stance) / 2.0
    return {'theta3': ([a_sw, a_st], [o_sw, o_st]),
            'theta12': ([-a_st, -a_sw], [-o_st, -o_sw])}


def preset_dict(base, d, swing, stance):
    """Return the network mapping ``base`` with the knee sets of d, S, s [deg]."""
    data = yaml.safe_load(yaml.safe_dump(base, sort_keys=False))
    sets = knee_sets(d, swing, stance)
    for osc in data['oscillators']:
        if osc['name'] in sets:
            amplitude, offset = sets[osc['name']]
            osc['amplitude'] = [round(float(v), 3) for v in amplitude]
            osc['offset'] = [round(float(v), 3) for v in offset]
    return data


def limit_cycle(network, hip_amplitude, omega=3.0, settle_cycles=2, samples=720):
    """
    Return (phase, θ3, θ9, θ12) [rad] over one simulated cycle after ``settle_cycles``.

    The PatternGenerator runs at 1 kHz from the target limit cycle; ``phase`` is the hip's own
    phase φ9 of each sample.
    """
    gen = PatternGenerator(network, omega=omega, hip_amplitude=hip_amplitude,
                           max_gap=math.inf)
    period = 2.0 * math.pi / omega
    gen.advance_to(settle_cycles * period)
    t0 = gen.t
    out = np.empty((samples, 4))
    for k in range(samples):
        gen.advance_to(t0 + period * k / samples)
        theta = np.radians(gen.positions) if network.unit == 'deg' else gen.positions
        out[k] = (gen.phase, *theta)
    return out[:, 0], out[:, 1], out[:, 2], out[:, 3]


def _leg(thigh, flexion, femur, tibia):
    shank = thigh - flexion
    ankle = np.stack((femur * np.sin(thigh) + tibia * np.sin(shank),
                      -femur * np.cos(thigh) - tibia * np.cos(shank)), axis=-1)
    return ankle, shank


def _gaps(phase, theta3, theta9, theta12, geometry, lag):
    """Return (swing fraction, swing-foot clearance [m]) per sample; see :func:`clearance`."""
    kind = geometry[0]
    bias = geometry[3] if kind == 'walker' else 0.0
    femur, tibia = ((geometry[1].femur, geometry[1].tibia) if kind == 'paper'
                    else geometry[1:3])
    ankle_a, shank_a = _leg(-theta9 / 2 + bias, theta3, femur, tibia)
    ankle_b, shank_b = _leg(theta9 / 2 + bias, -theta12, femur, tibia)
    low_a, low_b = ankle_a[:, 1], ankle_b[:, 1]
    if kind == 'paper':
        foot = geometry[1].foot
        low_a = np.minimum(low_a, low_a + foot * np.sin(shank_a))
        low_b = np.minimum(low_b, low_b + foot * np.sin(shank_b))
    timed = np.asarray(phase) - lag
    a_swings = np.sin(timed) > 0
    return ((timed % math.pi) / math.pi,
            np.where(a_swings, low_a - low_b, low_b - low_a))


def clearance(phase, theta3, theta9, theta12, geometry, window=0.25, lag=0.0):
    """
    Return the lowest swing-foot clearance [m] over the swing interior of a sampled cycle.

    ``geometry`` is ``('paper', LegModel)`` or ``('walker', femur, tibia, bias)`` (bias λ
    [rad]); see the module docstring. Leg A (knee θ3) swings while lag < φ9 < π + lag: the
    legs change roles where the body's touchdowns are (``lag``, a robot map's
    ``touchdown_lag`` [rad]; 0: at the hip's extremes), and ``window`` is the fraction of the
    swing excluded at each end.
    """
    fraction, gap = _gaps(phase, theta3, theta9, theta12, geometry, lag)
    inside = (fraction >= window) & (fraction <= 1.0 - window)
    return float(gap[inside].min())


def clear_span(phase, theta3, theta9, theta12, geometry, lag=0.0):
    """
    Return the :func:`centred_span` of a sampled cycle's swings, timed as in :func:`clearance`.

    Below 1 for every continuous gait (:mod:`cpg_gait.core.swing_clearance` says why).
    """
    return centred_span(*_gaps(phase, theta3, theta9, theta12, geometry, lag))


def clear_spans(network, amplitudes_deg, walker_geometry, lag=0.0, omega=3.0):
    """
    Return {A_h: (paper span, walker span)}: :func:`clear_span` of ``network``'s cycles.

    The paper's kinematics change the legs' roles at the hip's extremes; the walker's legs
    (``walker_geometry``, ``('walker', femur, tibia, bias)``) where its feet land, ``lag``
    [rad] later (its robot map's ``touchdown_lag``).
    """
    out = {}
    for amplitude in amplitudes_deg:
        cycle = limit_cycle(network, amplitude, omega)
        out[amplitude] = (clear_span(*cycle, ('paper', DEFAULT_MODEL)),
                          clear_span(*cycle, walker_geometry, lag))
    return out


def speed_ceiling(phase, theta3, theta9, theta12, femur, tibia, bias):
    """
    Return the walker's kinematic speed over one sampled cycle / the predicted speed.

    The stance foot is the lower ankle (level soles); the hip advances as the stance ankle
    moves back, and a change of stance moves nothing. The predicted advance per cycle is two
    step lengths at double support with the thighs at ±A_h/2 and straight knees.
    """
    ankle_a, _ = _leg(-theta9 / 2 + bias, theta3, femur, tibia)
    ankle_b, _ = _leg(theta9 / 2 + bias, -theta12, femur, tibia)
    a_stands = ankle_a[:, 1] < ankle_b[:, 1]
    x = np.where(a_stands, ankle_a[:, 0], ankle_b[:, 0])
    same = a_stands == np.roll(a_stands, -1)
    advance = -(np.roll(x, -1) - x)[same].sum()
    amplitude = np.abs(theta9).max()
    return float(advance / (4.0 * (femur + tibia) * math.sin(amplitude / 2.0)))


def static_knee_torque(flexion, femur, tibia, mass_above):
    """Return the knee torque [N·m] holding ``mass_above`` [kg] with the hip over the ankle."""
    c = math.sqrt(femur ** 2 + tibia ** 2 + 2 * femur * tibia * math.cos(flexion))
    return mass_above * GRAVITY * femur * tibia * math.sin(flexion) / c


class PresetSearch:
    """
    The search for the walking preset's knee sets (see the module docstring).

    Parameters
    ----------
    base: the paper's network mapping (parsed ``hip_knee.yaml``).
    amplitudes_deg: the grid of hip amplitudes A_h [deg] that must all clear.
    walker: (femur, tibia, bias λ [rad], knee torque limit [N·m], mass above the knee [kg]).
    knee_torque_fraction: the stance knee's static torque budget, a fraction of the limit.
    omega: the hip frequency [rad/s] of the simulated cycles.
    window: the excluded fraction at each end of a half (double support).
    shape_weight: score per degree of distance from the paper's numbers.

    """

    def __init__(self, base, amplitudes_deg, walker, knee_torque_fraction=0.25, omega=3.0,
                 window=0.25, shape_weight=1e-3):
        self.base = base
        self.amplitudes = [float(a) for a in amplitudes_deg]
        self.walker = walker
        self.omega = float(omega)
        self.window = float(window)
        self.shape_weight = float(shape_weight)
        femur, tibia, _, limit, mass = walker
        budget = knee_torque_fraction * limit
        flexions = np.radians(np.linspace(0.0, 60.0, 601))
        torques = np.array([static_knee_torque(f, femur, tibia, mass) for f in flexions])
        self.max_stance = float(np.degrees(flexions[torques <= budget].max()))
        self.evaluations = 0

    def geometries(self):
        """Return the two geometries clearance is measured in."""
        femur, tibia, bias = self.walker[:3]
        return (('paper', DEFAULT_MODEL), ('walker', femur, tibia, bias))

    def metrics(self, d, swing, stance):
        """
        Return {(kind, A_h): value} for the knee numbers d, S, s [deg].

        Kinds: ``'paper'`` and ``'walker'`` the clearances [m], ``'ceiling'`` the walker's
        speed ceiling (see :func:`speed_ceiling`).
        """
        network = network_from_dict(preset_dict(self.base, d, swing, stance))
        femur, tibia, bias = self.walker[:3]
        out = {}
        for amplitude in self.amplitudes:
            cycle = limit_cycle(network, amplitude, self.omega)
            for geometry in self.geometries():
                out[(geometry[0], amplitude)] = clearance(*cycle, geometry, self.window)
            out[('ceiling', amplitude)] = speed_ceiling(*cycle, femur, tibia, bias)
        self.evaluations += 1
        return out

    def score(self, x):
        """
        Return the search's score of (d, S, s) [deg] (higher is better).

        The worst walker speed ceiling over the amplitudes (capped at 1: beyond, the foot
        lands after the hip's extreme and drops), minus 5 per metre of clearance missing
        from the 1 cm wanted in the swing interior (either geometry), minus the shape
        penalty.
        """
        d, swing, stance = x
        if not (0.0 <= d <= 10.0 and 30.0 <= swing <= 110.0 and d <= stance <= self.max_stance):
            return -1.0
        try:
            metrics = self.metrics(d, swing, stance)
        except ConfigError:
            return -1.0
        worst = min(v for k, v in metrics.items() if k[0] != 'ceiling')
        ceiling = min(min(v, 1.0) for k, v in metrics.items() if k[0] == 'ceiling')
        distance = float(np.abs(np.subtract(x, PAPER_SHAPE)).sum())
        return ceiling + 5.0 * min(0.0, worst - MIN_CLEARANCE) - self.shape_weight * distance

    def run(self, log=print):
        """Grid then Nelder-Mead; return (d, S, s)."""
        from scipy.optimize import minimize
        best, best_x = -math.inf, None
        for d in (0.0, 2.0, 4.0):
            for swing in (50.0, 65.0, 80.0, 95.0):
                for stance in sorted({d, 0.5 * (d + self.max_stance), self.max_stance}):
                    value = self.score((d, swing, stance))
                    if value > best:
                        best, best_x = value, (d, swing, stance)
        log(f'grid: best {best:.4f} at d, S, s = {best_x}')
        result = minimize(lambda x: -self.score(x), best_x, method='Nelder-Mead',
                          options={'xatol': 0.2, 'fatol': 1e-5, 'maxiter': 80,
                                   'initial_simplex': np.array(best_x) + np.array(
                                       [[0, 0, 0], [1.5, 0, 0], [0, 6, 0], [0, 0, -2]])})
        x = tuple(round(float(v), 1) for v in result.x)
        log(f'nelder-mead: {-result.fun:.4f} at d, S, s = {x} '
            f'({self.evaluations} evaluations)')
        return x


HEADER = """\
# The WALKING preset: the paper's network (config/hip_knee.yaml) with knee sets that let the
# swing foot clear the ground on the paper's legs and on dm_control's walker. Written by
#   cpg_sim walk-preset {args}
# (cpg_gait/walker/walk_preset.py): the search over the knee flexion at double support d, the swing
# knee's peak S and the stance knee's peak s, scored on the simulated limit cycle at
# omega = {omega:g} rad/s for A_h in {amps} deg. Paper: d, S, s = 3, 61, 23 deg; here
# {d:g}, {S:g}, {s:g} deg. The stance knee is capped at {cap:.1f} deg (static torque within
# {fraction:g} of the walker's {limit:g} N*m knee). The walker's thigh pair is biased
# {bias:.1f} deg forward ({bias_source}).
# Per A_h: lowest mid-swing clearance [mm] in the paper's kinematics / the walker's, and the
# walker's kinematic speed ceiling (fraction of step length x omega / pi):
{table}
"""


def _flow(value):
    text = yaml.safe_dump(value, default_flow_style=True, width=1000, sort_keys=False)
    return text.replace('\n...\n', '').strip()  # a bare scalar ends its document


def _network_text(data):
    """Return a network mapping as YAML laid out like ``config/hip_knee.yaml``."""
    lines = [f'{key}: {_flow(data[key])}' for key in ('unit', 'omega', 'hip')]
    lines.append('oscillators:')
    lines += [f'  - {_flow(osc)}' for osc in data['oscillators']]
    for key in ('same_frequency_coupling', 'cross_frequency_coupling'):
        lines.append(f'{key}:')
        lines += [f'  - {_flow(row)}' for row in data[key]]
    return '\n'.join(lines) + '\n'


def write_preset(path, base, x, search, clearances, args_text, fraction,
                 bias_source='robot map lean - controller torso pitch'):
    """Write the preset YAML with a header saying how it was found."""
    d, swing, stance = x
    data = preset_dict(base, d, swing, stance)
    rows = '\n'.join(
        f'#   {a:4g} deg: {1e3 * clearances[("paper", a)]:6.1f} / '
        f'{1e3 * clearances[("walker", a)]:6.1f} mm, ceiling {clearances[("ceiling", a)]:.2f}'
        for a in search.amplitudes)
    text = HEADER.format(args=args_text, omega=search.omega,
                         amps=', '.join(f'{a:g}' for a in search.amplitudes), d=d, S=swing,
                         s=stance, cap=search.max_stance, fraction=fraction,
                         limit=search.walker[3], bias=math.degrees(search.walker[2]),
                         bias_source=bias_source, table=rows)
    body = _network_text(data)
    Path(path).write_text(text + body)


def default_base():
    """Return the parsed paper preset ``config/hip_knee.yaml``."""
    return yaml.safe_load((config_dir() / 'hip_knee.yaml').read_text())


def thigh_bias(robot, controller):
    """Return the walker's thigh bias λ [rad]: the robot map's hip lean less the torso pitch."""
    lean = float(robot.offset[list(robot.joint_names).index('right_hip')])
    return lean - controller.torso_pitch


def walker_parameters(robot, controller, model):
    """
    Return (femur, tibia, bias λ [rad], knee torque limit [N·m], mass above a knee [kg]).

    From the robot map (thigh, shank, the hips' lean), the controller (torso pitch) and the
    MuJoCo model (the knee's gear × control range, the body masses).
    """
    knee = model.actuator('right_knee')
    limit = float(model.actuator_gear[knee.id, 0] * model.actuator_ctrlrange[knee.id, 1])
    mass = float(model.body_mass.sum() - model.body('right_leg').mass[0]
                 - model.body('right_foot').mass[0])
    return (robot.leg_model.femur, robot.leg_model.tibia, thigh_bias(robot, controller),
            limit, mass)


def _walker_parts():
    """Return the robot map ``walker``, the controller and the MuJoCo model (walker extra)."""
    from cpg_gait.robot.robot_map import load_robot_map
    from cpg_gait.walker.body import load_controller, load_model
    return load_robot_map('walker_boom'), load_controller(), load_model()


def search_preset(output, omega=3.0, amplitudes_deg=(20, 25, 30, 35, 40, 45, 50),
                  knee_torque_fraction=0.25, log=print, thigh_bias_deg=None):
    """
    Run the search and write the walking preset to ``output``; return (d, S, s), metrics.

    Needs the walker extra (MuJoCo): the walker's numbers come from its model.
    ``thigh_bias_deg`` replaces the bias λ of the robot map and the controller (None: theirs).
    """
    base = default_base()
    walker = walker_parameters(*_walker_parts())
    if thigh_bias_deg is not None:
        walker = (walker[0], walker[1], math.radians(thigh_bias_deg), *walker[3:])
    search = PresetSearch(base, amplitudes_deg, walker, knee_torque_fraction, omega)
    log(f'walker: thigh {walker[0]} m, shank {walker[1]} m, thigh bias '
        f'{math.degrees(walker[2]):.1f} deg, knee limit {walker[3]:g} N*m, '
        f'{walker[4]:.2f} kg above the knee; stance knee cap {search.max_stance:.1f} deg')
    paper = search.metrics(*PAPER_SHAPE)
    log('paper (stance knee beyond the cap): worst clearance '
        f'{1e3 * min(v for k, v in paper.items() if k[0] != "ceiling"):.1f} mm, ceiling '
        f'{min(v for k, v in paper.items() if k[0] == "ceiling"):.2f}')
    x = search.run(log)
    metrics = search.metrics(*x)
    args = (f'--omega {omega:g} --amplitudes {" ".join(f"{a:g}" for a in amplitudes_deg)} '
            f'--knee-torque-fraction {knee_torque_fraction:g}')
    if thigh_bias_deg is not None:
        args += f' --thigh-bias-deg {thigh_bias_deg:g}'
    source = ('robot map lean - controller torso pitch' if thigh_bias_deg is None
              else 'given; the controller now holds lean - pitch = '
              f'{math.degrees(walker_parameters(*_walker_parts())[2]):g} deg')
    write_preset(output, base, x, search, metrics, args, knee_torque_fraction, source)
    return x, metrics
