"""
Figures of the paper's results (Figs 10-16) and of a perturbation, drawn from the core.

:func:`make_figures` runs :class:`~cpg_gait.core.pattern_generator.PatternGenerator` on the paper's
preset (``config/hip_knee.yaml``, degrees) and writes PNG files:

* ``fig10_angles.png``: θ3, θ9, θ12 against time from rest, the growth to the limit cycle;
* ``fig11_phase.png``: the limit cycles in the phase plane (θ, θ̇), one panel per joint;
* ``fig12_gait_50.png``, ``fig13_gait_40.png``, ``fig14_gait_30.png``: stick-figure gaits
  over one hip cycle for A_h = 50, 40 and 30 degrees;
* ``fig15_hip_frequency.png``, ``fig16_knee_frequency.png``: the hip and the knees while ω
  changes from 1 to 2 rad/s;
* ``perturbation_recovery.png``: a kick on knee θ3 with the coupling of Table 1 and with every
  coupling set to 0;
* ``walk_stand_reset.png``: the walking skill (:class:`~cpg_gait.robot.skill.GaitSkill`): a stop
  into the standing posture, a start back into the gait, and a touchdown of leg B that resets
  the phase, with the gait phase φ9 beside the same run without the touchdown.

Matplotlib is imported with the Agg backend inside :func:`make_figures`, so importing this
module costs nothing and needs no display.
"""

import math
from pathlib import Path

from cpg_gait.core.analysis import amplitude_recovery
from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.analysis import recovery_time
from cpg_gait.core.kinematics import DEFAULT_MODEL
from cpg_gait.core.kinematics import measured_step_lengths
from cpg_gait.core.kinematics import step_length
from cpg_gait.core.kinematics import walk
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.phase_reset import PhaseReset
from cpg_gait.core.simulation import simulate
from cpg_gait.robot.skill import GaitSkill
import numpy as np

#: Resolution of every figure [dots per inch].
DPI = 110
#: Sampling interval of the figures' trajectories [s].
SAMPLE_DT = 0.01
#: Integration step of the figures' runs [s]: the node's default.
STEP = 1e-3
#: One colour per joint, in the network's order (θ3, θ9, θ12).
COLORS = ('tab:blue', 'tab:green', 'tab:red')
#: Axis labels of the joints, in the network's order.
LABELS = (r'knee $\theta_3$', r'hip $\theta_9$', r'knee $\theta_{12}$')
#: Paper step lengths of Figs 12-14 [m] by hip amplitude [deg].
PAPER_STEP = {50: 0.63, 40: 0.50, 30: 0.38}
#: File names written by :func:`make_figures`, in order.
FIGURE_NAMES = (
    'fig10_angles.png', 'fig11_phase.png', 'fig12_gait_50.png', 'fig13_gait_40.png',
    'fig14_gait_30.png', 'fig15_hip_frequency.png', 'fig16_knee_frequency.png',
    'perturbation_recovery.png', 'walk_stand_reset.png')
KICK_CYCLES = 10.3  # the perturbation's time in hip periods 2π/ω
KICK_SIZE = 0.35  # rad/s added to θ̇3
TOLERANCE = 0.05  # recovery: half-cycle amplitudes within 5 % of the unperturbed run's
#: The skill figure's run: ω [rad/s], stop and start times [s], and how early the touchdown
#: comes [rad of hip phase].
SKILL_OMEGA = 2.0
SKILL_STOP, SKILL_START = 4.0, 9.0
SKILL_TOUCHDOWN_EARLY = 0.6


def _sample(gen, duration, dt=SAMPLE_DT, events=()):
    """Run ``gen`` from t = 0 and return (t, theta, dtheta) sampled every ``dt`` seconds."""
    traj = simulate(gen, duration, sample=dt, events=events)
    return traj.t, traj.theta, traj.dtheta


