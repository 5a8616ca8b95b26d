"""Argument checks shared by the algorithms: a refused value names itself."""
import math


def positive(where, **values):
    """Raise ValueError unless every value is finite and > 0."""
    for name, val in values.items():
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f'{where}: {name} must be finite and > 0, got {val!r}')


def nonnegative(where, **values):
    """Raise ValueError unless every value is finite and >= 0."""
    for name, val in values.items():
        if not (math.isfinite(val) and val >= 0):
            raise ValueError(f'{where}: {name} must be finite and >= 0, got {val!r}')


def finite_control_inputs(where, ref_derivs, position, velocity, acceleration):
    """Raise ValueError on a non-finite controller input or fewer than 3 reference
    derivatives."""
    vals = [float(v) for v in ref_derivs] + [float(position), float(velocity),
                                             float(acceleration)]
    if len(ref_derivs) < 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f'{where}: non-finite input (or fewer than 3 reference '
                         f'derivatives): refs={tuple(ref_derivs)!r}, '
                         f'state=({position!r}, {velocity!r}, {acceleration!r})')


def saturate(x, lim):
    """x limited to +-lim; NaN (overflowing inputs: inf - inf) gives 0, never NaN."""
    if x != x:
        return 0.0
    return lim if x > lim else (-lim if x < -lim else x)
