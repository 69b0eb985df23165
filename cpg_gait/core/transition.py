"""
A change of gait while running: the ramp of (ω, A_h) and the phase-preserving state map.

Changing ω or A_h at once would leave the state on the old limit cycle while the parameters
belong to the new one: the oscillators then collapse towards their new cycle over many
periods (a naive ω 1 → 2 change loses half the hip amplitude for about 12 cycles). Instead
(ω, A_h) follow a smoothstep ramp, and at each parameter update the state is mapped so that
every oscillator keeps its phase and its amplitude relative to the target:

* every frequency is a multiple of ω, so each θ̇ is scaled by ω'/ω;
* the hip's displacement θ9 − θ9o and its velocity are scaled by A_h'/A_h.

Positions move continuously; nothing here knows about time steps or units.
"""

from dataclasses import dataclass


def smoothstep(s):
    """Return 3s² − 2s³ of ``s`` clipped to [0, 1]: no kink where a ramp begins or ends."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def _hermite(u, x0, m0, x1):
    """Return the cubic from (x0, slope m0 per unit u) to (x1, slope 0) at u ∈ [0, 1]."""
    uu = u * u
    return x0 + (3.0 * uu - 2.0 * uu * u) * (x1 - x0) + (uu * u - 2.0 * uu + u) * m0


def _hermite_rate(u, x0, m0, x1):
    """Return the derivative per unit u of :func:`_hermite`."""
    return (6.0 * u - 6.0 * u * u) * (x1 - x0) + (3.0 * u * u - 4.0 * u + 1.0) * m0


@dataclass(frozen=True)
class Ramp:
    """
    A smooth change of (ω, A_h) from ``(omega[0], hip_amplitude[0])`` to the second values.

    From rest it is the smoothstep. A ramp that replaces one under way starts at its rates
    (``rates``, per second: :meth:`continued`), so that a target changed again and again (a
    cmd_vel that varies slightly at 20 Hz) still gets there: a smoothstep restarted from
    slope zero each time never did. Each value follows the cubic Hermite from its value and
    rate to its target with slope zero, never beyond the target (the rate is dropped when it
    points away from it, and the duration shortened where it would carry the value past).

    Attributes
    ----------
    start: simulated time [s] at which the ramp begins.
    duration: its length [s]; 0 jumps at once.
    omega: (from, to) hip frequency [rad/s].
    hip_amplitude: (from, to) A_h in the network's unit, or (None, None) without a hip.
    rates: (dω/dt, dA_h/dt) at the start [per s]; (0, 0) from rest.

    """

    start: float
    duration: float
    omega: tuple
    hip_amplitude: tuple
    rates: tuple = (0.0, 0.0)

    @classmethod
    def continued(cls, previous, t, duration, omega, hip_amplitude):
        """
        Return the ramp from ``omega[0]``, ``hip_amplitude[0]`` at ``t`` carrying on ``previous``.

        ``previous`` is the ramp under way (or None: from rest); its rates at ``t`` become the
        new ramp's start rates where they point at the new targets.
        """
        duration = float(duration)
        if previous is None or duration <= 0.0:
            return cls(t, duration, omega, hip_amplitude)
        rates = []
        for (x0, x1), rate in zip((omega, hip_amplitude), previous.rates_at(t)):
            if x0 is None or rate == 0.0 or (x1 - x0) * rate <= 0.0:
                rates.append(0.0)
                continue
            # a monotone cubic needs m0 ≤ 3·(x1 − x0): shorten the ramp rather than overshoot
            duration = min(duration, 3.0 * (x1 - x0) / rate)
            rates.append(rate)
        return cls(t, duration, omega, hip_amplitude, tuple(rates))

    @property
    def end(self):
        """Return the time [s] at which the ramp reaches its target."""
        return self.start + self.duration

    def at(self, t):
        """Return (ω, A_h, done) on the ramp at time ``t``."""
        if self.duration <= 0:
            return self.omega[1], self.hip_amplitude[1], True
        u = min(max((t - self.start) / self.duration, 0.0), 1.0)
        a0, a1 = self.hip_amplitude
        w_rate, a_rate = self.rates
        return (_hermite(u, self.omega[0], w_rate * self.duration, self.omega[1]),
                None if a0 is None else _hermite(u, a0, a_rate * self.duration, a1),
                u >= 1.0)

    def rates_at(self, t):
        """Return (dω/dt, dA_h/dt) [per s] on the ramp at time ``t`` (0 beyond it)."""
        if self.duration <= 0 or t >= self.end:
            return 0.0, 0.0
        u = max((t - self.start) / self.duration, 0.0)
        a0, a1 = self.hip_amplitude
        w_rate, a_rate = self.rates
        return (_hermite_rate(u, self.omega[0], w_rate * self.duration, self.omega[1])
                / self.duration,
                0.0 if a0 is None else
                _hermite_rate(u, a0, a_rate * self.duration, a1) / self.duration)


def map_state(theta, dtheta, omega_ratio, hip=None, hip_offset=0.0, amplitude_ratio=1.0):
    """
    Return (θ, θ̇) mapped onto a new gait so that every oscillator keeps its phase.

    Parameters
    ----------
    theta, dtheta : sequence of float
        The state before the update.
    omega_ratio : float
        ω'/ω: every velocity is scaled by it.
    hip : int or None
        Index of the hip oscillator whose amplitude changes.
    hip_offset : float
        The hip's θ9o, the centre its displacement is scaled about.
    amplitude_ratio : float
        A_h'/A_h: the hip's displacement and velocity are scaled by it.

    Returns
    -------
    (list of float, list of float)

    """
    theta = [float(v) for v in theta]
    dtheta = [float(v) * omega_ratio for v in dtheta]
    if hip is not None and amplitude_ratio != 1.0:
        theta[hip] = hip_offset + (theta[hip] - hip_offset) * amplitude_ratio
        dtheta[hip] *= amplitude_ratio
    return theta, dtheta