def _rest_run(net, step, duration=150.0):
    """Return (t, θ, θ̇) of the network started at rest, ω = 1 rad/s."""
    return _sample(PatternGenerator(net, omega=1.0, start='rest', dt=step), duration)


def _angles_figure(plt, t, theta, path):
    """Fig 10: the angles against time from rest, and the last two cycles."""
    size = theta.shape[1]
    fig, (ax_all, ax_end) = plt.subplots(
        1, 2, figsize=(13, 5), gridspec_kw={'width_ratios': (2.2, 1)})
    for j in range(size):
        ax_all.plot(t, theta[:, j], color=COLORS[j], lw=1.0, label=LABELS[j])
    ax_all.set_title('Transient from rest (all angles and velocities 0) to the limit cycle')
    ax_all.set_xlim(t[0], t[-1])
    last = t >= t[-1] - 2 * 2 * math.pi
    for j in range(size):
        ax_end.plot(t[last], theta[last, j], color=COLORS[j], lw=1.6, label=LABELS[j])
    ax_end.set_title('Last 2 hip cycles (period 2π/ω ≈ 6.28 s)')
    ax_end.set_xlim(t[last][0], t[-1])
    for ax in (ax_all, ax_end):
        ax.set_xlabel('time t [s]')
        ax.set_ylabel('angle [deg]')
        ax.grid(True, alpha=0.4)
        ax.axhline(0.0, color='k', lw=0.6)
        ax.set_ylim(-70, 85)
    ax_all.legend(loc='upper center', ncol=3, framealpha=0.9)
    fig.suptitle(r'Fig. 10: $\theta_3$, $\theta_9$, $\theta_{12}$ against time '
                 r'($\omega$ = 1 rad/s, $A_h$ = 50°, Tables 1 and 2)', fontsize=13)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _phase_figure(plt, t, theta, dtheta, path):
    """Fig 11: the limit cycles in the phase plane, the transient from rest in grey."""
    period = 2 * math.pi
    settled = t >= t[-1] - 2 * period
    fig, axes = plt.subplots(1, theta.shape[1], figsize=(14, 4.8))
    for j, ax in enumerate(axes):
        ax.plot(theta[:, j], dtheta[:, j], color='0.75', lw=0.5)
        ax.plot(theta[settled, j], dtheta[settled, j], color=COLORS[j], lw=2.0)
        ax.plot(theta[0, j], dtheta[0, j], 'ko', ms=5)
        ax.set_title(LABELS[j])
        ax.set_xlabel(r'$\theta$ [deg]')
        ax.set_ylabel(r'$\dot\theta$ [deg/s]')
        ax.grid(True, alpha=0.4)
    handles = [plt.Line2D([], [], color='0.75', lw=1.0),
               plt.Line2D([], [], color='k', lw=2.0),
               plt.Line2D([], [], color='k', ls='none', marker='o', ms=5)]
    fig.legend(handles, [f'transient from rest, 0 ≤ t ≤ {t[-1]:.0f} s',
                         f'limit cycle (last 2 hip cycles, t ≥ {t[settled][0]:.0f} s)',
                         'start (θ = 0, θ̇ = 0)'],
               loc='lower center', ncol=3, framealpha=0.9)
    fig.suptitle(r'Fig. 11: trajectories in the phase space, stable limit cycles '
                 r'($\omega$ = 1 rad/s, $A_h$ = 50°)', fontsize=13)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _one_hip_cycle(net, hip_amplitude, step, omega=1.0):
    """Return (t, θ, θ̇) [s, deg, deg/s] of one hip cycle, hip maximum to hip maximum."""
    gen = PatternGenerator(net, omega=omega, hip_amplitude=hip_amplitude, start='limit-cycle',
                           dt=step)
    period = 2 * math.pi / omega
    t, theta, dtheta = _sample(gen, 6 * period, dt=SAMPLE_DT / 4)
    table = cycle_table(t, theta, dtheta, hip=net.hip)
    start, length = table['start'][-2], table['period'][-2]
    keep = (t >= start) & (t <= start + length)
    return t[keep], theta[keep], dtheta[keep]


