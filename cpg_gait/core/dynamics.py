"""
The network's equations of motion and one fixed step of classical Runge-Kutta (RK4).

Solved for the accelerations, the network equation of :mod:`cpg_gait.core.network` reads::

    θ̈h = δh (1 − qh θ̇h²) θ̇h − Ωh² (θh − θho)
         + Σi c×[h,i] θ̇i (θi − θio) + Σk c=[h,k] (θ̇h − θ̇k)

Two classes evaluate it with the same arithmetic:

* :class:`ScalarDynamics` for small networks (n ≤ ``SCALAR_LIMIT``): a step function generated
  for the network's coupling structure, unrolled in plain Python floats (the way sympy's
  ``lambdify`` builds code), since numpy's per-call overhead dominates at n = 3 (~6 µs a step
  against ~25 µs);
* :class:`VectorDynamics` for large networks: numpy arrays with sparse coupling matrices,
  cost linear in n.

:func:`make_dynamics` picks one. States are flat sequences ``(θ1 … θn, θ̇1 … θ̇n)``: a tuple of
floats on the scalar path, a numpy array on the vector path.
"""

import functools
import math

from cpg_gait.core.network import ConfigError, unit_factor
import numpy as np

# the unrolled scalar step is cheaper than numpy's per-call overhead up to about n = 60
# (bench/bench_scale.py); above, the numpy path with sparse couplings
SCALAR_LIMIT = 48


#: Largest product of a network's fastest rate and the step size. RK4 is stable up to 2.8 on
#: the imaginary axis, but its own damping of a limit cycle grows as (rate·dt)^5: at 0.2 it
#: moves the knees' amplitude by less than 0.1 %.
MAX_RATE_STEP = 0.2


class UnitMismatch(ValueError):
    """Parameters computed for one angle unit met a network or state in another."""


def oscillator_rates(network, params):
    """
    Return the largest rate [1/s] of each oscillator's linearised equation on its motion.

    For each oscillator and half: Ω, the Rayleigh term's δ·(1 + 3 q θ̇²) at its peak
    velocity m ω |A|, and the couplings' row sums (Gershgorin discs: 2|c=| and
    |c×|·(span + m ω span) of the driving oscillator). The step size times this is what RK4's
    accuracy and stability depend on. ``params`` is the list of per-half parameters.
    """
    n = network.size
    rates = np.zeros(n)
    h_s, _, c_s = network.same_pairs
    h_x, i_x, c_x = network.cross_pairs
    same = np.bincount(h_s, 2.0 * np.abs(c_s), n)
    with np.errstate(over='ignore', invalid='ignore'):
        for p in params:
            w = network.multiple * p.omega
            span = np.abs(p.amplitude) + np.abs(p.offset - np.mean(p.offset))
            rayleigh = network.delta * (1.0 + 3.0 * p.q * (w * p.amplitude) ** 2)
            cross = np.bincount(h_x, np.abs(c_x) * span[i_x] * (1.0 + w[i_x]), n)
            total = p.Omega + rayleigh + same + cross
            rates = np.maximum(rates, np.where(np.isfinite(total), total, np.inf))
    return rates


def check_integrable(network, params, dt):
    """
    Raise ConfigError, with the reason, unless ``dt`` integrates this motion faithfully.

    The fastest oscillator's rate (:func:`oscillator_rates`) times ``dt`` must be finite and
    at most ``MAX_RATE_STEP``, and every oscillator's wanted motion θo ± A must stay within
    ±π rad (converted from the network's unit): anything wider is not a joint angle, and
    usually a network written in degrees but declared in radians.
    """
    rates = oscillator_rates(network, params)
    k = int(np.argmax(rates))
    if not rates[k] * dt <= MAX_RATE_STEP:
        raise ConfigError(
            f'{network.names[k]} moves too fast to integrate: its rate {rates[k]:.4g} 1/s '
            f'(Omega, delta, q and couplings at omega {params[0].omega:g} rad/s) times the step '
            f'{dt:g} s is {rates[k] * dt:.3g} > {MAX_RATE_STEP:g}'
            + (f'; a step <= {MAX_RATE_STEP / rates[k]:.3g} s would do'
               if math.isfinite(rates[k]) else ''))
    to_rad = unit_factor(network.unit, 'rad')
    for p in params:
        reach = (np.abs(p.offset) + np.abs(p.amplitude)) * to_rad
        k = int(np.argmax(reach))
        if not reach[k] <= math.pi:
            raise ConfigError(
                f'{network.names[k]} would swing to {reach[k]:.4g} rad (offset '
                f'{p.offset[k]:g} and amplitude {p.amplitude[k]:g} {network.unit}), beyond '
                f'+-pi rad: not a joint angle (is the unit {network.unit!r} right?)')


