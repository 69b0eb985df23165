"""
Calibration: q and Ω corrected numerically so that the simulated limit cycle hits its targets.

Harmonic balance (:mod:`cpg_gait.harmonic_balance`) keeps the first harmonic only; the Table 2
switching, the knees' back-action on the hip and the weak damping make the integrated limit
cycle miss its targets: by 1.3–4.6 % in the knees at A_h = 7° or ω = 0.5 rad/s, 15 % at
A_h = 1°, and worse at ω = 0.1 rad/s. A :class:`Correction` multiplies harmonic balance's q and
Ω by factors (:meth:`Correction.as_vector` says which are independent). :func:`calibrate`
finds the factors of one gait (ω, A_h) on the *measured* limit cycle
(:func:`~cpg_gait.analysis.cycle_table`): the residuals are the logarithms of measured over
wanted hip amplitude, half-cycle amplitudes of the other oscillators and period; a Jacobian by
finite differences, Broyden-updated, gives Levenberg-Marquardt steps, and each run starts from
the previous run's end state so that the transients stay small.

One gait costs 0.1–3 s of integration: too slow for a parameter change. A
:class:`CalibrationTable` holds the factors on a grid of (log ω, log A_h) and interpolates them
bilinearly (microseconds, so a ramp of ω and A_h takes the table's value at every update). The
table is data (``config/*_calibration.yaml``, written by ``cpg_sim calibrate``), tied to the
network it was computed for by :func:`fingerprint`; its grid is the range of gaits the network
is calibrated for.
"""

from dataclasses import dataclass, replace
import hashlib
import math
from pathlib import Path

import numpy as np
import yaml

from .analysis import cycle_table
from .dynamics import oscillator_rates
from .network import config_dir, ConfigError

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


@dataclass(frozen=True)
class Correction:
    """
    Factors on harmonic balance's q and Ω of one gait, per half and oscillator.

    Attributes
    ----------
    q : numpy.ndarray
        Factor on q, shape (halves, n).
    Omega : numpy.ndarray
        Factor on Ω, shape (halves, n).

    """

    q: np.ndarray
    Omega: np.ndarray

    def apply(self, params):
        """Return the list of per-half OscillatorParameters with q and Ω corrected."""
        return [replace(p, q=p.q * self.q[half], Omega=p.Omega * self.Omega[half])
                for half, p in enumerate(params)]

    def as_vector(self, hip):
        """
        Return the unknowns of :func:`calibrate`: logs of the independent factors.

        The hip has one q (its amplitude is one number) and its Ω, common to every
        oscillator, sets the period; every other oscillator has one q and one more factor
        on Ω per half: Ω decides where a knee is when the next half begins, and so how
        the two halves share its swing, which q alone cannot change.
        """
        q, w = np.log(self.q), np.log(self.Omega)
        others = [k for k in range(q.shape[1]) if k != hip]
        return np.concatenate([[q[0, hip]], q[:, others].ravel(), [w[0, hip]],
                               (w[:, others] - w[0, hip]).ravel()])

    @classmethod
    def from_vector(cls, x, halves, n, hip):
        """Return the Correction whose independent log factors are ``x``."""
        others = [k for k in range(n) if k != hip]
        m = halves * len(others)
        q, w = np.zeros((halves, n)), np.zeros((halves, n))
        q[:, hip] = x[0]
        q[:, others] = np.reshape(x[1:1 + m], (halves, len(others)))
        w[:, :] = x[1 + m]
        w[:, others] += np.reshape(x[2 + m:], (halves, len(others)))
        return cls(q=np.exp(q), Omega=np.exp(w))


def identity(network):
    """Return the Correction that changes nothing (the paper's harmonic balance)."""
    ones = np.ones((network.halves, network.size))
    return Correction(q=ones, Omega=ones)


class _Fixed:
    """A correction source that gives the same Correction at every gait."""

    def __init__(self, correction):
        self.correction = correction

    def correct(self, params, omega, hip_amplitude):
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
    from .pattern_generator import PatternGenerator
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


def fingerprint(network):
    """
    Return a short hash of everything that shapes a network's limit cycle but ω and A_h.

    A calibration table is valid only for the network whose fingerprint it carries.
    """
    digest = hashlib.sha256()
    digest.update(repr((network.names, network.joints, network.unit, network.hip)).encode())
    amplitude = np.array(network.amplitude, float)
    if network.hip is not None:
        amplitude[:, network.hip] = np.sign(amplitude[:, network.hip])
    for array in (network.multiple, network.delta, amplitude, network.offset,
                  network.phase, network.same, network.cross):
        digest.update(np.ascontiguousarray(array, float).tobytes())
    return digest.hexdigest()[:16]