def _gait_figure(plt, net, hip_amplitude, path, step, figures=13):
    """Figs 12-14: stick figures of one hip cycle (two steps) at the hip amplitude A_h."""
    t, theta, _ = _one_hip_cycle(net, hip_amplitude, step)
    rad = np.radians(theta)
    points = walk(t, rad[:, 0], rad[:, 1], rad[:, 2], stance='hip')
    expected = step_length(math.radians(hip_amplitude))
    simulated = measured_step_lengths(rad[:, 0], rad[:, 1], rad[:, 2])
    left = min(points.toe_a[:, 0].min(), points.ankle_a[:, 0].min(),
               points.ankle_b[:, 0].min()) - 0.1
    right = max(points.toe_a[:, 0].max(), points.toe_b[:, 0].max()) + 0.1
    bottom, top = -0.17, DEFAULT_MODEL.femur + DEFAULT_MODEL.tibia + 0.12
    scale = 5.0  # inches per metre, the same in Figs 12-14
    fig, ax = plt.subplots(figsize=(scale * (right - left) + 1.3, scale * (top - bottom) + 1.5))
    ax.axhline(0.0, color='saddlebrown', lw=2.0, zorder=1)
    ax.fill_between([-1.0, 3.0], -0.2, 0.0, color='tan', alpha=0.35, zorder=0)
    ax.plot(points.hip[:, 0], points.hip[:, 1], color='0.5', lw=0.8, ls=':',
            label='hip path')
    ax.plot(points.ankle_a[:, 0], points.ankle_a[:, 1], color=COLORS[0], lw=0.7, alpha=0.6,
            ls='--', label=r'ankle paths')
    ax.plot(points.ankle_b[:, 0], points.ankle_b[:, 1], color=COLORS[2], lw=0.7, alpha=0.6,
            ls='--')
    index = np.linspace(0, t.size - 1, figures).round().astype(int)
    for count, k in enumerate(index):
        double = count in (0, (figures - 1) // 2, figures - 1)
        width = 2.4 if double else 1.4
        for leg, color, name in (('a', COLORS[0], r'leg A (knee $\theta_3$)'),
                                 ('b', COLORS[2], r'leg B (knee $\theta_{12}$)')):
            chain = [points.hip[k], getattr(points, 'knee_' + leg)[k],
                     getattr(points, 'ankle_' + leg)[k], getattr(points, 'toe_' + leg)[k]]
            xy = np.array(chain)
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=width, alpha=1.0 if double else 0.6,
                    solid_capstyle='round', label=name if count == 0 else None)
        ax.plot(*points.hip[k], 'o', color='k', ms=4 if not double else 6, zorder=5)
    x_a, x_b = points.ankle_a[0, 0], points.ankle_b[0, 0]
    y_mark = -0.08
    ax.annotate('', xy=(x_b, y_mark), xytext=(x_a, y_mark),
                arrowprops={'arrowstyle': '<->', 'color': 'k', 'lw': 1.2})
    ax.text(0.5 * (x_a + x_b), y_mark - 0.015, f'step {abs(x_b - x_a):.2f} m',
            ha='center', va='top', fontsize=9)
    dip = (np.minimum(points.ankle_a[:, 1], points.ankle_b[:, 1])).min()
    ax.text(left + 0.02, bottom + 0.01,
            f'The swing ankle dips to {-100 * dip:.1f} cm below the stance ankle: the paper '
            'model has no ankle\n(its future work) and its knee sets do not lift the swing '
            'foot; the foot is rigid at 90° to the shank.', fontsize=7.5, va='bottom',
            color='0.25')
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    ax.set_aspect('equal')
    ax.set_xlabel('x (forward) [m]')
    ax.set_ylabel('y (up) [m]')
    ax.grid(True, alpha=0.35)
    ax.legend(loc='upper center', fontsize=8, ncol=4, framealpha=0.9)
    paper = PAPER_STEP.get(int(round(hip_amplitude)))
    paper_text = f', paper {paper:.2f} m' if paper is not None else ''
    number = {50: 12, 40: 13, 30: 14}.get(int(round(hip_amplitude)))
    prefix = f'Fig. {number}: g' if number is not None else 'G'
    ax.set_title(
        f'{prefix}ait for $A_h$ = {hip_amplitude:.0f}°: step length {expected:.2f} m'
        f'{paper_text}\n(simulated double supports: {np.mean(simulated):.2f} m); '
        f'one hip cycle of {t[-1] - t[0]:.2f} s = two steps,\n{figures} instants, '
        f'bold at double support; ground at the stance ankle')
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return expected, simulated


