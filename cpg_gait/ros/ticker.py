"""
A publishing thread that ticks at a rate on a node's clock, beside the executor.

An rclpy timer at 1 kHz costs the executor a new wait set every tick: the single-threaded
executor then spends about three times the CPU of the work itself, and the EventsExecutor,
which is cheaper, runs its events in arrival order, so a flood on any subscription starves
the timer. This thread keeps time on its own: the executor only serves parameters, services
and subscriptions, whichever executor it is.

On the system clock the thread sleeps to each deadline of the steady clock; with
``use_sim_time`` it waits for ``/clock`` (a jump callback wakes it on every new time) and
ticks when the simulated time reaches the deadline. As an rcl timer does, a late tick does
not make up the periods it missed, and a clock that jumps back restarts the schedule.

The callback runs with the ticker's lock held; everything else that touches the same state
(the executor's callbacks) takes that lock too.
"""

import threading
import time

from rclpy.clock import JumpThreshold
from rclpy.duration import Duration

#: Longest wait [s] between two looks at the clock, so that a stop is never missed.
POLL_S = 0.1


class Ticker:
    """
    Call ``callback()`` at ``rate`` Hz on ``node``'s clock, in a thread of its own.

    Parameters
    ----------
    node: the rclpy node whose clock (system or simulated) sets the ticks.
    rate: ticks per second [Hz].
    callback: called with ``lock`` held; an exception from it stops the thread and is kept
        in :attr:`error` (the executor's loop checks it).
    lock: the lock that everything else touching the callback's state takes too (a new
        ``RLock`` by default).

    """

    def __init__(self, node, rate, callback, lock=None):
        self.lock = threading.RLock() if lock is None else lock
        self.error = None
        self._clock = node.get_clock()
        self._context = node.context
        self._callback = callback
        self._period_ns = round(1e9 / rate)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._last = None  # (steady ns, clock ns) of the last tick
        self._replan = False  # the rate changed: the next deadline is the last tick + period
        self._thread = threading.Thread(target=self._run, name='cpg_ticker', daemon=True)
        # every new /clock (and a switch of clock) wakes a thread waiting on simulated time
        self._jump = self._clock.create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1),
                          min_backward=Duration(nanoseconds=-1), on_clock_change=True),
            post_callback=lambda _jump: self._wake.set())

    def start(self):
        """Start ticking: the first tick is at once."""
        self._thread.start()

    def stop(self, timeout=2.0):
        """Stop the thread and wait for it (at most ``timeout`` s)."""
        self._stop.set()
        self._wake.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout)
        if self._jump is not None:
            self._jump.unregister()
            self._jump = None

    def set_rate(self, rate):
        """Tick at ``rate`` Hz from now on; a tick overdue at the new rate happens at once."""
        self._period_ns = round(1e9 / rate)
        self._replan = True
        self._wake.set()

    def _run(self):
        next_steady = time.monotonic_ns()
        next_clock = None
        try:
            while not self._stop.is_set() and self._context.ok():
                period = self._period_ns
                if self._replan and self._last is not None:
                    self._replan = False
                    next_steady = self._last[0] + period
                    next_clock = self._last[1] + period if next_clock is not None else None
                if self._clock.ros_time_is_active:
                    now = self._clock.now().nanoseconds
                    if now and (next_clock is None or now < next_clock - 2 * period):
                        next_clock = now  # the first simulated time, or it jumped back
                    if now and now >= next_clock:
                        self._tick()
                        next_clock = _after(next_clock, now, period)
                    else:
                        self._wake.wait(POLL_S)
                        self._wake.clear()
                    continue
                next_clock = None
                now = time.monotonic_ns()
                if now >= next_steady:
                    self._tick()
                    next_steady = _after(next_steady, now, period)
                else:
                    self._wake.wait(min((next_steady - now) * 1e-9, POLL_S))
                    self._wake.clear()
        except Exception as err:  # noqa: B902 - handed to the executor's loop
            self.error = err

    def _tick(self):
        with self.lock:
            if not self._stop.is_set():
                self._last = (time.monotonic_ns(), self._clock.now().nanoseconds)
                self._callback()


def _after(deadline, now, period):
    """Return the first deadline after ``now`` on the grid ``deadline + k·period``."""
    deadline += period
    if deadline <= now:  # late: skip the missed periods, as an rcl timer does
        deadline += ((now - deadline) // period + 1) * period
    return deadline
