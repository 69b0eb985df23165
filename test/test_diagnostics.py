"""The gait's health level and reasons, as /diagnostics reports them."""

from cpg_gait.robot.diagnostics import gait_status
from cpg_gait.robot.diagnostics import RECENT_S


def test_ok_when_nothing_is_wrong():
    assert gait_status(100.0, 100.0) == ('OK', [])
    assert gait_status(90.0, 100.0, since_refusal=RECENT_S + 0.1,
                       since_trip=RECENT_S + 0.1) == ('OK', [])


def test_warn_on_a_low_rate_or_a_recent_refusal():
    level, reasons = gait_status(89.0, 100.0)
    assert level == 'WARN' and reasons == ['publishing at 89.0 Hz of 100 Hz']
    level, reasons = gait_status(100.0, 100.0, since_refusal=3.0)
    assert level == 'WARN' and 'refused' in reasons[0]


def test_error_on_a_recent_guard_trip_with_every_reason():
    level, reasons = gait_status(50.0, 100.0, since_refusal=1.0, since_trip=RECENT_S)
    assert level == 'ERROR'
    assert 'guard' in reasons[0] and len(reasons) == 3
