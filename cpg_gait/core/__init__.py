"""The paper's model: Rayleigh oscillators, their coupling and the pattern generator (numpy)."""
