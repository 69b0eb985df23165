"""
The command-line values of ``cpg_sim``: numbers checked against the node's ranges.

Shared by its sub-commands (:mod:`cpg_gait.cli.cpg_sim`, :mod:`cpg_gait.cli.walk`); a bad value
raises :class:`UsageError` with the value named, which ``cpg_sim`` prints as one line and exit 2.
"""

import argparse
import math

from cpg_gait.robot.inputs import SPECS

#: The node's ranges (cpg_gait.robot.inputs), where the gait is calibrated to its targets.
OMEGA_RANGE = (SPECS['omega'].low, SPECS['omega'].high)
HIP_AMPLITUDE_DEG_RANGE = tuple(round(math.degrees(v), 6) for v in (
    SPECS['hip_amplitude'].low, SPECS['hip_amplitude'].high))


class UsageError(Exception):
    """A bad command-line value; the message names it."""


class Parser(argparse.ArgumentParser):
    """An argument parser that raises :class:`UsageError` instead of exiting."""

    def error(self, message):
        """Raise the message as a :class:`UsageError`."""
        raise UsageError(message)


def number(text, name, low=None, high=None, low_open=False):
    """Return ``text`` as a finite float within [low, high] (``low`` excluded if open)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UsageError(f'{name} must be a number, got {text!r}') from None
    if not math.isfinite(value):
        raise UsageError(f'{name} must be finite, got {text!r}')
    if low is not None and (value < low or (low_open and value == low)):
        raise UsageError(f'{name} must be {">" if low_open else ">="} {low:g}, got {text!r}')
    if high is not None and value > high:
        raise UsageError(f'{name} must be <= {high:g}, got {text!r}')
    return value


def omega(text):
    """Return ``text`` as ω [rad/s] within the node's range."""
    return number(text, 'omega', *OMEGA_RANGE)


def hip_amplitude_deg(text):
    """Return ``text`` as A_h [deg] within the node's range."""
    return number(text, 'hip amplitude [deg]', *HIP_AMPLITUDE_DEG_RANGE)


def remove_ros_args(argv):
    """
    Return ``argv`` without its ``--ros-args ... [--]`` sections, as rclpy's utility does.

    ``cpg_sim`` takes no ROS arguments but is started beside nodes that do (a launch file
    passes them to every process); the command line stays free of rclpy.
    """
    kept, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif inside and arg == '--':
            inside = False
        elif not inside:
            kept.append(arg)
    return kept
