"""The robot-facing logic between the pattern generator and a robot: maps, skill, checks."""
