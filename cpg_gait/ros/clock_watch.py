"""
Which readings of a simulated clock the gait follows: a rewind, not a clock going back and forth.

On ``/clock`` the node sees whatever the simulation publishes. A simulation that is reset
rewinds once and runs on from there: the gait re-bases and goes on from where it was. Two
``/clock`` sources (two simulations, a simulation and a bag) interleave two timelines: followed
reading by reading, every step back re-based the gait and every step forward was a stall of
tens of seconds, so the output jumped (1.63 rad between consecutive messages) and the stamps
went backwards 450 times in 8 s.

:class:`ClockWatch` follows the latest time only. A reading earlier than the latest is held
(nothing is published for it) until the earlier timeline has run on for :data:`SETTLE_S` of
its own time (:data:`TWO_SOURCES_SETTLE_S` once two sources were seen) without a reading
beyond the latest one: then it is a rewind (the node re-bases on it). A reading beyond the
latest one while an earlier timeline is running is the clock going back and forth: the watch
counts it (:attr:`back_and_forth`) and follows the later timeline, so the output never jumps
and its stamps never go back. Pure: readings in, decisions out (no
rclpy); decided on simulated time only, never on the wall clock.
"""

#: How long [s of its own time] an earlier timeline must run alone to count as a rewind
#: (the node queues /clock for the watch, so that a lagging executor loses no reading);
#: short, since a reset holds the output as long.
SETTLE_S = 0.2
#: The same once the clock has gone back and forth: with two sources known, an earlier
#: timeline is a rewind only when the later one has really stopped (a loaded executor can
#: drop a run of one source's readings).
TWO_SOURCES_SETTLE_S = 2.0

FOLLOW = 'follow'
HOLD = 'hold'
REWIND = 'rewind'


class ClockWatch:
    """
    Which readings of a clock [ns] the gait follows: fed every reading, asked at each tick.

    :meth:`reading` takes every new time the clock shows (each /clock message) and returns
    ``FOLLOW`` (a new latest time, or the latest repeated), ``HOLD`` (an earlier reading) or
    ``REWIND`` (the earlier timeline has run alone for SETTLE_S: it is followed from now on).
    :meth:`tick` returns ``(decision, back_ns)`` for the time a tick sees: ``HOLD`` when it is
    earlier than the last time a tick followed (publish nothing for it; before the first
    tick, than the latest reading; with no reading and no tick yet, ``FOLLOW``: readings come
    queued behind the clock a tick reads), ``REWIND`` once after a
    rewind was taken, with ``back_ns`` the size of the step back (re-base on this reading),
    ``FOLLOW`` otherwise. Readings must all be fed: a tick samples the clock, and a tick that
    happens to see only the earlier of two interleaved clocks for a while must not take it for
    a rewind.
    """

    def __init__(self, settle_s=SETTLE_S, two_sources_settle_s=TWO_SOURCES_SETTLE_S):
        self._settle_ns = round(settle_s * 1e9)
        self._two_sources_settle_ns = round(two_sources_settle_s * 1e9)
        #: The latest reading followed [ns], None before the first.
        self.latest = None
        #: Readings beyond the latest while an earlier timeline ran (two clocks).
        self.back_and_forth = 0
        self._earlier = None  # first reading of an earlier timeline not yet decided [ns]
        self._rewound = 0  # size [ns] of a rewind taken and not yet told to a tick
        # the last time a tick followed [ns]: a tick may read the clock just before a newer
        # /clock and ask after the watch got it; such a reading is not another timeline
        self._ticked = None

    def reading(self, now_ns):
        """Take one new reading of the clock; return FOLLOW, HOLD or REWIND for it."""
        latest = self.latest
        if latest is None or now_ns > latest:
            if self._earlier is not None:  # back on the later timeline: two clocks
                self.back_and_forth += 1
                self._earlier = None
            self.latest = now_ns
            return FOLLOW
        if now_ns == latest:  # no new time
            return FOLLOW
        if self._earlier is None or now_ns < self._earlier:
            self._earlier = now_ns
            return HOLD
        settle = self._two_sources_settle_ns if self.back_and_forth else self._settle_ns
        if now_ns - self._earlier >= settle:
            self._earlier = None
            self.latest = now_ns
            self._rewound += latest - now_ns
            return REWIND
        return HOLD

    def tick(self, now_ns):
        """Return ``(decision, back_ns)`` for a tick at the clock's ``now_ns``."""
        if self.latest is None and self._ticked is None:
            # no reading yet: nothing to hold for. Not fed as a reading: the ticks read the
            # latest /clock, the readings come queued behind it, and the backlog that the
            # first tick passes by would be an earlier timeline (a false rewind at start)
            self._ticked = now_ns
            return FOLLOW, 0
        if self._rewound and now_ns >= self.latest:
            back, self._rewound = self._rewound, 0
            self._ticked = now_ns
            return REWIND, back
        if now_ns < (self._ticked if self._ticked is not None and not self._rewound
                     else self.latest):
            return HOLD, 0
        self._ticked = now_ns
        return FOLLOW, 0
