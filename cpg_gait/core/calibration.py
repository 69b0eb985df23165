"""
Calibration: q and Ω corrected numerically so that the simulated limit cycle hits its targets.

Harmonic balance (:mod:`cpg_gait.core.harmonic_balance`) keeps the first harmonic only; the Table 2
switching, the knees' back-action on the hip and the weak damping make the integrated limit
cycle miss its targets: by 1.3–4.6 % in the knees at A_h = 7° or ω = 0.5 rad/s, 15 % at
A_h = 1°, and worse at ω = 0.1 rad/s. A :class:`Correction` multiplies harmonic balance's q and
Ω by factors (:meth:`Correction.as_vector` says which are independent). :func:`calibrate`
finds the factors of one gait (ω, A_h) on the *measured* limit cycle
(:func:`~cpg_gait.core.analysis.cycle_table`): the residuals are the logarithms of measured over
wanted hip amplitude, half-cycle amplitudes of the other oscillators and period; a Jacobian by
finite differences, Broyden-updated, gives Levenberg-Marquardt steps, and each run starts from
the previous run's end state so that the transients stay small.

One gait costs 0.1–3 s of integration: too slow for a parameter change. :func:`build_table`
computes a grid of them ahead, for :mod:`cpg_gait.core.calibration_table` (the data and its lookup,
which the pattern generator reads).
"""

import math

from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.calibration_table import CalibrationTable
from cpg_gait.core.calibration_table import Correction
from cpg_gait.core.calibration_table import fingerprint
from cpg_gait.core.calibration_table import identity
from cpg_gait.core.dynamics import oscillator_rates
from cpg_gait.core.network import ConfigError
from cpg_gait.core.pattern_generator import PatternGenerator
import numpy as np

#: Where the iterations stop (relative error; hip amplitude, other half-cycle amplitudes,
#: period): well inside the promise, to leave room for interpolating between gaits.
TOLERANCE = {'hip': 1e-3, 'other': 3e-3, 'period': 5e-4}

#: What a gait of a table must reach at least, or it is not calibrated: the promise
#: (hip 0.5 %, knees 1 %, period 0.5 %) less a margin for interpolation.
ACCEPT = {'hip': 3e-3, 'other': 7e-3, 'period': 3e-3}

#: The step size of the calibration runs is ``STEP_RATE`` over the fastest rate of the
#: network: RK4's own error on the limit cycle is then far below the tolerances.
STEP_RATE = 0.1

#: Largest change of a log factor in one iteration (a trust region for Newton's steps).
MAX_STEP = 0.15

#: Fresh starts (a new Jacobian at the best point so far) when the iterations stall.
RESTARTS = 2

#: Change of a log factor that probes the Jacobian.
PROBE = 0.02

#: Integration before a measurement [s], at least two hip cycles: from harmonic balance's
#: target state (the first run), and from the previous run's end state. The hip's amplitude
#: settles as exp(-δ9 t) = exp(-0.1 t), but at large A_h and low ω a mode of the knees
#: takes about 150 s.
FIRST_SETTLE = 600.0
SETTLE = 200.0


#: The grid of the preset's table (``config/hip_knee_calibration.yaml``): ω [rad/s] and A_h
#: [deg], denser where the corrections change fastest (low ω, small A_h). Below ω = 0.5 or
#: A_h = 7° some gaits cannot be brought within the promise (measured: ω 0.3, A_h 5°, 7°,
#: 80°; ω 0.5, A_h 5°), so the node's ranges stop there.
GRID_OMEGA = (0.5, 0.7, 1.0, 1.4, 2.0, 3.0, 4.5, 7.0, 11.0, 20.0)
GRID_HIP_AMPLITUDE = (7.0, 10.0, 14.0, 20.0, 28.0, 40.0, 56.0, 70.0, 80.0)


class _Fixed:
    """A correction source that gives the same Correction at every gait."""

    def __init__(self, correction):
        self.correction = correction

    def correct(self, params, omega, hip_amplitude):
        """Return ``params`` corrected by the fixed factors, whatever the gait."""
        return self.correction.apply(params)


def _targets(network, hip_amplitude):
    hip = network.hip
    amp = np.abs(network.amplitude)
    others = [k for k in range(network.size) if k != hip]
    return hip_amplitude, amp[:, others]


