"""
A network of coupled Rayleigh oscillators as data.

Each oscillator h follows (paper eq 8, with the Rayleigh term of eq 2)::

    θ̈h − δh (1 − qh θ̇h²) θ̇h + Ωh² (θh − θho)
        − Σi c×[h,i] θ̇i (θi − θio) − Σk c=[h,k] (θ̇h − θ̇k) = 0

where c× (``cross``) couples oscillators of different frequency (an ω oscillator driving a 2ω
one) and c= (``same``) couples oscillators of the same frequency (eq 3). Oscillator h runs at
``multiple[h] · ω``. Its wanted amplitude A and offset θo may take one value per half of the
hip cycle (the rows of Table 2); the half is chosen by the phase of the ``hip`` oscillator.

A :class:`Network` carries the unit its numbers are written in (``'deg'`` or ``'rad'``).
q computed from it belongs to that unit and to no other.
"""

from dataclasses import dataclass, replace
import math
from pathlib import Path

from cpg_gait.core import files
from cpg_gait.core.files import shown
import numpy as np

UNITS = ('deg', 'rad')

#: Largest network file read [bytes]: the preset is 2.5 kB; a dense 200-oscillator network
#: written out in full is about 0.5 MB.
MAX_FILE_BYTES = 1 << 20

#: Most oscillators a network file may declare: a walker has a few dozen joints; the n×n
#: coupling matrices of 1000 take 16 MB. Larger networks are built in code (presets).
MAX_OSCILLATORS = 1000


class ConfigError(files.FileError):
    """A network description that cannot be used, with the reason in words."""


def unit_factor(from_unit, to_unit):
    """Return the factor that converts an angle from ``from_unit`` to ``to_unit``."""
    for unit in (from_unit, to_unit):
        if unit not in UNITS:
            raise ConfigError(f'unknown angle unit {shown(unit)} (expected one of {UNITS})')
    if from_unit == to_unit:
        return 1.0
    return 180.0 / math.pi if from_unit == 'rad' else math.pi / 180.0


