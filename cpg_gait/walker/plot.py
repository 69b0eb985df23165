"""
The picture of a walker run: a strip of its poses and its joint tracking.

Drawn from the simulated states that :func:`cpg_gait.walker.body.run_walk` records (every 10 ms):
the body's points in the plane (torso, knees, ankles, feet) and, per joint, the reference
against the measured angle. One colour per leg throughout: the right leg (leg B) red, the left
(leg A) blue.
"""

import numpy as np

#: One colour per leg, in every panel: right = leg B, left = leg A.
LEG_COLOURS = {'right': 'tab:red', 'left': 'tab:blue'}
#: A run shorter than this [s] is drawn whole by default.
WHOLE_RUN = 20.0
#: Otherwise the default shows its last seconds, and this much around each push [s].
LAST = 4.0
BEFORE_PUSH, AFTER_PUSH = 1.0, 2.0


def plot_windows(t_end, pushes=(), window=None):
    """
    Return the time spans ``[(a, b), ...]`` a plot of a run of ``t_end`` seconds shows.

    ``window`` ``(a, b)`` is shown as given. By default a run under 20 s is shown whole;
    a longer one shows its last 4 s and, around every push ``(start, force, duration)``,
    1 s before it to 2 s after it, overlapping spans merged, in time order.
    """
    if window is not None:
        return [(float(window[0]), float(window[1]))]
    if t_end < WHOLE_RUN:
        return [(0.0, float(t_end))]
    spans = [(max(0.0, t_end - LAST), float(t_end))]
    spans += [(max(0.0, start - BEFORE_PUSH), min(float(t_end), start + length + AFTER_PUSH))
              for start, _, length in pushes if start < t_end]
    merged = []
    for a, b in sorted(spans):
        if merged and a <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def plot_walk(result, robot, path, title='', poses=14, window=None, pushes=()):
    """
    Write a PNG of a run: poses along the ground above, both legs' joints below.

    The spans shown are :func:`plot_windows` of the run (``window`` = ``(a, b)`` seconds, or
    the default), side by side. Above: ``poses`` snapshots spread over them, the torso's top
    coloured by time (colour bar). Below: hip, knee and ankle of both legs, reference dashed
    and measured solid, pushes shaded, and which foot is loaded. The legend is below the
    axes. Returns ``{'spans', 'legend_outside'}``; raises OSError when the file cannot be
    written.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    rec = result.record
    t = np.asarray(rec['t'])
    spans = plot_windows(t[-1], pushes, window)
    widths = [b - a for a, b in spans]
    rows = ('pose', 'hip', 'knee', 'ankle', 'loaded')
    fig, axes = plt.subplots(
        len(rows), len(spans), figsize=(max(11.0, 3.2 * len(spans) + 7.0), 10.5), dpi=110,
        squeeze=False, sharey='row', layout='constrained',
        gridspec_kw={'height_ratios': [1.5, 1, 1, 1, 0.35], 'width_ratios': widths})
    norm = matplotlib.colors.Normalize(t[0], t[-1])
    names = robot.joint_names
    points = np.asarray(rec['points'])
    q_ref, q = np.degrees(np.asarray(rec['q_ref'])), np.degrees(np.asarray(rec['q']))
    loaded = np.asarray(rec['loaded'], dtype=bool)
    total = sum(widths)
    for col, (a, b) in enumerate(spans):
        shown = (t >= a) & (t <= b)
        idx = np.flatnonzero(shown)
        _poses(axes[0, col], plt, points, t, idx, max(3, int(round(poses * (b - a) / total))),
               norm, (a, b))
        _joints(axes[:, col], col == 0, names, t, shown, (q_ref, q), result)
        ax_load = axes[-1, col]
        for level, (k, side) in enumerate(((0, 'right'), (1, 'left'))):  # k: leg_b, leg_a
            ax_load.fill_between(t[shown], level + 0.1, level + 0.9, where=loaded[shown, k],
                                 color=LEG_COLOURS[side], step='mid', lw=0)
        ax_load.set_yticks([0.5, 1.5], ['right', 'left'])
        ax_load.set_ylim(0, 2)
        ax_load.set_xlabel('time [s]')
        for row in range(1, len(rows)):
            axes[row, col].set_xlim(a, b)
            for start, force, length in pushes:
                if start < b and start + length > a:
                    axes[row, col].axvspan(start, start + length, color='tab:orange',
                                           alpha=0.25, lw=0)
    axes[-1, 0].set_ylabel('loaded', fontsize=9)
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap='viridis'),
                       ax=axes[0, :].tolist(), fraction=0.03, pad=0.01)
    bar.set_label('time of the pose [s]')
    handles = [Line2D([], [], color=LEG_COLOURS['right'], lw=2, label='right leg (leg B)'),
               Line2D([], [], color=LEG_COLOURS['left'], lw=2, label='left leg (leg A)'),
               Line2D([], [], color='k', ls='--', lw=1, label='reference'),
               Line2D([], [], color='k', lw=1.4, label='measured'),
               Patch(color='tab:orange', alpha=0.25, label='push')]
    legend = fig.legend(handles=handles, loc='outside lower center', ncol=len(handles),
                        fontsize=9)
    fig.suptitle(f'{title}: poses (top), joints of both legs, feet loaded (bottom)'
                 if title else 'Walker run: poses, joints of both legs, feet loaded')
    try:
        fig.savefig(path)
        inside = [ax.get_window_extent() for ax in axes.flat]
        box = legend.get_window_extent()
        outside = all(box.y1 <= extent.y0 for extent in inside)
    finally:
        plt.close(fig)
    return {'spans': spans, 'legend_outside': outside}


def _poses(ax_pose, plt, points, t, idx, count, norm, span):
    """Draw ``count`` stick figures of the samples ``idx``, the torso's top coloured by time."""
    for k in idx[np.linspace(0, len(idx) - 1, count).astype(int)]:
        p = points[k]
        ax_pose.plot(p[:2, 0], p[:2, 1], color='k', lw=3, alpha=0.7)
        for start, side in ((2, 'right'), (6, 'left')):
            leg = np.vstack([p[1], p[start:start + 2], p[start + 2:start + 4]])
            ax_pose.plot(leg[:, 0], leg[:, 1], color=LEG_COLOURS[side], lw=1.5, alpha=0.8)
        ax_pose.plot(p[0, 0], p[0, 1], 'o', color=plt.cm.viridis(norm(t[k])), ms=5)
    ax_pose.axhline(0.0, color='0.4', lw=1)
    ax_pose.set_aspect('equal', adjustable='datalim')
    ax_pose.set_title(f'{span[0]:.1f} … {span[1]:.1f} s', fontsize=10)
    ax_pose.set_xlabel('x [m]')


def _joints(column, first, names, t, shown, traces, result):
    """Draw hip, knee and ankle of both legs (reference dashed, measured solid) in a column."""
    q_ref, q = traces
    for row, joint in enumerate(('hip', 'knee', 'ankle'), start=1):
        ax = column[row]
        rms = []
        for side, colour in LEG_COLOURS.items():
            j = names.index(f'{side}_{joint}')
            ax.plot(t[shown], q_ref[shown, j], '--', color=colour, lw=1)
            ax.plot(t[shown], q[shown, j], '-', color=colour, lw=1.4)
            rms.append(f'{side} {result.tracking_rms_deg[names[j]]:.1f}°')
        ax.grid(True, alpha=0.3)
        if first:
            ax.set_ylabel(f'{joint} [deg]')
            ax.set_title(f'{joint}: tracking RMS {", ".join(rms)} (whole run)',
                         fontsize=9, loc='left')
