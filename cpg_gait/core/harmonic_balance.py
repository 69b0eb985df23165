"""
Harmonic balance: the oscillator parameters q_i and Ω_i that make a wanted motion a solution.

Oscillator h is wanted to move as θh = θho + Ah cos(wh t + αh) with wh = mh ω (eqs 4, 9-11).
Inserting that into the network equation (see :mod:`cpg_gait.core.network`) and keeping the first
harmonic of each oscillator gives, with Sh the same-frequency and Xh the cross-frequency sum,

    qh  = 4 / (3 wh² Ah²) · [1 + (Sh + Xh) / (δh Ah)]
    Ωh² = wh² + (1/Ah) Σi c×[h,i] (wi Ai² / 2) sin(αh − 2αi)
              − (wh/Ah) Σk c=[h,k] Ak sin(αh − αk)

    Sh = Σk c=[h,k] (Ah − [mk = mh] Ak cos(αh − αk))
    Xh = Σi [2 mi = mh] c×[h,i] (wi Ai² / (2 wh)) cos(αh − 2αi)

A cross term θ̇i (θi − θio) oscillates at 2 wi and so only acts on an oscillator at 2 wi; a
same-frequency term's θ̇k part only acts on an oscillator of the same frequency. With all mh = 1
these are eqs 6-7; for an ω/2ω pair they are eqs 12-13; for the hip-knee network with α = 0
they reduce to eqs 20-25 (shown in ``test/test_harmonic_balance.py``).

:func:`first_harmonic_residual` checks any parameter set numerically, independently of these
formulas, by projecting the equation residual of the wanted motion on each oscillator's
first harmonic.
"""

from dataclasses import dataclass
import math

from cpg_gait.core.network import ConfigError
import numpy as np


@dataclass(frozen=True, eq=False)
class OscillatorParameters:
    """
    q_i and Ω_i for one half of the cycle, with the targets they were computed for.

    Attributes
    ----------
    q: Rayleigh coefficient q_i (unit⁻² s²), shape (n,).
    Omega: natural frequency Ω_i [rad/s], shape (n,).
    amplitude: wanted amplitude A_i in ``unit``.
    offset: wanted offset θio in ``unit``.
    omega: hip frequency ω [rad/s] they hold for.
    unit: the angle unit q belongs to; never use q with states in another unit.

    """

    q: np.ndarray
    Omega: np.ndarray
    amplitude: np.ndarray
    offset: np.ndarray
    omega: float
    unit: str


def oscillator_parameters(network, omega, half=0, amplitude=None):
    """
    Return q_i and Ω_i (eqs 6-7, 12-13) for one half of the cycle of ``network``.

    ``omega`` is the hip frequency ω [rad/s], ``half`` the row of the amplitude/offset
    table (0 or 1), ``amplitude`` optional wanted amplitudes A_i (in ``network.unit``)
    instead of the network's row. Raises ConfigError, naming the oscillator, when no
    Rayleigh oscillator can have this motion (q ≤ 0 or Ω² ≤ 0).
    """
    if not (isinstance(omega, (int, float)) and math.isfinite(omega) and omega > 0):
        raise ConfigError(f'omega must be a finite number > 0, got {omega!r}')
    amp = network.amplitude[half] if amplitude is None else np.asarray(amplitude, dtype=float)
    offset = network.offset[half]
    n = network.size
    m = network.multiple
    w = m * omega
    alpha = network.phase
    # sums over the non-zero couplings only (O(couplings), not O(n²), for large networks)
    h, k, c = network.same_pairs
    same_freq = m[h] == m[k]                          # [mk = mh]
    s_sum = np.bincount(h, c * (amp[h] - same_freq * amp[k] * np.cos(alpha[h] - alpha[k])), n)
    same_sin = np.bincount(h, c * same_freq * amp[k] * np.sin(alpha[h] - alpha[k]), n)
    h, i, c = network.cross_pairs
    driven = 2 * m[i] == m[h]                         # [2 mi = mh]
    cross_amp = c * driven * (w[i] * amp[i] ** 2 / 2.0)
    x_sum = np.bincount(h, cross_amp * np.cos(alpha[h] - 2.0 * alpha[i]), n) / w
    cross_sin = np.bincount(h, cross_amp * np.sin(alpha[h] - 2.0 * alpha[i]), n)
    with np.errstate(over='ignore'):  # huge δ or A: checked by the caller's step check
        q = 4.0 / (3.0 * w ** 2 * amp ** 2) * (1.0 + (s_sum + x_sum) / (network.delta * amp))
        omega_sq = w ** 2 + cross_sin / amp - w / amp * same_sin
    bad = ~((q > 0) & np.isfinite(q) & (omega_sq > 0) & np.isfinite(omega_sq))
    for h in np.flatnonzero(bad)[:1]:  # name the first oscillator that cannot have it
        if not (np.isfinite(q[h]) and q[h] > 0):
            raise ConfigError(
                f'{network.names[h]}: the wanted motion needs q = {q[h]:.4g} <= 0 at '
                f'omega = {omega:g} rad/s (amplitude {amp[h]:g} {network.unit}); '
                f'no Rayleigh oscillator has this limit cycle')
        if not (np.isfinite(omega_sq[h]) and omega_sq[h] > 0):
            raise ConfigError(f'{network.names[h]}: the wanted motion needs Omega^2 = '
                              f'{omega_sq[h]:.4g} <= 0 at omega = {omega:g} rad/s')
    return OscillatorParameters(q=q, Omega=np.sqrt(omega_sq), amplitude=amp, offset=offset,
                                omega=float(omega), unit=network.unit)


def first_harmonic_residual(network, params, samples=512):
    """
    Project the equation residual of the wanted motion on each first harmonic.

    The wanted motion θh = θho + Ah cos(mh ω t + αh) is put into the network equation with
    the given q and Ω; the residual's Fourier coefficients at each oscillator's own
    frequency mh ω are returned, shape (n, 2) as (cos, sin) parts, relative to Ah wh².
    Zero means the parameters balance the first harmonic: this checks a set of q and Ω, or a
    coupling structure, without trusting the closed-form formulas.
    """
    omega = params.omega
    period = 2.0 * math.pi / omega
    t = np.arange(samples) * period / samples
    m = network.multiple[:, None]
    w = m * omega
    phi = w * t[None, :] + network.phase[:, None]
    amp = params.amplitude[:, None]
    theta = params.offset[:, None] + amp * np.cos(phi)
    dtheta = -w * amp * np.sin(phi)
    ddtheta = -w ** 2 * amp * np.cos(phi)
    disp = theta - params.offset[:, None]
    residual = (ddtheta - network.delta[:, None] * (1 - params.q[:, None] * dtheta ** 2) * dtheta
                + params.Omega[:, None] ** 2 * disp
                - network.cross @ (dtheta * disp)
                - (network.same.sum(1)[:, None] * dtheta - network.same @ dtheta))
    out = np.empty((network.size, 2))
    scale = (np.abs(params.amplitude) * (network.multiple * omega) ** 2)
    for h in range(network.size):
        out[h, 0] = 2.0 * np.mean(residual[h] * np.cos(phi[h])) / scale[h]
        out[h, 1] = 2.0 * np.mean(residual[h] * np.sin(phi[h])) / scale[h]
    return out