@dataclass(frozen=True, eq=False)
class Network:
    """
    Structure and targets of an oscillator network (immutable).

    Attributes
    ----------
    names: oscillator names, e.g. ``('theta3', 'theta9', 'theta12')``.
    joints: the paper's joint indices (3, 9, 12).
    multiple: frequency multiple of each oscillator (hip 1, knees 2).
    delta: damping δi (Table 1's ε), shape (n,).
    amplitude: wanted amplitude Ai per half, shape (halves, n), in ``unit``.
    offset: wanted offset θio per half, shape (halves, n), in ``unit``.
    phase: phase αi of eqs 4 and 9-11 [rad], shape (n,).
    same: same-frequency coupling c=[h, k], shape (n, n).
    cross: cross-frequency coupling c×[h, i], shape (n, n).
    unit: ``'deg'`` or ``'rad'``: the unit of angles, amplitudes and offsets.
    omega: default hip frequency ω [rad/s].
    hip: index of the oscillator whose amplitude is A_h and whose phase picks the half,
        or None for a network without halves.
    same_pairs, cross_pairs: (rows, cols, values) of the non-zero entries of ``same`` and
        ``cross`` (derived, read-only).
    stand: standing angle of each oscillator in ``unit``, shape (n,), or None for the
        default posture (:func:`cpg_gait.robot.posture.stand_posture`).

    """

    names: tuple
    joints: tuple
    multiple: np.ndarray
    delta: np.ndarray
    amplitude: np.ndarray
    offset: np.ndarray
    phase: np.ndarray
    same: np.ndarray
    cross: np.ndarray
    unit: str = 'deg'
    omega: float = 1.0
    hip: int = None
    stand: np.ndarray = None

    def __post_init__(self):
        n = len(self.names)
        for name, value, shape in (
                ('multiple', self.multiple, (n,)), ('delta', self.delta, (n,)),
                ('phase', self.phase, (n,)), ('same', self.same, (n, n)),
                ('cross', self.cross, (n, n))):
            if np.shape(value) != shape:
                raise ConfigError(f'{name} has shape {np.shape(value)}, expected {shape}')
        for name in ('amplitude', 'offset'):
            value = getattr(self, name)
            if np.ndim(value) != 2 or np.shape(value)[1] != n or np.shape(value)[0] not in (1, 2):
                raise ConfigError(f'{name} has shape {np.shape(value)}, expected (1 or 2, {n})')
        if self.amplitude.shape != self.offset.shape:
            raise ConfigError('amplitude and offset must give the same number of halves')
        if len(self.joints) != n or len(set(self.joints)) != n or len(set(self.names)) != n:
            raise ConfigError('oscillator names and joint indices must be unique, one each')
        if self.unit not in UNITS:
            raise ConfigError(f'unit must be one of {UNITS}, got {shown(self.unit)}')
        for name in ('delta', 'amplitude', 'offset', 'phase', 'same', 'cross'):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ConfigError(f'{name} holds a non-finite number')
        if np.any(self.delta <= 0):
            raise ConfigError('every damping delta must be > 0')
        if np.any(self.amplitude == 0):
            raise ConfigError('every amplitude must be non-zero')
        if np.any(self.multiple < 1):
            raise ConfigError('every frequency multiple must be a positive integer')
        if np.any(np.diag(self.same) != 0) or np.any(np.diag(self.cross) != 0):
            raise ConfigError('an oscillator cannot be coupled to itself')
        if not (math.isfinite(self.omega) and self.omega > 0):
            raise ConfigError(f'omega must be a finite number > 0, got {shown(self.omega)}')
        if self.hip is not None and not 0 <= self.hip < n:
            raise ConfigError(f'hip index {self.hip} out of range')
        if self.halves == 2 and self.hip is None:
            raise ConfigError('two halves need a hip oscillator whose phase selects them')
        if self.stand is not None and (np.shape(self.stand) != (n,)
                                       or not np.all(np.isfinite(self.stand))):
            raise ConfigError(f'stand must be {n} finite angles, got {shown(self.stand)}')
        for array in (self.multiple, self.delta, self.amplitude, self.offset, self.phase,
                      self.same, self.cross, self.stand):
            if array is not None:
                array.setflags(write=False)
        # the non-zero couplings, found once: harmonic balance and the step use only these
        object.__setattr__(self, 'same_pairs', _pairs(self.same))
        object.__setattr__(self, 'cross_pairs', _pairs(self.cross))

    @property
    def size(self):
        """Return the number of oscillators n."""
        return len(self.names)

    @property
    def halves(self):
        """Return how many parameter sets the cycle has (1, or 2 for Table 2)."""
        return self.amplitude.shape[0]

    @property
    def hip_amplitude(self):
        """Return the default hip amplitude A_h in ``unit`` (the first half's value)."""
        return float(abs(self.amplitude[0, self.hip]))

    def index(self, key):
        """Return the position of an oscillator given its name or paper joint index."""
        if isinstance(key, str) and key in self.names:
            return self.names.index(key)
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool) \
                and key in self.joints:
            return self.joints.index(int(key))
        raise KeyError(f'no oscillator {key!r} in this network '
                       f'(names {list(self.names)}, joints {list(self.joints)})')

    def amplitudes(self, half=0, hip_amplitude=None):
        """
        Return the wanted amplitudes A_i of one half, with the hip's set to ``hip_amplitude``.

        ``hip_amplitude`` is A_h in ``unit`` (its sign is the network's: a signed amplitude is
        a phase of π); None keeps the network's own row.
        """
        row = np.array(self.amplitude[half], dtype=float)
        if hip_amplitude is not None:
            row[self.hip] = math.copysign(hip_amplitude, row[self.hip])
        return row

    def with_hip_amplitude(self, hip_amplitude):
        """
        Return a copy whose hip amplitude A_h is ``hip_amplitude`` (in ``unit``), sign kept.

        For offline work on a whole gait (calibration, figures); a running generator keeps
        A_h a number (:meth:`amplitudes`).
        """
        amplitude = np.array([self.amplitudes(half, hip_amplitude) for half in range(self.halves)])
        return replace(self, amplitude=amplitude)

    def with_coupling_scale(self, scale):
        """Return a copy with every coupling c multiplied by ``scale`` (0 uncouples)."""
        if not math.isfinite(scale) or scale < 0:
            raise ConfigError(f'coupling scale must be a finite number >= 0, got {shown(scale)}')
        return replace(self, same=self.same * scale, cross=self.cross * scale)

    def in_unit(self, unit):
        """
        Return the same numbers reinterpreted as angles converted to ``unit``.

        Amplitudes and offsets are converted; δ and c are kept. This is *not* the same gait:
        the cross-frequency term is quadratic in the angle (see README, units).
        """
        factor = unit_factor(self.unit, unit)
        stand = None if self.stand is None else self.stand * factor
        return replace(self, unit=unit, amplitude=self.amplitude * factor,
                       offset=self.offset * factor, stand=stand)


