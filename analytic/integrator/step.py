"""One Dormand-Prince 5(4) step with its error estimate and 4th-order dense output.

The tableau is scipy.integrate.RK45's (a test checks they are identical; spelt out here so
that starting the model does not import scipy.integrate). The right-hand side is
:func:`pushpose.analytic.kernels.contact_dynamics` in a fixed contact mode.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pushpose.analytic.kernels import contact_dynamics

__all__ = ["N_STAGES", "dense", "dp_step"]

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)

#: Stages of a step including the FSAL stage at its end.
N_STAGES = 7


@njit(cache=True, inline="always")
def dense(y_old, h, K, x, out):
    """Dense output at fraction x in [0, 1] of the step: out (8,) = y_old + h sum_j Q_j x^(j+1)."""
    n = y_old.shape[0]
    for i in range(n):
        acc = 0.0
        xp = x
        for j in range(_P.shape[1]):
            q = 0.0
            for st in range(N_STAGES):
                q += K[st, i] * _P[st, j]
            acc += q * xp
            xp *= x
        out[i] = y_old[i] + h * acc


@njit(cache=True, inline="always")
def dp_step(t, y, h, mode, k, fs, model, form, K, Ys, dyn, ynew, f, atol, rtol):
    """One step of size h (s) from (t, y) in contact mode (mode, k) and finger friction fs.

    ``K`` (7, 8) stage derivatives with K[0] = f(t, y) on entry; filled with the rest.
    ``Ys`` (7, 8) receives the stage states of stages 1-5 and, in row 6, ``ynew`` (the
    FSAL stage); ``dyn`` (7, 4) the (lambda, phi, slip, consistent) of
    :func:`contact_dynamics` there (row 0 untouched), so event functions can be watched
    inside the step at no extra cost. Six evaluations of the right-hand side.
    ``ynew`` (8,) the 5th-order solution at t + h; ``f`` (8,) scratch.
    Returns the error norm (RMS of err / (atol + rtol max(|y|, |ynew|)), inf when the step
    produced a non-finite state).
    """
    for st in range(1, 6):
        for i in range(8):
            acc = 0.0
            for j in range(st):
                acc += _A[st, j] * K[j, i]
            Ys[st, i] = y[i] + h * acc
        lam, phi, slip, ok = contact_dynamics(t + _C[st] * h, Ys[st], mode, k, fs, model, form, f)
        K[st, :] = f
        dyn[st, 0], dyn[st, 1], dyn[st, 2], dyn[st, 3] = lam, phi, slip, ok
    for i in range(8):
        acc = 0.0
        for j in range(6):
            acc += _B[j] * K[j, i]
        ynew[i] = y[i] + h * acc
    lam, phi, slip, ok = contact_dynamics(t + h, ynew, mode, k, fs, model, form, f)
    K[6, :] = f
    dyn[6, 0], dyn[6, 1], dyn[6, 2], dyn[6, 3] = lam, phi, slip, ok
    err = 0.0
    for i in range(8):
        Ys[6, i] = ynew[i]
        acc = 0.0
        for j in range(N_STAGES):
            acc += _E[j] * K[j, i]
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        err += (h * acc / sc) ** 2
        if not math.isfinite(ynew[i]):
            return math.inf
    err = math.sqrt(err / 8.0)
    return err if math.isfinite(err) else math.inf


@njit(cache=True, inline="always")
def stage_fraction(st):
    """Where stage ``st`` sits in its step, as a fraction of h (stage 6 is the step's end)."""
    return _C[st] if st < 6 else 1.0
