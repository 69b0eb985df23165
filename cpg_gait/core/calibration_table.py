"""
The calibration table: factors on harmonic balance's q and Ω over a grid of gaits, as data.

A :class:`Correction` multiplies the q and Ω of one gait; a :class:`CalibrationTable` holds
them on a grid of (log ω, log A_h) and interpolates bilinearly (microseconds: a ramp takes the
table's value at every update). A table is data (``config/*_calibration.yaml``, written by
``cpg_sim calibrate`` from :mod:`cpg_gait.core.calibration`, which finds the factors), tied to the
network it was computed for by :func:`fingerprint`; its grid is the range of gaits that
network is calibrated for. :func:`table_for` finds the package's table of a network.
"""

from dataclasses import dataclass, replace
import hashlib
import math
from pathlib import Path

from cpg_gait.core.network import config_dir, ConfigError
import numpy as np
import yaml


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


def write_table(table, path):
    """Write a table as YAML to ``path``."""
    text = ('# Calibration of q and Omega (cpg_gait.core.calibration): factors on harmonic '
            'balance,\n# written by cpg_sim calibrate. Valid only for the network whose '
            'fingerprint it holds.\n')
    Path(path).write_text(text + yaml.safe_dump(table.to_dict(), default_flow_style=None,
                                                width=99, sort_keys=False))


def load_table(path):
    """Read a table written by :func:`write_table`."""
    from cpg_gait.core.network import read_bounded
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