def rk4_step(fun, y, h):
    """Advance ``y' = fun(y)`` by one classical RK4 step of size ``h`` (pure function)."""
    k1 = fun(y)
    k2 = fun(y + 0.5 * h * k1)
    k3 = fun(y + 0.5 * h * k2)
    k4 = fun(y + h * k3)
    return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _generate_scalar_step(n, same_pairs, cross_pairs):
    """Return Python source of an unrolled RK4 step for this coupling structure."""
    def accelerations(xs, vs):
        out = []
        for h in range(n):
            terms = [f'd{h}*(1.0-q{h}*{vs[h]}*{vs[h]})*{vs[h]}-W{h}*({xs[h]}-o{h})']
            terms += [f'+c{j}*{vs[i]}*({xs[i]}-o{i})'
                      for j, (a, i) in enumerate(cross_pairs) if a == h]
            terms += [f'+s{j}*({vs[h]}-{vs[k]})'
                      for j, (a, k) in enumerate(same_pairs) if a == h]
            out.append(''.join(terms))
        return out

    x = [f'x{i}' for i in range(n)]
    v = [f'v{i}' for i in range(n)]
    names = [f'{p}{i}' for p in 'dqWo' for i in range(n)]
    names += [f's{j}' for j in range(len(same_pairs))]
    names += [f'c{j}' for j in range(len(cross_pairs))]
    body = ['def step(y, h, P):',
            f'    ({", ".join(x + v)},) = y',
            f'    ({", ".join(names)},) = P',
            '    hh = 0.5 * h']
    stages = [(x, v)]
    for stage, (prefix, factor) in enumerate((('2', 'hh'), ('3', 'hh'), ('4', 'h'))):
        xs, vs = stages[-1]
        acc = accelerations(xs, vs)
        body += [f'    a{stage + 1}_{i} = {acc[i]}' for i in range(n)]
        body += [f'    X{prefix}_{i} = x{i} + {factor}*{vs[i]}' for i in range(n)]
        body += [f'    V{prefix}_{i} = v{i} + {factor}*a{stage + 1}_{i}' for i in range(n)]
        stages.append(([f'X{prefix}_{i}' for i in range(n)],
                       [f'V{prefix}_{i}' for i in range(n)]))
    acc = accelerations(*stages[-1])
    body += [f'    a4_{i} = {acc[i]}' for i in range(n)]
    body.append('    h6 = h / 6.0')
    new_x = [f'x{i}+h6*(v{i}+2.0*V2_{i}+2.0*V3_{i}+V4_{i})' for i in range(n)]
    new_v = [f'v{i}+h6*(a1_{i}+2.0*a2_{i}+2.0*a3_{i}+a4_{i})' for i in range(n)]
    body.append(f'    return ({", ".join(new_x + new_v)},)')
    return '\n'.join(body) + '\n'


@functools.lru_cache(maxsize=64)
def _compiled_scalar_step(n, same_pairs, cross_pairs):
    """Return the compiled step of this coupling structure, shared by every network with it."""
    source = _generate_scalar_step(n, same_pairs, cross_pairs)
    namespace = {}
    exec(compile(source, f'<cpg_gait step n={n}>', 'exec'), namespace)  # noqa: S102
    return namespace['step']


def make_dynamics(network, vectorised=None):
    """
    Return the equations of motion of ``network`` on the path that suits its size.

    ``vectorised`` forces the numpy path (True) or the scalar path (False); by default the
    scalar path is used for n ≤ ``SCALAR_LIMIT``.
    """
    vectorised = network.size > SCALAR_LIMIT if vectorised is None else bool(vectorised)
    return VectorDynamics(network) if vectorised else ScalarDynamics(network)


class _Dynamics:
    """What both paths share: the network's structure and the unit check of coefficients."""

    vectorised = None

    def __init__(self, network):
        self.size = network.size
        self._same_pairs = list(zip(*network.same_pairs[:2]))
        self._cross_pairs = list(zip(*network.cross_pairs[:2]))

    @staticmethod
    def _check_unit(network, params):
        if params.unit != network.unit:
            raise UnitMismatch(f'q was computed for angles in {params.unit!r} but the network '
                               f'is in {network.unit!r}: q scales with the angle unit squared')