def _frequency_run(net, step, t_change=30.0, duration=60.0):
    gen = PatternGenerator(net, omega=1.0, start='limit-cycle', dt=step)
    events = [(t_change, lambda g: g.set_target(omega=2.0))]
    t, theta, dtheta = _sample(gen, duration, events=events)
    return t, theta, dtheta, gen.transition_time


def _mark_change(ax, t_change, ramp):
    ax.axvline(t_change, color='k', ls='--', lw=1.2, label=r'$\omega$: 1 → 2 rad/s')
    ax.axvspan(t_change, t_change + ramp, color='0.6', alpha=0.3,
               label=f'ramp ({ramp:.0f} s)')


def _frequency_plot(plt, t, theta, joints, change, ylim, ncol, path, title):
    """Plot the ``joints`` of a run against time with the change of ω marked."""
    fig, ax = plt.subplots(figsize=(12, 4.6))
    for j in joints:
        ax.plot(t, theta[:, j], color=COLORS[j], lw=1.3, label=LABELS[j])
    _mark_change(ax, *change)
    ax.set_xlabel('time t [s]')
    ax.set_ylabel('angle [deg]')
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(*ylim)
    ax.grid(True, alpha=0.4)
    ax.legend(loc='upper left', ncol=ncol, framealpha=0.9)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _frequency_figures(plt, net, hip_path, knee_path, step, t_change=30.0):
    """Figs 15 and 16: the hip and the knees while ω changes from 1 to 2 rad/s."""
    t, theta, dtheta, ramp = _frequency_run(net, step, t_change)
    table = cycle_table(t, theta, dtheta, hip=net.hip)
    before = table['period'][table['start'] + table['period'] < t_change]
    after = table['period'][table['start'] > t_change + ramp]
    periods = (f'measured hip period {before.mean():.3f} s before, '
               f'{after.mean():.3f} s after')
    knees = [j for j in range(net.size) if j != net.hip]
    _frequency_plot(plt, t, theta, [net.hip], (t_change, ramp), (-65, 75), 3, hip_path,
                    f'Fig. 15: hip behaviour with a change of the gait frequency at '
                    f't = {t_change:.0f} s\n({periods})')
    _frequency_plot(plt, t, theta, knees, (t_change, ramp), (-75, 90), 4, knee_path,
                    f'Fig. 16: knee behaviour with a change of the gait frequency at '
                    f't = {t_change:.0f} s\n(knees at 2ω: {periods})')
    return before.mean(), after.mean()


def _kick_runs(net, step, cycles=40.0, omega=1.0):
    """Return t, the unperturbed and the kicked (θ, θ̇) of ``net`` and the kick time."""
    period = 2 * math.pi / omega
    t_kick = KICK_CYCLES * period
    runs = []
    for events in ((), [(t_kick, lambda g: g.perturb(net.index(3), 0.0, KICK_SIZE, unit='rad'))]):
        gen = PatternGenerator(net, omega=omega, start='limit-cycle', dt=step)
        t, theta, dtheta = _sample(gen, cycles * period, events=events)
        runs.append((theta, dtheta))
    return t, runs[0], runs[1], t_kick


