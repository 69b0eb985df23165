"""
The health of a running gait in words and a level, as ``/diagnostics`` reports it.

Pure: the node measures (achieved rate, when a change was last refused, when the guard last
tripped) and publishes; this module decides what that means.
"""

#: Levels, most severe last (the names of ``diagnostic_msgs/DiagnosticStatus``).
LEVELS = ('OK', 'WARN', 'ERROR')
#: How long [s] a refused change (WARN) or a guard trip (ERROR) counts as recent.
RECENT_S = 10.0
#: Below this fraction of ``publish_rate`` the achieved rate warns.
RATE_WARN_FRACTION = 0.9


def gait_status(rate, publish_rate, since_refusal=None, since_trip=None, stalled=None):
    """
    Return (level, reasons) of a gait: ERROR, WARN or OK and what made it so.

    Parameters
    ----------
    rate : float
        Achieved publish rate over the last period [Hz].
    publish_rate : float
        The rate asked for [Hz].
    since_refusal : float or None
        Seconds since a change (parameter, perturbation, command) was last refused.
    since_trip : float or None
        Seconds since the bounds guard last tripped.
    stalled : float or None
        Seconds (steady) for which the gait's clock has shown no new time, or None while it
        runs; a stalled clock warns instead of the rate (which it leaves undefined).

    Returns
    -------
    (str, list of str)
        ``'ERROR'`` when the guard tripped within :data:`RECENT_S`; ``'WARN'`` when the clock
        stalled, the rate is below :data:`RATE_WARN_FRACTION` of ``publish_rate`` or a change
        was refused within :data:`RECENT_S`; ``'OK'`` otherwise. Every reason that applies is
        listed.

    """
    reasons = []
    level = 'OK'
    if since_trip is not None and since_trip <= RECENT_S:
        reasons.append(f'bounds guard tripped in the last {RECENT_S:g} s')
        level = 'ERROR'
    warn = []
    if stalled is not None:
        warn.append(f'the clock stalled: no new time for {stalled:.1f} s (is /clock '
                    'published?)')
    elif rate < RATE_WARN_FRACTION * publish_rate:
        warn.append(f'publishing at {rate:.1f} Hz of {publish_rate:g} Hz')
    if since_refusal is not None and since_refusal <= RECENT_S:
        warn.append(f'a change was refused in the last {RECENT_S:g} s')
    if warn and level == 'OK':
        level = 'WARN'
    return level, reasons + warn


def worse(level, other):
    """Return the more severe of two levels (:data:`LEVELS`)."""
    return max(level, other, key=LEVELS.index)
