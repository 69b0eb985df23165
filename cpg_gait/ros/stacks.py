"""
A hung process can say where: ``STACKS_SIGNAL`` (SIGUSR1) prints every thread's stack.

``cpg_node`` and ``walker_sim`` install it at start; ``cpg_demo`` sends it to a child that
outlives its SIGINT, before the SIGTERM, so that the log shows where the child was held (a
main thread held in a C call never runs the Python handler of SIGINT or SIGTERM, but
:mod:`faulthandler` writes the stacks from its C handler). The process goes on after it.
"""

import faulthandler
import io
import signal
import sys

STACKS_SIGNAL = signal.SIGUSR1


def print_stacks_on_signal():
    """Install the handler (on stderr); return False where stderr has no file (a capture)."""
    try:
        faulthandler.register(STACKS_SIGNAL, file=sys.stderr, all_threads=True)
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return False
    return True