def _recovery_text(seconds, period, span):
    """Return 'after 1.7 cycles' or 'not within 29.7 cycles' for a recovery time [s]."""
    if math.isinf(seconds):
        return f'not within the {span / period:.1f} cycles shown'
    return f'after {seconds / period:.1f} cycles'


def _perturbation_figure(plt, net, path, step, cycles=40.0):
    """Kick θ̇3 by 0.35 rad/s with Table 1's coupling and without coupling."""
    period = 2 * math.pi
    fig, axes = plt.subplots(2, 1, figsize=(12, 8.5), sharex=True)
    results = {}
    for ax, scale, name in ((axes[0], 1.0, 'Table 1 coupling'),
                            (axes[1], 0.0, 'every coupling × 0 (uncoupled)')):
        network = net.with_coupling_scale(scale)
        t, calm, kicked, t_kick = _kick_runs(network, step, cycles)
        rec = amplitude_recovery(t, kicked, calm, t_kick, hip=net.hip)
        amp = (calm[0].max(axis=0) - calm[0].min(axis=0)) / 2.0
        pointwise = recovery_time(t, kicked[0], calm[0], amp, t_kick, TOLERANCE)
        results[scale] = (rec / period, pointwise / period)
        deviation = kicked[0] - calm[0]
        for j in range(net.size):
            ax.plot(t / period, deviation[:, j], color=COLORS[j], lw=1.0, label=LABELS[j])
        ax.axvline(t_kick / period, color='k', ls='--', lw=1.2,
                   label=r'kick: $\dot\theta_3$ += 0.35 rad/s')
        ax.axvspan(t_kick / period, (t_kick + min(rec, t[-1] - t_kick)) / period,
                   color='orange', alpha=0.25,
                   label=f'half-cycle amplitudes off by > {TOLERANCE:.0%}')
        span = t[-1] - t_kick
        ax.set_title(f'{name}: amplitudes recovered {_recovery_text(rec, period, span)}\n'
                     f'(trajectory back within {TOLERANCE:.0%} of the amplitude '
                     f'{_recovery_text(pointwise, period, span)})', fontsize=11)
        ax.set_ylabel('perturbed − unperturbed [deg]')
        ax.set_ylim(-12.5, 12.5)
        ax.grid(True, alpha=0.4)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='lower center', ncol=5, framealpha=0.9)
    axes[1].set_xlabel(r'time [hip cycles $2\pi/\omega$], $\omega$ = 1 rad/s')
    axes[1].set_xlim(KICK_CYCLES - 2.3, cycles)
    fig.suptitle(f'Knee kick at t = {KICK_CYCLES} · 2π s: deviation from the unperturbed run '
                 f'of the same network\n(amplitudes recovered: every half-cycle amplitude of '
                 f'every joint within {TOLERANCE:.0%} of the unperturbed run, cycle by cycle)',
                 fontsize=12)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return results


