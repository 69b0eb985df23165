"""ClockWatch: a rewind is taken, a clock that goes back and forth is not (issue 22 item 9)."""

from cpg_gait.ros.clock_watch import ClockWatch, FOLLOW, HOLD, REWIND, SETTLE_S
from cpg_gait.ros.clock_watch import TWO_SOURCES_SETTLE_S

MS = 1_000_000


def test_a_steady_clock_is_followed():
    watch = ClockWatch()
    assert all(watch.reading(k * MS) == FOLLOW for k in range(1, 100))
    assert watch.tick(99 * MS) == (FOLLOW, 0)
    assert watch.reading(99 * MS) == FOLLOW   # no new time: followed, nothing to do
    assert watch.back_and_forth == 0


def test_a_rewind_is_held_until_the_earlier_timeline_runs_alone_then_taken():
    watch = ClockWatch()
    for k in range(1, 1001):
        watch.reading(30_000 * MS + k * MS)
    settle = round(SETTLE_S * 1e3)
    decisions = [watch.reading(k * MS) for k in range(1, settle + 2)]
    assert all(d == HOLD for d in decisions[:settle])
    assert decisions[settle] == REWIND
    assert watch.tick((settle + 1) * MS) == (REWIND, 31_000 * MS - (settle + 1) * MS)
    assert watch.tick((settle + 1) * MS) == (FOLLOW, 0)   # told once
    assert watch.reading((settle + 2) * MS) == FOLLOW
    assert watch.back_and_forth == 0


def test_a_tick_before_the_rewind_is_decided_holds():
    watch = ClockWatch()
    watch.reading(30_000 * MS)
    watch.reading(MS)
    assert watch.tick(MS) == (HOLD, 0)


def test_two_interleaved_clocks_are_never_followed_back():
    # two /clock sources 50 s apart, 1 kHz each: the later one is followed, never a step back,
    # whichever of the two the ticks happen to see
    watch = ClockWatch()
    followed = []
    for k in range(1, 8001):
        for now in (100_000 * MS + k * MS, 50_000 * MS + k * MS):
            assert watch.reading(now) != REWIND
        decision, _ = watch.tick(50_000 * MS + k * MS)   # a tick that sees the earlier one
        assert decision == HOLD
        decision, _ = watch.tick(100_000 * MS + k * MS)
        assert decision == FOLLOW
        followed.append(100_000 * MS + k * MS)
    assert watch.back_and_forth > 1000


def test_when_the_later_clock_stops_the_earlier_one_is_taken():
    watch = ClockWatch()
    for k in range(1, 500):
        watch.reading(100_000 * MS + k * MS)
        watch.reading(50_000 * MS + k * MS)
    k = 500
    while watch.reading(50_000 * MS + k * MS) == HOLD:
        k += 1
    # two sources were seen: the earlier one must run alone for longer
    assert round(SETTLE_S * 1e3) < k - 500 <= round(TWO_SOURCES_SETTLE_S * 1e3) + 1
    assert watch.tick(50_000 * MS + k * MS)[0] == REWIND
    assert watch.reading(50_000 * MS + (k + 1) * MS) == FOLLOW


def test_a_tick_that_read_the_clock_just_before_a_newer_reading_follows():
    # the ticker reads the clock, a newer /clock arrives and is fed, then the tick asks:
    # one timeline, so the tick is followed (it was held: ticks were lost on a fast /clock)
    watch = ClockWatch()
    watch.reading(MS)
    assert watch.tick(MS) == (FOLLOW, 0)
    watch.reading(2 * MS)
    watch.reading(3 * MS)
    assert watch.tick(2 * MS) == (FOLLOW, 0)
    assert watch.tick(MS) == (HOLD, 0)   # earlier than a time a tick followed


def test_a_first_tick_ahead_of_the_queued_readings_follows_them_without_a_rewind():
    # the node's ticks read rclpy's clock (the latest /clock); the watch takes the messages
    # queued behind it: at start, a backlog of 0.4 s older than the first tick. Taken as a
    # reading, that first tick made the backlog an earlier timeline, then a rewind of 0.39 s
    watch = ClockWatch()
    assert watch.tick(1000 * MS) == (FOLLOW, 0)
    assert all(watch.reading(k * MS) == FOLLOW for k in range(600, 1100))
    assert watch.tick(1001 * MS) == (FOLLOW, 0)
    assert watch.tick(999 * MS) == (HOLD, 0)   # earlier than a time a tick followed
    assert watch.back_and_forth == 0