def measure(gen, cycles=2, settle=None):
    """
    Run ``gen`` onto its limit cycle and return its cycle table over the last ``cycles``.

    ``settle`` [s] of integration come first (by default ``FIRST_SETTLE``, at least two
    hip cycles); then the state is sampled every step, and at least every 0.02 rad of the
    fastest oscillator's phase (the sampled peaks then miss the true ones by < 0.005 %).
    """
    period = 2.0 * math.pi / gen.omega
    settle = max(FIRST_SETTLE, 2.0 * period) if settle is None else settle
    gen.advance_to(gen.t + settle)
    sample = min(gen.dt, 0.02 / (float(np.max(gen.network.multiple)) * gen.omega))
    count = int(math.ceil((cycles + 1.3) * period / sample))
    t0 = gen.t
    n = gen.network.size
    out = np.empty((count, 2 * n))
    times = t0 + sample * np.arange(1, count + 1)
    advance = gen.advance_to
    for k, t in enumerate(times.tolist()):
        advance(t)
        out[k] = gen.y
    table = cycle_table(times, out[:, :n], out[:, n:], hip=gen.network.hip)
    if table['period'].size < cycles:
        raise ConfigError(
            f'at omega {gen.omega:g} rad/s and hip amplitude {gen.hip_amplitude:g} '
            f'{gen.unit} the network has no regular hip cycle (the hip does not swing '
            'from one extreme to the other once per cycle)')
    return {k: v[-cycles:] for k, v in table.items()}


def residual(table, network, omega, hip_amplitude):
    """Return log(measured / wanted) of hip amplitude, other half-amplitudes and period."""
    hip_target, other_target = _targets(network, hip_amplitude)
    others = [k for k in range(network.size) if k != network.hip]
    hip = np.mean(table['hip_amplitude'])
    amp = table['amplitude'].mean(axis=0)[:, others]          # (2 measured halves, others)
    if network.halves == 1:  # one target per oscillator: the whole cycle's amplitude
        top = (table['offset'] + table['amplitude']).max(axis=1).mean(axis=0)
        bottom = (table['offset'] - table['amplitude']).min(axis=1).mean(axis=0)
        amp = ((top - bottom) / 2.0)[None, others]
    period = np.mean(table['period'])
    return np.concatenate([[math.log(hip / hip_target)],
                           np.log(amp / other_target).ravel(),
                           [math.log(period * omega / (2.0 * math.pi))]])


def errors(table, network, omega, hip_amplitude):
    """
    Return the worst relative errors of a cycle table against the gait's targets.

    A dict: ``hip`` (hip amplitude), ``other`` (every half-cycle amplitude of every other
    oscillator, in every cycle) and ``period`` (every cycle's period against 2π/ω).
    """
    hip_target, other_target = _targets(network, hip_amplitude)
    others = [k for k in range(network.size) if k != network.hip]
    amp = table['amplitude'][:, :, others]
    return {'hip': float(np.max(np.abs(table['hip_amplitude'] / hip_target - 1))),
            'other': float(np.max(np.abs(amp / other_target - 1))),
            'period': float(np.max(np.abs(table['period'] * omega / (2.0 * math.pi) - 1)))}


def _tolerances(size, tolerance):
    tol = np.full(size, tolerance['other'])
    tol[0], tol[-1] = tolerance['hip'], tolerance['period']
    return tol


def _within(r, tolerance=None):
    tol = _tolerances(r.size, TOLERANCE if tolerance is None else tolerance)
    return bool(np.all(np.abs(np.expm1(r)) <= tol))


