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


@dataclass(frozen=True)
class Ramp:
    """
    A smooth change of (ω, A_h) from ``(omega[0], hip_amplitude[0])`` to the second values.

    Attributes
    ----------
    start: simulated time [s] at which the ramp begins.
    duration: its length [s]; 0 jumps at once.
    omega: (from, to) hip frequency [rad/s].
    hip_amplitude: (from, to) A_h in the network's unit, or (None, None) without a hip.

    """

    start: float
    duration: float
    omega: tuple
    hip_amplitude: tuple

    @property
    def end(self):
        """Return the time [s] at which the ramp reaches its target."""
        return self.start + self.duration

    def at(self, t):
        """Return (ω, A_h, done) on the ramp at time ``t``."""
        s = 1.0 if self.duration <= 0 else smoothstep((t - self.start) / self.duration)
        a0, a1 = self.hip_amplitude
        return (self.omega[0] + s * (self.omega[1] - self.omega[0]),
                None if a0 is None else a0 + s * (a1 - a0), s >= 1.0)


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
