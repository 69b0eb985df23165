"""
The calibration table: factors on harmonic balance's q and Ω over a grid of gaits, as data.

A :class:`Correction` multiplies the q and Ω of one gait; a :class:`CalibrationTable` holds
them on a grid of (log ω, log A_h) and interpolates bilinearly (microseconds: a ramp takes the
table's value at every update). A table is data (``config/*_calibration.yaml``, written by
``cpg_sim calibrate`` from :mod:`cpg_gait.core.calibration`, which finds the factors), tied to the
network it was computed for by :func:`fingerprint`; its grid is the range of gaits that
network is calibrated for. :func:`table_for` finds the package's table of a network.
"""

import copy
from dataclasses import dataclass, replace
import hashlib
import math
from pathlib import Path

from cpg_gait.core.files import shown
from cpg_gait.core.network import config_dir, ConfigError
from cpg_gait.core.network import parse_yaml, read_bounded
from cpg_gait.core.network import unit_factor, UNITS
import numpy as np
import yaml

#: Largest calibration table file read [bytes]: the package's is 40 kB.
MAX_FILE_BYTES = 4 << 20
#: The largest factor (or inverse) on q and on Ω a table may hold: harmonic balance is off
#: by at most 16 % on q and 2 % on Ω over the node's range (config/hip_knee_calibration.yaml);
#: a table beyond these is corrupt (Ω × 50 froze the output and tripped the guard).
MAX_Q_FACTOR = 10.0
MAX_OMEGA_FACTOR = 2.0


def _array(value, name):
    """Return ``value`` as a float array, or raise ConfigError naming ``name``."""
    try:
        return np.asarray(value, float)
    except (TypeError, ValueError):
        raise ConfigError(f'calibration table: {name} must be numbers, got {shown(value)}') \
            from None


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
        if not isinstance(fingerprint, str) or len(fingerprint) > 64:
            raise ConfigError(f'calibration table: fingerprint must be a short text, got '
                              f'{shown(fingerprint)}')
        if unit not in UNITS:
            raise ConfigError(f'calibration table: unit must be one of {UNITS}, got '
                              f'{shown(unit)}')
        self.fingerprint = fingerprint
        self.omega = _array(omega, 'omega')
        self.hip_amplitude = _array(hip_amplitude, 'hip_amplitude')
        self.unit = unit
        self.q = _array(q, 'q')
        self.Omega = _array(Omega, 'Omega')
        for name in ('omega', 'hip_amplitude'):
            grid = getattr(self, name)
            if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)) \
                    or not np.all(np.diff(grid) > 0) or not grid[0] > 0:
                raise ConfigError(f'calibration table: {name} must be an increasing grid '
                                  'of at least 2 numbers > 0')
        shape = (self.omega.size, self.hip_amplitude.size)
        for name, bound in (('q', MAX_Q_FACTOR), ('Omega', MAX_OMEGA_FACTOR)):
            value = getattr(self, name)
            if value.ndim != 4 or value.shape[:2] != shape or value.shape[2] not in (1, 2) \
                    or value.shape[3] < 1 or not np.all(np.isfinite(value)) \
                    or not np.all(value > 0):
                raise ConfigError(f'calibration table: {name} must be {shape} x halves x n '
                                  f'positive numbers, got shape {value.shape}')
            worst = float(np.max(np.abs(np.log(value))))
            if worst > math.log(bound):
                raise ConfigError(
                    f'calibration table: a factor on {name} of {math.exp(worst):.4g} (or its '
                    f'inverse) is beyond the {bound:g} a calibration of harmonic balance can '
                    'need: the table is corrupt')
        if self.q.shape != self.Omega.shape:
            raise ConfigError(f'calibration table: q {self.q.shape} and Omega '
                              f'{self.Omega.shape} must have the same shape')
        self._log_q, self._log_w = np.log(self.q), np.log(self.Omega)
        self._log_grid = (np.log(self.omega), np.log(self.hip_amplitude))

    def for_network(self, network):
        """
        Return this table for ``network``: its shape checked, its grid in the network's unit.

        Raises ConfigError unless it holds one factor per half and oscillator of the network
        (a single column would broadcast to every oscillator).
        """
        want = (network.halves, network.size)
        if self.q.shape[2:] != want:
            raise ConfigError(f'calibration table: q and Omega hold {self.q.shape[2]} halves x '
                              f'{self.q.shape[3]} oscillators per gait; the network has '
                              f'{want[0]} x {want[1]}')
        if self.unit == network.unit:
            return self
        table = copy.copy(self)
        table.unit = network.unit
        table.hip_amplitude = self.hip_amplitude * unit_factor(self.unit, network.unit)
        table._log_grid = (self._log_grid[0], np.log(table.hip_amplitude))
        return table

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
        except ConfigError:
            raise
        except (TypeError, ValueError) as err:
            raise ConfigError(f'calibration table: {str(err)[:160]}') from None


def write_table(table, path):
    """Write a table as YAML to ``path``."""
    text = ('# Calibration of q and Omega (cpg_gait.core.calibration): factors on harmonic '
            'balance,\n# written by cpg_sim calibrate. Valid only for the network whose '
            'fingerprint it holds.\n')
    Path(path).write_text(text + yaml.safe_dump(table.to_dict(), default_flow_style=None,
                                                width=99, sort_keys=False))


def load_table(path):
    """Read a table written by :func:`write_table`."""
    text = read_bounded(Path(path), MAX_FILE_BYTES, 'calibration table')
    data = parse_yaml(text, 'calibration table', path)
    try:
        return CalibrationTable.from_dict(data)
    except ConfigError as err:
        raise _naming(err, path) from None


def _naming(err, path):
    """Return the ConfigError ``err`` with the table's path in its words."""
    words = str(err)
    for prefix in ('calibration table: ', 'calibration table '):
        words = words[len(prefix):] if words.startswith(prefix) else words
    return ConfigError(f'calibration table {str(path)!r}: {words}')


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
                    try:
                        _TABLES[key] = table.for_network(network)
                    except ConfigError as err:
                        raise _naming(err, path) from None
                    break
    return _TABLES[key]
