"""
The trajectory look-ahead of ``cpg_node``: what it costs, and a thread of its own to run it.

One JointTrajectory integrates the gait ``trajectory_horizon`` ahead and maps each of its
``trajectory_points``. Done in the publishing tick, with the node's lock, a 1000-point
look-ahead over 2 s (16.9 ms) at 50 Hz took the node from 100 to 63 Hz, and 10-point ones at
2000 Hz to 67 Hz, without a word.

:func:`look_ahead_cost` estimates one look-ahead's CPU from the settings (measured by
``bench/bench_hardening.py``: the larger of a cost per point and a cost per second of
horizon, which overlap since each point is one step of the integration). The robot outputs
refuse at start-up what takes more than :data:`REFUSE_SHARE` of a core at the rate asked
for, and warn above :data:`WARN_SHARE`. :class:`LookAhead` then runs each look-ahead on a
copy of the generator in a thread of its own, without the lock: the tick only copies the
state (a few µs) and hands it over. The latest request wins: one that comes while the
previous one is being computed replaces any not yet started (a slow look-ahead lowers the
trajectory rate, never the tick rate). Python's GIL still shares one core between the two
threads, hence the budget.
"""

import threading

#: CPU [s] per point of a look-ahead (the map and one step of the integration each).
POINT_COST_S = 15e-6
#: CPU [s] per second of horizon (the integration at its own step).
HORIZON_COST_S = 3.8e-3
#: Fixed CPU [s] of one look-ahead (copy, message).
BASE_COST_S = 30e-6
#: Share of one core above which the look-ahead is refused at start-up.
REFUSE_SHARE = 0.5
#: Share of one core above which it is accepted with a WARN.
WARN_SHARE = 0.2
#: Longest wait [s] of the thread between two looks at its stop flag.
POLL_S = 0.1


def look_ahead_cost(points, horizon):
    """Return the estimated CPU [s] of one look-ahead of ``points`` over ``horizon`` [s]."""
    return BASE_COST_S + max(POINT_COST_S * points, HORIZON_COST_S * horizon)


def look_ahead_words(points, horizon, rate):
    """
    Return (share, refusal or None, warning or None) for look-aheads at ``rate`` [Hz].

    ``share`` is the estimated share of one core; the refusal and the warning are the line
    to log, naming the settings and what would fit.
    """
    cost = look_ahead_cost(points, horizon)
    share = cost * rate
    what = (f'{points}-point trajectories over {horizon:g} s at {rate:g} Hz take about '
            f'{cost * 1e3:.3g} ms each, {100 * share:.0f} % of a core')
    fits = REFUSE_SHARE / cost
    if share > REFUSE_SHARE:
        return share, (f'{what}: more than the {100 * REFUSE_SHARE:.0f} % the ticks can '
                       f'spare (at most {fits:.4g} Hz of these; fewer trajectory_points, a '
                       'shorter trajectory_horizon or a lower trajectory_rate)'), None
    if share > WARN_SHARE:
        return share, None, (f'{what}: the publishing rate may suffer on a loaded machine '
                             f'(above {100 * WARN_SHARE:.0f} %)')
    return share, None, None


class LookAhead:
    """
    Run ``compute(request)`` in a thread of its own for the latest request handed over.

    :meth:`request` (the ticker's thread) replaces the pending request and wakes the thread;
    ``compute`` runs without any lock of the caller's (it takes what it needs itself). An
    exception from ``compute`` stops the thread and is kept in :attr:`error`.
    """

    def __init__(self, compute):
        self._compute = compute
        self._pending = None
        self._pending_lock = threading.Lock()  # a request never lost between two threads
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread = None
        self.error = None

    def start(self):
        """Start the thread (again, after a stop)."""
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name='cpg_look_ahead', daemon=True)
        self._thread.start()

    def stop(self, timeout=2.0):
        """Stop the thread and wait for it (at most ``timeout`` s); drop what is pending."""
        self._stop.set()
        self._wake.set()
        thread = self._thread
        if thread is not None and thread.is_alive() and thread is not threading.current_thread():
            thread.join(timeout)
        self._pending = None

    @property
    def stopped(self):
        """Return True once :meth:`stop` was called (until the next :meth:`start`)."""
        return self._stop.is_set()

    def request(self, request):
        """Hand over ``request`` (it replaces one not yet started)."""
        with self._pending_lock:
            self._pending = request
        self._wake.set()

    def _run(self):
        try:
            while not self._stop.is_set():
                self._wake.wait(POLL_S)
                self._wake.clear()
                with self._pending_lock:
                    request, self._pending = self._pending, None
                if request is not None and not self._stop.is_set():
                    self._compute(request)
        except Exception as err:  # noqa: B902 - kept for the node to report
            self.error = err
