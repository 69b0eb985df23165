"""
Measurements on sampled trajectories: cycles, amplitudes, offsets, period, recovery.

Every function takes plain arrays (time [s], angles of shape (samples, n)) in whatever unit
they are given, so the same code measures the simulator's CSV, the integrator's state and the
references received over ROS.
"""

import numpy as np


def zero_crossings(t, x, direction):
    """Return the times where x crosses zero upward (+1) or downward (−1), interpolated."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if direction > 0:
        idx = np.nonzero((x[:-1] <= 0) & (x[1:] > 0))[0]
    else:
        idx = np.nonzero((x[:-1] >= 0) & (x[1:] < 0))[0]
    frac = x[idx] / (x[idx] - x[idx + 1])
    return t[idx] + frac * (t[idx + 1] - t[idx])


def hip_cycles(t, hip_velocity):
    """Return the hip cycle boundaries: times of hip maxima (θ̇9 crossing zero downward)."""
    return zero_crossings(t, hip_velocity, -1)


def cycle_table(t, theta, dtheta, hip=1):
    """
    Measure each complete hip cycle of a trajectory.

    A cycle runs from one hip maximum to the next; its first half ends at the hip minimum in
    between (Table 2's rows). For every cycle the result holds its start time, its period,
    and for each oscillator and half the amplitude (max − min)/2 and offset (max + min)/2.

    Returns
    -------
    dict of arrays: ``start`` (c,), ``period`` (c,), ``amplitude`` and ``offset``
    (c, 2, n), ``hip_amplitude`` (c,) — half the hip's peak-to-peak over the cycle.

    """
    t = np.asarray(t, float)
    theta = np.asarray(theta, float)
    maxima = hip_cycles(t, dtheta[:, hip])
    minima = zero_crossings(t, dtheta[:, hip], +1)
    starts, periods, amps, offs, hip_amp = [], [], [], [], []
    for a, b in zip(maxima[:-1], maxima[1:]):
        mids = minima[(minima > a) & (minima < b)]
        if mids.size != 1:
            continue
        mid = mids[0]
        row_amp, row_off = [], []
        for lo, hi in ((a, mid), (mid, b)):
            seg = theta[(t >= lo) & (t <= hi)]
            if seg.shape[0] < 3:
                break
            top, bottom = seg.max(axis=0), seg.min(axis=0)
            row_amp.append((top - bottom) / 2.0)
            row_off.append((top + bottom) / 2.0)
        if len(row_amp) != 2:
            continue
        whole = theta[(t >= a) & (t <= b), hip]
        starts.append(a)
        periods.append(b - a)
        amps.append(row_amp)
        offs.append(row_off)
        hip_amp.append((whole.max() - whole.min()) / 2.0)
    return {'start': np.array(starts), 'period': np.array(periods),
            'amplitude': np.array(amps), 'offset': np.array(offs),
            'hip_amplitude': np.array(hip_amp)}


def turning_points(x):
    """
    Return the sample indices of the interior extrema of a sampled signal (no velocity needed).

    An extremum is where the sign of the sample-to-sample change flips (zero changes are
    skipped, so a flat top yields its first sample). The first and last samples are never
    returned.

    Parameters
    ----------
    x : array_like
        1-D samples, e.g. of θ9 (any unit).

    Returns
    -------
    numpy.ndarray
        Increasing int indices.

    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError('the samples must be 1-D')
    change = np.diff(x)
    moving = np.flatnonzero(change)
    sign = np.sign(change[moving])
    flips = np.flatnonzero(sign[1:] != sign[:-1])
    return moving[flips] + 1


def hip_extrema(t, theta_hip, dtheta_hip):
    """
    Return (times, values) of θ9 at every hip extremum, where θ̇9 changes sign.

    Times and values are interpolated linearly between the samples around each sign change
    of the velocity; values keep their sign (a maximum is positive on the preset).
    """
    t = np.asarray(t, float)
    idx = np.nonzero(np.sign(dtheta_hip[:-1]) * np.sign(dtheta_hip[1:]) < 0)[0]
    frac = dtheta_hip[idx] / (dtheta_hip[idx] - dtheta_hip[idx + 1])
    times = t[idx] + frac * (t[idx + 1] - t[idx])
    values = theta_hip[idx] + frac * (theta_hip[idx + 1] - theta_hip[idx])
    return times, values


def recovery_time(t, perturbed, reference, amplitude, t_kick, tolerance=0.05):
    """
    Return how long after ``t_kick`` every joint stays within tolerance·amplitude.

    ``perturbed`` and ``reference`` are (samples, n) trajectories on the same times and
    ``amplitude`` the (n,) amplitudes of the reference run. The result is the time from the
    kick to the last sample where any |perturbed − reference| exceeds its bound (0 if never;
    ``inf`` if it still does at the end).
    """
    t = np.asarray(t, float)
    bound = tolerance * np.asarray(amplitude, float)
    outside = np.any(np.abs(np.asarray(perturbed) - np.asarray(reference)) > bound, axis=1)
    outside &= t >= t_kick
    if not outside.any():
        return 0.0
    last = np.nonzero(outside)[0][-1]
    if last == len(t) - 1:
        return float('inf')
    return float(t[last + 1] - t_kick)


def _matching_cycles(table, reference):
    """Return, for each cycle of ``table``, the index of ``reference``'s nearest-start cycle."""
    starts = reference['start']
    index = np.searchsorted(starts, table['start'])
    index = np.clip(index, 1, starts.size - 1)
    left = table['start'] - starts[index - 1] < starts[index] - table['start']
    return np.where(left, index - 1, index)


def amplitude_recovery(t, perturbed, reference, t_kick, tolerance=0.05, hip=1):
    """
    Return the recovery after a kick [s], judged cycle by cycle on the half-cycle amplitudes.

    Both runs are measured with :func:`~cpg_gait.core.analysis.cycle_table`; each hip cycle of the
    perturbed run that ends after ``t_kick`` is compared with the unperturbed cycle starting
    nearest to it. A cycle is recovered when, for every joint and both halves, its amplitude
    is within ``tolerance`` times the unperturbed one. The result is the time from the kick to
    the end of the last cycle that is not recovered (0 if none; ``inf`` if the last measured
    cycle is still not recovered).

    Parameters
    ----------
    t : array_like
        Sample times [s], shape ``(m,)``, shared by both runs.
    perturbed : tuple of array_like
        ``(theta, dtheta)`` of the kicked run, each of shape ``(m, n)``.
    reference : tuple of array_like
        ``(theta, dtheta)`` of the unperturbed run of the same network.
    t_kick : float
        Time of the kick [s].
    tolerance : float
        Relative tolerance on the amplitudes.
    hip : int
        Index of the hip oscillator (cycle boundaries).

    Returns
    -------
    float
        Recovery time [s].

    """
    kicked = cycle_table(t, *perturbed, hip=hip)
    calm = cycle_table(t, *reference, hip=hip)
    ends = kicked['start'] + kicked['period']
    after = ends > t_kick
    if not after.any():
        return float('inf')
    match = _matching_cycles(kicked, calm)
    ref_amp = np.abs(calm['amplitude'][match])
    bad = np.any(np.abs(kicked['amplitude'] - calm['amplitude'][match])
                 > tolerance * ref_amp, axis=(1, 2)) & after
    if not bad.any():
        return 0.0
    last = np.flatnonzero(bad)[-1]
    if last == bad.size - 1:
        return float('inf')
    return float(ends[last] - t_kick)
