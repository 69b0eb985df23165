"""
Synthetic networks built in code, for tests and benchmarks of how the core scales.

The paper's own networks are data (``config/*.yaml``); these are generated because their size
is the parameter being studied.
"""

from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import Network
import numpy as np


def ring_network(n, unit='deg', closed=True):
    """
    Return a network of n oscillators chaining the paper's couplings (for scale tests).

    Oscillators alternate hip-like (ω, δ = 0.1, A = 50) and knee-like (2ω, δ = 0.01, A = 29)
    roles; each knee is cross-coupled to its hip neighbours (c = 0.001 both ways) and
    same-frequency coupled to the next knee (c = 0.1), in a ring when ``closed``.
    """
    if n < 2:
        raise ConfigError('a ring needs at least 2 oscillators')
    multiple = np.array([1 if k % 2 == 0 else 2 for k in range(n)])
    delta = np.where(multiple == 1, 0.1, 0.01)
    amplitude = np.where(multiple == 1, 50.0, 29.0)[None, :]
    offset = np.where(multiple == 1, 0.0, 20.0)[None, :]
    same = np.zeros((n, n))
    cross = np.zeros((n, n))
    for k in range(n):
        for j in (k - 1, k + 1):
            if not closed and not 0 <= j < n:
                continue
            j %= n
            if j == k:
                continue
            if multiple[k] != multiple[j]:
                cross[k, j] = 0.001
        if multiple[k] == 2:
            j = k + 2
            if closed or j < n:
                j %= n
                if j != k and multiple[j] == 2:
                    same[k, j] = same[j, k] = 0.1
    return Network(names=tuple(f'theta{k}' for k in range(n)), joints=tuple(range(n)),
                   multiple=multiple, delta=delta, amplitude=amplitude, offset=offset,
                   phase=np.zeros(n), same=same, cross=cross, unit=unit, omega=1.0, hip=None)
