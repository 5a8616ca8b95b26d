"""Compiled kernels: numba's ``njit`` with an on-disk cache, and a fused multiply-add.

The per-sample arithmetic of the loop (the plant's RK4 step, the observer's
correction and prediction, the HOSM laws) is written once as compiled kernels;
the path objects the nodes run and the offline fast loop (loop/fast.py) call
the same functions. ``cache=True`` keeps the machine code in ``__pycache__``,
so a node starting up loads it instead of compiling; loop/warm.py
compiles every kernel once (``python -m lamost_mount.core.loop.warm``; the
launcher runs it before it starts the nodes).

No fast-math: every operation rounds as Python's floats do, in the order the
source gives. :func:`fma` is ``a * b + c`` with one rounding - the operation
numpy's small matrix products are made of - so that a kernel gives the numpy
code it replaced bit for bit (estimation/observer.py).
"""
from numba import njit as _njit
from numba import types
from numba.extending import intrinsic


def njit(fn=None, *, inline=False):
    """Compile ``fn`` on first use, cached on disk, Python's float semantics;
    ``inline``: into its callers (small helpers: their array views then cost no
    reference counting)."""
    if fn is None:
        return lambda f: njit(f, inline=inline)
    return _njit(cache=True, inline='always' if inline else 'never')(fn)


@intrinsic
def _fma(typingctx, a, b, c):
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)
    return sig, codegen


@njit
def fma(a, b, c):
    """a * b + c rounded once (IEEE 754 fusedMultiplyAdd)."""
    return _fma(a, b, c)