def _pairs(matrix):
    """Return (rows, cols, values) of the non-zero entries of a coupling matrix."""
    rows, cols = np.nonzero(matrix)
    return rows, cols, np.asarray(matrix)[rows, cols]


def _matrix(data, n, name):
    if data is None:
        return np.zeros((n, n))
    # the shape first: YAML aliases can make a small file describe a huge nested list
    if not isinstance(data, list) or len(data) != n or \
            not all(isinstance(row, list) and len(row) == n for row in data):
        rows = len(data) if isinstance(data, list) else type(data).__name__
        raise ConfigError(f'{name} must be a {n}x{n} matrix (a list of {n} lists of {n} '
                          f'numbers), got {rows} rows')
    try:
        matrix = np.array(data, dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError(f'{name} must be a {n}x{n} matrix of numbers ({err})') from None
    if matrix.shape != (n, n):
        raise ConfigError(f'{name} must be a {n}x{n} matrix, got shape {matrix.shape}')
    return matrix


def _per_half(value, name, osc_name):
    values = value if isinstance(value, (list, tuple)) else [value]
    if len(values) not in (1, 2):
        raise ConfigError(f'{osc_name}.{name} must be a number or a list of 1 or 2 numbers')
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        raise ConfigError(f'{osc_name}.{name} must hold numbers, got {shown(value)}') from None


def network_from_dict(data):
    """Build a :class:`Network` from the parsed YAML mapping (see ``config/hip_knee.yaml``)."""
    if not isinstance(data, dict):
        raise ConfigError('a network file must be a mapping')
    oscillators = data.get('oscillators')
    if not isinstance(oscillators, list) or not oscillators:
        raise ConfigError("a network file needs a non-empty list 'oscillators'")
    if len(oscillators) > MAX_OSCILLATORS:
        raise ConfigError(f'{len(oscillators)} oscillators, more than the {MAX_OSCILLATORS} '
                          'a network file may declare')
    names, joints, multiple, delta, amplitude, offset, phase = [], [], [], [], [], [], []
    stand = []
    for k, osc in enumerate(oscillators):
        if not isinstance(osc, dict):
            raise ConfigError(f'oscillator #{k} must be a mapping')
        name = osc.get('name', f'theta{k}')
        name = name if isinstance(name, str) else shown(name)
        try:
            names.append(name)
            joints.append(int(osc.get('joint', k)))
            multiple.append(int(osc.get('multiple', 1)))
            delta.append(float(osc['delta']))
            phase.append(float(osc.get('phase', 0.0)))
        except KeyError as err:
            raise ConfigError(f'oscillator {shown(name)} lacks {err}') from None
        except (TypeError, ValueError) as err:
            raise ConfigError(f'oscillator {shown(name)}: {str(err)[:160]}') from None
        if 'amplitude' not in osc:
            raise ConfigError(f"oscillator {shown(name)} lacks 'amplitude'")
        amplitude.append(_per_half(osc['amplitude'], 'amplitude', name))
        offset.append(_per_half(osc.get('offset', 0.0), 'offset', name))
        if 'stand' in osc:
            value = osc['stand']
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ConfigError(f'oscillator {shown(name)}: stand must be a finite number, '
                                  f'got {shown(value)}')
            stand.append(float(value))
    if stand and len(stand) != len(names):
        raise ConfigError("give 'stand' for every oscillator or for none")
    halves = max(len(a) for a in amplitude + offset)
    amplitude = np.array([a * halves if len(a) == 1 else a for a in amplitude]).T
    offset = np.array([o * halves if len(o) == 1 else o for o in offset]).T
    n = len(names)
    hip = data.get('hip')
    if hip is not None:
        if hip not in names:
            raise ConfigError(f'hip {shown(hip)} is not one of the oscillators {names}')
        hip = names.index(hip)
    try:
        omega = float(data.get('omega', 1.0))
    except (TypeError, ValueError):
        raise ConfigError(f"omega must be a number, got {shown(data.get('omega'))}") from None
    return Network(
        names=tuple(names), joints=tuple(joints), multiple=np.array(multiple),
        delta=np.array(delta), amplitude=amplitude, offset=offset, phase=np.array(phase),
        same=_matrix(data.get('same_frequency_coupling'), n, 'same_frequency_coupling'),
        cross=_matrix(data.get('cross_frequency_coupling'), n, 'cross_frequency_coupling'),
        unit=str(data.get('unit', '')), omega=omega, hip=hip,
        stand=np.array(stand) if stand else None)


def load_network(path=None):
    """Read a network file; the package's ``hip_knee.yaml`` when ``path`` is None."""
    path = Path(path) if path is not None else default_network_path()
    data = parse_yaml(read_bounded(path, MAX_FILE_BYTES, 'network file'), 'network file',
                      path)
    try:
        return network_from_dict(data)
    except ConfigError as err:
        raise ConfigError(f'network file {str(path)!r}: {err}') from None


def read_bounded(path, limit, what):
    """
    Return the text of the regular file ``path`` if it holds at most ``limit`` bytes.

    :func:`cpg_gait.core.files.read_bounded` raising ConfigError: a FIFO or a device is
    refused without reading, at most ``limit`` + 1 bytes are ever read.
    """
    return files.read_bounded(path, limit, what, error=ConfigError)


def parse_yaml(text, what, name):
    """Return parsed YAML, or raise ConfigError (:func:`cpg_gait.core.files.parse_yaml`)."""
    return files.parse_yaml(text, what, name, error=ConfigError)


def config_dir():
    """
    Return the directory holding the package's config files.

    An installed package (colcon or pip) finds it in ``share/cpg_gait/config``; a source
    checkout in ``config/`` beside the package.
    """
    here = Path(__file__).resolve().parent
    candidates = [here.parents[1] / 'config']
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.insert(0, Path(get_package_share_directory('cpg_gait')) / 'config')
    except Exception:  # noqa: B902 - not installed through ament, or ament absent
        pass
    import sys
    candidates.append(Path(sys.prefix) / 'share' / 'cpg_gait' / 'config')
    for candidate in candidates:
        if (candidate / 'hip_knee.yaml').is_file():
            return candidate
    raise ConfigError('cannot find the cpg_gait config directory (looked in '
                      + ', '.join(str(c) for c in candidates) + ')')


def default_network_path():
    """Return the path of the package's default network, the paper's hip-knee preset."""
    return config_dir() / 'hip_knee.yaml'
