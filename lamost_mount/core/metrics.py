"""Figures of a run's traces besides the streaming score (core/scoring.py): windowed
RMS and recovery times (interruptions), runs of 0 V, a slew's figures.

All inputs SI; position errors are reported in arcsec (edge units).
"""
import numpy as np

from .units import rad_to_arcsec


def rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float('nan')


def window_rms(t, error, start, end, window_s=0.2):
    """RMS of each whole window of ``window_s`` in [start, end)."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(error, dtype=float)
    out = []
    a = float(start)
    while a + window_s <= end + 1e-12:
        w = (t >= a) & (t < a + window_s)
        if np.any(w):
            out.append(rms(e[w]))
        a += window_s
    return out


def recovery_time(t, error, t_from, threshold, window_s=0.2, hold_s=None):
    """Seconds after ``t_from`` until the tracking error is back within ``threshold``.

    The error is cut into windows of ``window_s`` from t_from on. Without
    ``hold_s``: the end of the last window whose RMS exceeds threshold, minus
    t_from (0.0 if none does), or None if the final window still exceeds it.
    With ``hold_s`` (a settling time with a hold): the start of the first run
    of hold_s / window_s windows in a row all within threshold, or None if
    there is none by the end of the run - a later, unrelated excursion (a
    realtime loop on a loaded machine has them without any fault) does not
    move it. The launcher's threshold is 1.5 x the worst window before the
    fault, "back within what it was before", with a 1 s hold. One unit
    throughout."""
    t = np.asarray(t, dtype=float)
    end_t = float(t[-1]) + (t[1] - t[0] if t.size > 1 else 0.0) if t.size else t_from
    wins = window_rms(t, error, t_from, end_t, window_s)
    if not wins:
        return None
    if hold_s is not None:
        need = max(1, int(round(hold_s / window_s)))
        run = 0
        for i, v in enumerate(wins):
            run = run + 1 if v <= threshold else 0
            if run >= need:
                return (i + 1 - run) * window_s
        return None
    bad = [i for i, v in enumerate(wins) if v > threshold]
    if not bad:
        return 0.0
    if bad[-1] == len(wins) - 1:
        return None
    return (bad[-1] + 1) * window_s


def zero_runs(voltage, first=0):
    """Runs of exactly 0 V in voltage[first:] (first: the sample from which the drive
    had a command): how often the drive was put in its safe state, as seen in the
    applied voltage (a switching law never commands exactly 0 V)."""
    z = (np.asarray(voltage, dtype=float)[first:] == 0.0).astype(int)
    if z.size == 0:
        return 0
    return int(z[0] + np.count_nonzero(np.diff(z) == 1))


def slew_figures(t, error, t_start, t_arrive, tolerance, hold_s, window_s=15.0,
                 t_end=float('inf')):
    """The figures of one slew from the truth (the scoring of docs/operations.md).

    ``error``: theta_true - the program's reference [rad] per sample at times ``t``
    [s]; the slew's profile runs from ``t_start`` to ``t_arrive`` [s]; in position
    (core/control/in_position.py) with ``tolerance`` [rad] held ``hold_s`` [s]. Gives
    the slew time [s] (t_arrive - t_start), the settle time [s] from t_arrive to in
    position (None if never), the peak |error| during the slew [arcsec], and the RMS
    error [arcsec] over the ``window_s`` after in position (``rms_window_s``: how much
    of that window the run covers), and the RMS and maximum error from in position to
    ``t_end`` (``track_*``: a field's tracking). ``t_end`` [s]: where the axis stops
    following its program (the next stop or plan): the in-position scan and the windows
    end there."""
    from .control.in_position import InPosition
    t = np.asarray(t, dtype=float)
    e = np.asarray(error, dtype=float)
    inpos = InPosition(tolerance, hold_s)
    inpos.mark(t_arrive)
    first = int(np.searchsorted(t, t_start - 1e-12))
    last = int(np.searchsorted(t, t_end - 1e-12))
    for k in range(first, last):
        inpos.update(k, float(t[k]), float(e[k]))
        if inpos.settle_s is not None:
            break
    during = (t >= t_start - 1e-12) & (t <= t_arrive + 1e-12)
    out = {'slew_time_s': float(t_arrive - t_start), 'settle_s': inpos.settle_s,
           'peak_error_slew_arcsec': rad_to_arcsec(float(np.max(np.abs(e[during]),
                                                               initial=0.0))),
           'rms_after_in_position_arcsec': None, 'rms_window_s': 0.0}
    if inpos.settle_s is not None:
        t_in = t_arrive + inpos.settle_s
        w = (t >= t_in - 1e-12) & (t < min(t_in + window_s, t_end) - 1e-12)
        ts = float(t[1] - t[0]) if t.size > 1 else 0.0
        out['rms_after_in_position_arcsec'] = rad_to_arcsec(rms(e[w]))
        out['rms_window_s'] = float(np.count_nonzero(w) * ts)
        # the tracking after in position until the axis stops following the plan (the
        # next slew or stop; the run's end): a field's exposure
        on = (t >= t_in - 1e-12) & (t < t_end - 1e-12)
        out.update(track_rms_arcsec=rad_to_arcsec(rms(e[on])),
                   track_max_arcsec=rad_to_arcsec(float(np.max(np.abs(e[on]), initial=0.0))),
                   track_s=float(np.count_nonzero(on) * ts))
    return out
