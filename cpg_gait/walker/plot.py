"""
The picture of a walker run: a strip of its poses and its joint tracking.

Drawn from the simulated states that :func:`cpg_gait.walker.body.run_walk` records (every 10 ms):
the body's points in the plane (torso, knees, ankles, feet) and, per joint, the reference
against the measured angle.
"""

import numpy as np


def plot_walk(result, robot, path, title='', poses=14, window=None):
    """
    Write a PNG of a run: poses along the ground above, right-leg joint tracking below.

    ``poses`` snapshots are spread over the last ``window`` seconds (default: two hip cycles'
    worth of the run's end, at most the whole run). The right leg is leg B (red), the left
    leg A (blue).
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    rec = result.record
    t = rec['t']
    window = window or min(t[-1], 4.0)
    shown = t >= t[-1] - window
    fig, (ax_pose, ax_track) = plt.subplots(2, 1, figsize=(11, 7), dpi=110,
                                            gridspec_kw={'height_ratios': [1.1, 1]})
    idx = np.flatnonzero(shown)
    picks = idx[np.linspace(0, len(idx) - 1, poses).astype(int)]
    colours = plt.cm.viridis(np.linspace(0.1, 0.9, len(picks)))
    for colour, k in zip(colours, picks):
        p = rec['points'][k]
        ax_pose.plot(p[:2, 0], p[:2, 1], color='k', lw=3, alpha=0.7)
        for start, leg_colour in ((2, 'tab:red'), (6, 'tab:blue')):
            leg = np.vstack([p[1], p[start:start + 2], p[start + 2:start + 4]])
            ax_pose.plot(leg[:, 0], leg[:, 1], color=leg_colour, lw=1.5, alpha=0.8)
        ax_pose.plot(p[0, 0], p[0, 1], 'o', color=colour, ms=4)
    ax_pose.axhline(0.0, color='0.4', lw=1)
    ax_pose.set_aspect('equal')
    ax_pose.set(xlabel='x [m]', ylabel='z [m]',
                title=f'{title}: poses over the last {window:.1f} s '
                      f'(right leg = B red, left = A blue)')
    names = robot.joint_names
    for name, colour in zip(('right_hip', 'right_knee', 'right_ankle'),
                            ('tab:red', 'tab:green', 'tab:purple')):
        j = names.index(name)
        ax_track.plot(t[shown], np.degrees(rec['q_ref'][shown, j]), '--', color=colour, lw=1,
                      label=f'{name} reference')
        ax_track.plot(t[shown], np.degrees(rec['q'][shown, j]), color=colour, lw=1.4,
                      label=f'{name} measured (RMS {result.tracking_rms_deg[name]:.1f} deg)')
    loaded = rec['loaded'][shown, 0]
    ax_track.fill_between(t[shown], -160, 110, where=loaded, color='tab:red', alpha=0.07,
                          label='right foot loaded')
    ax_track.set(xlabel='time [s]', ylabel='angle [deg]', ylim=(-160, 110))
    ax_track.grid(True, alpha=0.3)
    ax_track.legend(loc='lower left', fontsize=7, ncol=2)
    fig.tight_layout()
    try:
        fig.savefig(path)
    finally:
        plt.close(fig)