def calibrate(network, omega, hip_amplitude, max_iterations=12, dt=None):
    """
    Return the :class:`Correction` that puts the integrated limit cycle on its targets.

    A first run measures harmonic balance's limit cycle; one run per unknown with that
    factor changed by ``PROBE`` gives the Jacobian by finite differences; then
    Broyden-updated Newton steps (at most ``MAX_STEP`` per factor), each run starting from
    the previous run's end state. ConfigError if the targets are not reached after
    ``max_iterations`` steps.

    Parameters
    ----------
    network : Network
        A network with a hip oscillator.
    omega : float
        Hip frequency ω [rad/s].
    hip_amplitude : float
        A_h in the network's unit.
    max_iterations : int
        Newton steps at most.
    dt : float or None
        Step size [s]; by default ``STEP_RATE`` over the fastest rate.

    Returns
    -------
    (Correction, numpy.ndarray, int)
        The factors, the last residual (log of measured over wanted) and the number of runs.

    """
    if network.hip is None:
        raise ConfigError('only a network with a hip oscillator can be calibrated')
    network = network.with_hip_amplitude(hip_amplitude)
    hip, halves, n = network.hip, network.halves, network.size
    period = 2.0 * math.pi / omega
    runs = [0]

    def run(x, y=None):
        gen = PatternGenerator(network, omega=omega, hip_amplitude=hip_amplitude,
                               dt=1e-3 if dt is None else dt, max_gap=math.inf,
                               correction=_Fixed(Correction.from_vector(x, halves, n, hip)))
        if dt is None:
            gen.dt = STEP_RATE / float(np.max(oscillator_rates(network, gen.parameters)))
        if y is not None:
            gen.set_state(y[:n], y[n:])
        table = measure(gen, settle=max(FIRST_SETTLE if y is None else SETTLE,
                                        2.0 * period))
        runs[0] += 1
        return residual(table, network, omega, hip_amplitude), np.asarray(gen.y, float)

    x = identity(network).as_vector(hip)
    # Ω moves the limit cycle ten times as much as q: probe, step and weigh it finer
    scale = np.ones(x.size)
    scale[(x.size + 1) // 2:] = 0.1
    r, y = run(x)
    if _within(r):
        return Correction.from_vector(x, halves, n, hip), r, runs[0]
    weight = 1.0 / _tolerances(r.size, TOLERANCE)       # rows in units of their tolerance
    best = (float(np.max(np.abs(r * weight))), x, r, y)
    for _ in range(1 + RESTARTS):  # each from the best point, with a fresh Jacobian
        _, x, r, y = best
        jacobian = _probe_jacobian(run, x, r, y, scale)
        damping = 1e-2 * float(np.linalg.norm(weight[:, None] * jacobian * scale, 2)) ** 2
        for _ in range(max_iterations):
            a = weight[:, None] * jacobian * scale             # Levenberg-Marquardt step
            dz = np.linalg.solve(a.T @ a + damping * np.eye(x.size), -a.T @ (weight * r))
            dx = scale * dz * min(1.0, MAX_STEP / float(np.max(np.abs(dz))))
            r_new, y_new = run(x + dx, y)
            if _within(r_new):
                return Correction.from_vector(x + dx, halves, n, hip), r_new, runs[0]
            jacobian += np.outer(r_new - r - jacobian @ dx, dx) / (dx @ dx)  # Broyden
            if np.linalg.norm(weight * r_new) < np.linalg.norm(weight * r):
                x, r, y = x + dx, r_new, y_new
                damping /= 3.0
                if float(np.max(np.abs(r * weight))) < best[0]:
                    best = (float(np.max(np.abs(r * weight))), x, r, y)
            else:
                damping *= 4.0
    _, x, r, _ = best
    if _within(r, ACCEPT):
        return Correction.from_vector(x, halves, n, hip), r, runs[0]
    raise ConfigError(
        f'calibration did not converge at omega {omega:g} rad/s, hip amplitude '
        f'{hip_amplitude:g} {network.unit}: still off by '
        f'{100 * float(np.max(np.abs(r))):.2g} % after {runs[0]} runs')


def _probe_jacobian(run, x, r, y, scale):
    """Return the Jacobian of the residual at ``x`` by one-sided finite differences."""
    jacobian = np.empty((r.size, x.size))
    for j in range(x.size):
        step = PROBE * scale[j]
        for _ in range(3):  # a knee at high ω is a sharp resonance: probe within its width
            probe = x.copy()
            probe[j] += step
            jacobian[:, j] = (run(probe, y)[0] - r) / step
            if float(np.max(np.abs(jacobian[:, j]))) * step <= 0.02:
                break
            step /= 10.0
    return jacobian


def build_table(network, omegas, amplitudes, jobs=1, progress=None):
    """
    Calibrate every gait of the grid ``omegas`` × ``amplitudes``; return the table.

    ``jobs`` processes share the work; ``progress(omega, amplitude, residual, runs)`` is
    called after each gait. ConfigError names the first gait that cannot be calibrated.
    """
    gaits = [(w, a) for w in omegas for a in amplitudes]
    if jobs > 1:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(_calibrate_one, [(network, w, a) for w, a in gaits]))
    else:
        results = [_calibrate_one((network, w, a)) for w, a in gaits]
    q = np.empty((len(omegas), len(amplitudes), network.halves, network.size))
    w_factor = np.empty_like(q)
    for k, ((w, a), result) in enumerate(zip(gaits, results)):
        if isinstance(result, str):
            raise ConfigError(result)
        correction, r, runs = result
        if progress is not None:
            progress(w, a, r, runs)
        q[k // len(amplitudes), k % len(amplitudes)] = correction.q
        w_factor[k // len(amplitudes), k % len(amplitudes)] = correction.Omega
    return CalibrationTable(fingerprint(network), omegas, amplitudes, network.unit, q,
                            w_factor)


def _calibrate_one(job):
    network, omega, amplitude = job
    try:
        return calibrate(network, omega, amplitude)
    except ConfigError as err:
        return str(err)
