"""Scoring a run: the figures reported by the simulator, the launcher and the bench.

All inputs SI; position errors are reported in arcsec (edge units).
"""
import math

import numpy as np

from .units import rad_to_arcsec


def rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float('nan')


def nrmse(estimate, truth):
    """RMS(estimate - truth) / RMS(truth)."""
    estimate = np.asarray(estimate, dtype=float)
    truth = np.asarray(truth, dtype=float)
    denom = rms(truth)
    return rms(estimate - truth) / denom if denom > 0 else float('nan')


def compute_metrics(t, error, d_true, d_hat, acc_true, acc_hat, voltage, settle_s):
    """Metrics over the samples with t >= settle_s.

    error: theta_true - k(t) [rad]; d_*: disturbance [N*m, motor shaft];
    acc_*: load acceleration [rad/s^2]; voltage: applied drive voltage [V].
    """
    t = np.asarray(t, dtype=float)
    w = t >= settle_s - 1e-12
    if not np.any(w):
        raise ValueError('no samples after settle_s: run longer or settle earlier')
    err = np.asarray(error, dtype=float)[w]
    return {
        'position_error_rms_arcsec': rad_to_arcsec(rms(err)),
        'position_error_max_arcsec': rad_to_arcsec(float(np.max(np.abs(err)))),
        'position_error_mean_arcsec': rad_to_arcsec(float(np.mean(err))),
        'settle_s': float(settle_s),
        'disturbance_estimate_nrmse': nrmse(np.asarray(d_hat)[w], np.asarray(d_true)[w]),
        'acceleration_estimate_nrmse': nrmse(np.asarray(acc_hat)[w],
                                             np.asarray(acc_true)[w]),
        'voltage_rms': rms(np.asarray(voltage)[w]),
        'samples_scored': int(np.count_nonzero(w)),
    }


def all_finite(metrics):
    return all(math.isfinite(v) for v in metrics.values() if isinstance(v, float))