class CalibrationTable:
    """
    Corrections on a grid of gaits, interpolated bilinearly in (log ω, log A_h).

    Parameters
    ----------
    fingerprint : str
        :func:`fingerprint` of the network the table was computed for.
    omega : sequence of float
        Grid of ω [rad/s], increasing.
    hip_amplitude : sequence of float
        Grid of A_h (in ``unit``), increasing.
    unit : str
        The angle unit of ``hip_amplitude``.
    q : array_like
        Factors on q, shape (len(omega), len(hip_amplitude), halves, n).
    Omega : array_like
        Factors on Ω, same shape.

    """

    def __init__(self, fingerprint, omega, hip_amplitude, unit, q, Omega):
        self.fingerprint = str(fingerprint)
        self.omega = np.asarray(omega, float)
        self.hip_amplitude = np.asarray(hip_amplitude, float)
        self.unit = str(unit)
        self.q = np.asarray(q, float)
        self.Omega = np.asarray(Omega, float)
        shape = (self.omega.size, self.hip_amplitude.size)
        for name in ('q', 'Omega'):
            value = getattr(self, name)
            if value.ndim != 4 or value.shape[:2] != shape or \
                    not np.all(np.isfinite(value)) or not np.all(value > 0):
                raise ConfigError(f'calibration table: {name} must be {shape} x halves x n '
                                  'positive numbers')
        for name in ('omega', 'hip_amplitude'):
            grid = getattr(self, name)
            if grid.size < 2 or not np.all(np.diff(grid) > 0) or not grid[0] > 0:
                raise ConfigError(f'calibration table: {name} must be an increasing grid '
                                  'of at least 2 numbers > 0')
        self._log_q, self._log_w = np.log(self.q), np.log(self.Omega)
        self._log_grid = (np.log(self.omega), np.log(self.hip_amplitude))

    @property
    def limits(self):
        """Return ((ω_min, ω_max), (A_min, A_max)): the gaits the table covers."""
        return ((float(self.omega[0]), float(self.omega[-1])),
                (float(self.hip_amplitude[0]), float(self.hip_amplitude[-1])))

    def check(self, omega, hip_amplitude):
        """Raise ConfigError unless the gait lies inside the table's grid."""
        (w0, w1), (a0, a1) = self.limits
        if not w0 * (1 - 1e-9) <= omega <= w1 * (1 + 1e-9):
            raise ConfigError(f'omega {omega:g} rad/s is outside [{w0:g}, {w1:g}] rad/s, '
                              'where the gait is calibrated to its targets')
        if not a0 * (1 - 1e-9) <= hip_amplitude <= a1 * (1 + 1e-9):
            raise ConfigError(f'hip amplitude {hip_amplitude:g} {self.unit} is outside '
                              f'[{a0:g}, {a1:g}] {self.unit}, where the gait is calibrated '
                              'to its targets')

    def correction(self, omega, hip_amplitude):
        """Return the interpolated :class:`Correction` at (ω, A_h) (clamped to the grid)."""
        weights = []
        for grid, value in zip(self._log_grid, (omega, hip_amplitude)):
            v = min(max(math.log(value), grid[0]), grid[-1])
            k = min(int(np.searchsorted(grid, v, side='right')) - 1, grid.size - 2)
            weights.append((k, (v - grid[k]) / (grid[k + 1] - grid[k])))
        (i, s), (j, t) = weights

        def blend(a):
            return np.exp((1 - s) * (1 - t) * a[i, j] + s * (1 - t) * a[i + 1, j]
                          + (1 - s) * t * a[i, j + 1] + s * t * a[i + 1, j + 1])
        return Correction(q=blend(self._log_q), Omega=blend(self._log_w))

    def correct(self, params, omega, hip_amplitude):
        """Return the per-half parameters corrected for the gait (ω, A_h)."""
        return self.correction(omega, hip_amplitude).apply(params)

    def to_dict(self):
        """Return the table as plain data (for YAML)."""
        return {'fingerprint': self.fingerprint, 'unit': self.unit,
                'omega': self.omega.tolist(), 'hip_amplitude': self.hip_amplitude.tolist(),
                'q': np.round(self.q, 6).tolist(), 'Omega': np.round(self.Omega, 7).tolist()}

    @classmethod
    def from_dict(cls, data):
        """Return the table stored by :meth:`to_dict`; ConfigError if malformed."""
        if not isinstance(data, dict):
            raise ConfigError('a calibration table must be a mapping')
        try:
            return cls(data['fingerprint'], data['omega'], data['hip_amplitude'],
                       data['unit'], data['q'], data['Omega'])
        except KeyError as err:
            raise ConfigError(f'calibration table lacks {err}') from None
        except (TypeError, ValueError) as err:
            raise ConfigError(f'calibration table: {err}') from None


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


def write_table(table, path):
    """Write a table as YAML to ``path``."""
    text = ('# Calibration of q and Omega (cpg_gait.calibration): factors on harmonic '
            'balance,\n# written by cpg_sim calibrate. Valid only for the network whose '
            'fingerprint it holds.\n')
    Path(path).write_text(text + yaml.safe_dump(table.to_dict(), default_flow_style=None,
                                                width=99, sort_keys=False))


def load_table(path):
    """Read a table written by :func:`write_table`."""
    from .network import read_bounded
    text = read_bounded(Path(path), 4 << 20, 'calibration table')
    try:
        data = yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))  # noqa: S506
    except yaml.YAMLError:
        raise ConfigError(f'calibration table {str(path)!r} is not valid YAML') from None
    return CalibrationTable.from_dict(data)


#: The package's calibration tables, found by their network's fingerprint.
TABLES = ('hip_knee_calibration.yaml',)

_TABLES = {}


def table_for(network):
    """
    Return the package's calibration table made for ``network``, or None if there is none.

    The network is recognised by its :func:`fingerprint`, whatever file it was read from.
    """
    if network.hip is None:
        return None
    key = fingerprint(network)
    if key not in _TABLES:
        _TABLES[key] = None
        for name in TABLES:
            try:
                path = config_dir() / name
            except ConfigError:
                break
            if path.is_file():
                table = load_table(path)
                if table.fingerprint == key:
                    _TABLES[key] = table
                    break
    return _TABLES[key]