class ScalarDynamics(_Dynamics):
    """
    The scalar path: an RK4 step generated and unrolled for one coupling structure.

    ``step(y, h, coefficients)`` is that generated function (an attribute, not a method, so
    that the hot loop calls it without a bound-method indirection); states are tuples of
    floats and coefficients the flat tuple :meth:`coefficients` packs.
    """

    vectorised = False

    def __init__(self, network):
        super().__init__(network)
        self.step = _compiled_scalar_step(self.size, tuple(self._same_pairs),
                                          tuple(self._cross_pairs))

    def coefficients(self, network, params):
        """
        Pack δ, q, Ω², θo and the couplings of ``network`` for :attr:`step`.

        ``network`` must have the structure this object was built for (its coupling values
        may differ, e.g. scaled to zero).
        """
        self._check_unit(network, params)
        values = [float(v) for v in network.delta]
        values += [float(v) for v in params.q]
        values += [float(v) ** 2 for v in params.Omega]
        values += [float(v) for v in params.offset]
        values += [float(network.same[h, k]) for h, k in self._same_pairs]
        values += [float(network.cross[h, i]) for h, i in self._cross_pairs]
        return tuple(values)

    def derivative(self, y, coefficients):
        """Return dy/dt = (θ̇, θ̈) as a numpy array (for reference solvers)."""
        y = np.asarray(y, dtype=float)
        c = coefficients
        n = self.size
        x, v = y[:n], y[n:]
        d, q, w2, o = (np.array(c[k * n:(k + 1) * n]) for k in range(4))
        rest = c[4 * n:]
        acc = d * (1.0 - q * v * v) * v - w2 * (x - o)
        for j, (h, k) in enumerate(self._same_pairs):
            acc[h] += rest[j] * (v[h] - v[k])
        rest = rest[len(self._same_pairs):]
        for j, (h, i) in enumerate(self._cross_pairs):
            acc[h] += rest[j] * v[i] * (x[i] - o[i])
        return np.concatenate([v, acc])

    def state(self, positions, velocities):
        """Return the state as a tuple of 2n floats from position/velocity sequences."""
        return tuple(float(v) for v in positions) + tuple(float(v) for v in velocities)


class VectorDynamics(_Dynamics):
    """The numpy path: arrays and sparse coupling matrices, cost linear in n."""

    vectorised = True

    def __init__(self, network):
        super().__init__(network)
        self._sparse = None

    def coefficients(self, network, params):
        """Return the arrays of δ, q, Ω², θo and the sparse couplings of ``network``."""
        self._check_unit(network, params)
        if self._sparse is None or self._sparse[0] is not network.same \
                or self._sparse[1] is not network.cross:
            self._sparse = (network.same, network.cross) + _sparse_couplings(network)
        return _VectorCoefficients(network, params, *self._sparse[2:])

    def step(self, y, h, coefficients):
        """Advance the state ``y`` by one RK4 step of ``h`` seconds."""
        return rk4_step(lambda s: _vector_derivative(s, coefficients), y, h)

    def derivative(self, y, coefficients):
        """Return dy/dt = (θ̇, θ̈) as a numpy array."""
        return _vector_derivative(np.asarray(y, dtype=float), coefficients)

    def state(self, positions, velocities):
        """Return the state as a numpy array from position/velocity sequences."""
        return np.concatenate([np.asarray(positions, float), np.asarray(velocities, float)])


def _sparse_couplings(network):
    """Return the coupling matrices as scipy CSR matrices and the row sums of c=."""
    from scipy import sparse  # only large networks need it: keeps the node's start light
    return (sparse.csr_matrix(network.cross), sparse.csr_matrix(network.same),
            np.asarray(network.same.sum(axis=1), float))


class _VectorCoefficients:
    """Arrays for the numpy path: δ, q, Ω², θo and sparse coupling matrices."""

    def __init__(self, network, params, cross, same, same_rowsum):
        self.n = network.size
        self.delta = np.asarray(network.delta, float)
        self.q = np.asarray(params.q, float)
        self.omega_sq = np.asarray(params.Omega, float) ** 2
        self.offset = np.asarray(params.offset, float)
        self.cross, self.same, self.same_rowsum = cross, same, same_rowsum


def _vector_derivative(y, c):
    n = c.n
    x, v = y[:n], y[n:]
    disp = x - c.offset
    acc = (c.delta * (1.0 - c.q * v * v) * v - c.omega_sq * disp
           + c.cross @ (v * disp) + c.same_rowsum * v - c.same @ v)
    return np.concatenate([v, acc])