def _pyplot():
    """Return matplotlib's pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


#: Trace names of the paper's oscillators, by network name.
TRACE_NAMES = {'theta3': 'knee θ3', 'theta9': 'hip θ9', 'theta12': 'knee θ12'}
#: Line style of each kind of event mark of :func:`plot_trajectory`.
EVENT_STYLES = {'at': ('0.35', '--'), 'touchdown': ('tab:purple', ':'), 'perturb': ('k', '-.')}
EVENT_WORDS = {'at': 'change (--at)', 'touchdown': 'touchdown (--touchdown)',
               'perturb': 'kick (--perturb)'}


def plot_trajectory(traj, path, title=None, events=()):
    """
    Write a PNG of every angle of a :class:`~cpg_gait.core.simulation.Trajectory` against time.

    The angles are drawn in degrees whatever the trajectory's unit, each named by its joint
    (knee θ3, hip θ9, knee θ12 for the paper's network). ``events`` are ``(t, kind, text)``
    with ``kind`` one of ``at``, ``touchdown``, ``perturb``: each is a vertical line at ``t``
    labelled ``text`` above the axes. The legend sits right of the axes, off the data.
    Returns what was drawn: ``{'title', 'traces', 'events', 'legend_outside'}``. Raises
    OSError when the file cannot be written.
    """
    plt = _pyplot()
    traj = traj.in_unit('deg')
    title = title or 'Joint references of the pattern generator'
    fig, ax = plt.subplots(figsize=(11, 4.4), dpi=DPI)
    traces, marks = [], []
    try:
        for k, name in enumerate(traj.names):
            label = TRACE_NAMES.get(name, name)
            color = COLORS[k] if len(traj.names) == len(COLORS) else None
            ax.plot(traj.t, traj.theta[:, k], label=label, color=color, lw=1.2)
            traces.append(label)
        kinds = set()
        for t_event, kind, text in sorted(events, key=lambda e: e[0]):
            color, style = EVENT_STYLES[kind]
            ax.axvline(t_event, color=color, ls=style, lw=1.1,
                       label=None if kind in kinds else EVENT_WORDS[kind])
            kinds.add(kind)
            ax.text(t_event, 1.01, text, transform=ax.get_xaxis_transform(), rotation=45,
                    ha='left', va='bottom', fontsize=8, color=color)
            marks.append((t_event, text))
        ax.set_xlim(traj.t[0], traj.t[-1])
        ax.set(xlabel='time [s]', ylabel='angle [deg]')
        ax.set_title(title, pad=46 if marks else 6)
        ax.grid(True, alpha=0.3)
        legend = ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=9,
                           borderaxespad=0.0)
        fig.tight_layout()
        fig.savefig(path)
        fig.canvas.draw()
        outside = legend.get_window_extent().x0 >= ax.get_window_extent().x1
    finally:
        plt.close(fig)
    return {'title': title, 'traces': traces, 'events': marks, 'legend_outside': outside}


def skill_runs(net, duration=20.0, step=STEP):
    """
    Return the skill figure's runs: t, the output with and without the touchdown, the phases.

    Walking at ``SKILL_OMEGA``, ``~/walk false`` at ``SKILL_STOP``, ``true`` at
    ``SKILL_START``, then a touchdown of leg B ``SKILL_TOUCHDOWN_EARLY`` rad before the hip
    phase 0 about two hip cycles later (gain 1). Returns (t, theta_reset, theta_plain,
    phase_reset, phase_plain, t_touchdown), angles in the network's unit.
    """
    period = 2 * math.pi / SKILL_OMEGA
    cycles = math.ceil((SKILL_START + 1.5 * period) / period)
    t_touchdown = cycles * period - SKILL_TOUCHDOWN_EARLY / SKILL_OMEGA
    runs = []
    for touchdown in (True, False):
        skill = GaitSkill(PatternGenerator(net, omega=SKILL_OMEGA, dt=step),
                          phase_reset=PhaseReset(gain=1.0))
        events = [(SKILL_STOP, lambda s: s.walk(False)), (SKILL_START, lambda s: s.walk(True))]
        if touchdown:
            events.append((t_touchdown, lambda s: s.touchdown('leg_b')))
        phases = []   # gait_phase as the node publishes it: the oscillators never stop
        events += [(k * SAMPLE_DT, lambda s: phases.append(s.phase))
                   for k in range(int(round(duration / SAMPLE_DT)) + 1)]
        traj = simulate(skill, duration, sample=SAMPLE_DT, events=events)
        runs.append((traj.theta, np.array(phases[:len(traj.t)])))
    return traj.t, runs[0][0], runs[1][0], runs[0][1], runs[1][1], t_touchdown


def _skill_figure(plt, net, path, step):
    """Draw a stop, a start and a phase reset of the walking skill."""
    t, theta, plain, phase, phase_plain, t_touchdown = skill_runs(net, step=step)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(14, 7), sharex=True,
                                      gridspec_kw={'height_ratios': [3, 2]})
    for j in range(net.size):
        top.plot(t, theta[:, j], color=COLORS[j], lw=1.3, label=LABELS[j])
    top.plot(t, plain[:, net.hip], color=COLORS[net.hip], lw=1.0, ls=':',
             label=r'hip $\theta_9$ without the touchdown')
    bottom.plot(t, phase, color='k', lw=1.3,
                label='gait phase $\\varphi_9$ (the oscillators\nrun on while standing)')
    bottom.plot(t, phase_plain, color='0.5', lw=1.0, ls=':', label='without the touchdown')
    for ax, labelled in ((top, True), (bottom, False)):
        ax.axvline(SKILL_STOP, color='tab:purple', ls='--', lw=1.2,
                   label='~/walk false' if labelled else None)
        ax.axvline(SKILL_START, color='tab:olive', ls='--', lw=1.2,
                   label='~/walk true' if labelled else None)
        ax.axvline(t_touchdown, color='tab:orange', ls='-', lw=1.2,
                   label=f'touchdown of leg B,\n{SKILL_TOUCHDOWN_EARLY} rad early (gain 1)'
                   if labelled else None)
        ax.grid(True, alpha=0.4)
    top.set_ylabel('output angle [deg]')
    top.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    top.set_title(f'Walking skill at ω = {SKILL_OMEGA:g} rad/s: stop into the standing '
                  'posture (hip 0°, knees 3° / −3°), start, phase reset at a touchdown')
    bottom.set_ylabel(r'$\varphi_9$ [rad]')
    bottom.set_xlabel('time t [s]')
    bottom.set_xlim(t[0], t[-1])
    bottom.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    bottom.set_ylim(-0.2, 2 * math.pi + 0.2)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def make_figures(outdir, network=None, step=STEP):
    """
    Write the figures of the paper's results into ``outdir`` and return their paths.

    The files are listed in :data:`FIGURE_NAMES`; ``outdir`` is created if needed. The run
    takes about 10-20 s.

    Parameters
    ----------
    outdir : str or os.PathLike
        Directory for the PNG files.
    network : Network, optional
        The network to draw; the paper's preset (:func:`~cpg_gait.core.network.load_network`) when
        None. It must be in degrees, with the hip as ``network.hip`` and the knees θ3, θ12.
    step : float, optional
        Integration step of every run [s]; a coarser one draws the same figures sooner, within
        the accuracy that step has.

    Returns
    -------
    list of pathlib.Path
        The written files, in the order of :data:`FIGURE_NAMES`.

    """
    plt = _pyplot()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    net = load_network() if network is None else network
    if net.unit != 'deg':
        raise ValueError(f'make_figures draws a network in degrees, got {net.unit!r}')
    paths = [outdir / name for name in FIGURE_NAMES]
    with plt.rc_context({'font.size': 10, 'axes.titlesize': 11}):
        t, theta, dtheta = _rest_run(net, step)
        _angles_figure(plt, t, theta, paths[0])
        _phase_figure(plt, t, theta, dtheta, paths[1])
        for amplitude, path in zip((50.0, 40.0, 30.0), paths[2:5]):
            _gait_figure(plt, net, amplitude, path, step)
        _frequency_figures(plt, net, paths[5], paths[6], step)
        _perturbation_figure(plt, net, paths[7], step)
        _skill_figure(plt, net, paths[8], step)
    return paths


def main(argv=None):
    """Write the figures into the directory given as the only argument (default ``.``)."""
    import sys
    args = sys.argv[1:] if argv is None else argv
    for path in make_figures(args[0] if args else '.'):
        print(path)


if __name__ == '__main__':
    main()
