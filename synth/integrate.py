r"""Compiled fixed-step RK4 kernels of the 6-DOF gear model (Eqs. 25-34 in [1]_).

The right-hand side lives here once, in numba ``@njit(cache=True)`` form; the readable
Python twin is :meth:`synth.dynamics.DynamicModel.rhs`, and the tests hold the two
against each other and against ``scipy.integrate.solve_ivp``.

State (12,) in vibration coordinates about the prescribed mean rotation
(``synth.dynamics`` explains the choice)::

    y = [u_p, u_g, x_p, x_g, y_p, y_g,  du_p, du_g, dx_p, dx_g, dy_p, dy_g]

with :math:`\theta_p=\Theta_p(t)+u_p`, :math:`\theta_g=(z_p/z_g)\Theta_p(t)+u_g`.

Tables (built by ``synth.dynamics.build_model``):

``ptab`` (n_p + 1, 6)
    over one pinion revolution, uniform step, last row = first row; columns
    :data:`T_K` mesh stiffness [N/m], :data:`T_FF` friction force per unit normal
    load [-], :data:`T_FMP`/:data:`T_FMG` friction moments per unit normal load on
    pinion/gear [m], :data:`T_EP`/:data:`T_DEP` pinion-locked static TE [m] and its
    derivative by pinion angle [m/rad].
``gtab`` (n_g + 1, 2)
    gear-locked TE [m] and its derivative by gear angle [m/rad].
``btab`` (2 n_steps + 1,) or (1,)
    backlash b at the half-step nodes t_0 + j h/2 [m] (one value: constant).

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Dynamic Analysis of a
   High-Contact-Ratio Spur Gear System with Localized Spalling and Experimental
   Validation. Machines, 10(2), 154. https://doi.org/10.3390/machines10020154
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "CHANNELS",
    "N_PARAMS",
    "N_STATE",
    "STATUS_DIVERGED",
    "STATUS_OK",
    "rhs",
    "rk4_run",
    "rk4_run_lanes",
]

N_STATE = 12

# parameter vector indices
P_RBP, P_RBG, P_CPHI, P_SPHI = 0, 1, 2, 3
P_IP, P_IG, P_MP, P_MG = 4, 5, 6, 7
P_KPX, P_KPY, P_KGX, P_KGY = 8, 9, 10, 11
P_CPX, P_CPY, P_CGX, P_CGY = 12, 13, 14, 15
P_CM, P_TIN, P_TB, P_KC, P_CC = 16, 17, 18, 19, 20
P_RATIO, P_IGFF, P_IGR = 21, 22, 23
P_W0, P_PROF, P_PA, P_PF = 24, 25, 26, 27
P_INVDP, P_NP, P_INVDG, P_NG = 28, 29, 30, 31
P_GAP, P_DAMPGAP, P_SPEXP, P_LIMIT = 32, 33, 34, 35
N_PARAMS = 36

# pinion-table columns
T_K, T_FF, T_FMP, T_FMG, T_EP, T_DEP = 0, 1, 2, 3, 4, 5

# auxiliary outputs of rhs
A_FD, A_FF, A_DELTA, A_K, A_TD = 0, 1, 2, 3, 4

CHANNELS = (
    "u_p",
    "u_g",
    "x_p",
    "x_g",
    "y_p",
    "y_g",
    "du_p",
    "du_g",
    "vx_p",
    "vx_g",
    "vy_p",
    "vy_g",
    "ddu_p",
    "ddu_g",
    "ax_p",
    "ax_g",
    "ay_p",
    "ay_g",
    "mesh_force",
    "friction_force",
    "delta",
    "stiffness",
    "backlash",
    "drive_torque",
)
"""Columns of the kernel's output, one row per step node."""


STATUS_OK = 0
STATUS_DIVERGED = 1


@njit(cache=True, inline="always")
def _prescribed(t: float, par: NDArray[np.float64]) -> tuple[float, float, float]:
    """Prescribed pinion angle [rad], speed [rad/s], acceleration [rad/s^2] at t."""
    w0 = par[P_W0]
    prof = par[P_PROF]
    if prof == 0.0:
        return w0 * t, w0, 0.0
    if prof == 1.0:  # ramp from t = 0 with acceleration P_PA
        if t <= 0.0:
            return w0 * t, w0, 0.0
        a = par[P_PA]
        return w0 * t + 0.5 * a * t * t, w0 + a * t, a
    amp = par[P_PA]
    wf = par[P_PF]
    s = math.sin(wf * t)
    c = math.cos(wf * t)
    return w0 * t + w0 * amp * (1.0 - c) / wf, w0 * (1.0 + amp * s), w0 * amp * wf * c


@njit(cache=True, inline="always")
def _lookup(
    tab: NDArray[np.float64], theta: float, invd: float, n: int, col: int
) -> float:
    pos = theta * invd
    fi = math.floor(pos)
    frac = pos - fi
    i = int(fi) % n
    return tab[i, col] + frac * (tab[i + 1, col] - tab[i, col])


@njit(cache=True, inline="always")
def rhs(
    t: float,
    y: NDArray[np.float64],
    b: float,
    par: NDArray[np.float64],
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
    dy: NDArray[np.float64],
    aux: NDArray[np.float64],
) -> None:
    r"""Right-hand side of Eq. 34 (in vibration coordinates) at time t; writes ``dy``.

    Parameters
    ----------
    t : float
        Time [s] (0 = start of the recording).
    y : ndarray, shape (12,)
        State, see the module docstring.
    b : float
        Backlash at t [m].
    par, ptab, gtab : ndarray
        Parameter vector and tables, see the module docstring.
    dy : ndarray, shape (12,)
        Output: time derivative of ``y``.
    aux : ndarray, shape (5,)
        Output: mesh force F_d [N], friction force F_f [N], δ [m], k [N/m], drive
        torque [N m].
    """
    th0, w, alpha = _prescribed(t, par)
    ratio = par[P_RATIO]
    theta_p = th0 + y[0]
    theta_g = ratio * th0 + y[1]
    wp = w + y[6]
    wg = ratio * w + y[7]
    # pinion table: one index for all columns (float modulo: no integer division)
    n_p = par[P_NP]
    pos = theta_p * par[P_INVDP]
    pos -= n_p * math.floor(pos * (1.0 / n_p))
    fi = math.floor(pos)
    fr = pos - fi
    i = int(fi)
    if i >= n_p:
        i = 0
    k = ptab[i, T_K] + fr * (ptab[i + 1, T_K] - ptab[i, T_K])
    ffr = ptab[i, T_FF] + fr * (ptab[i + 1, T_FF] - ptab[i, T_FF])
    fmp = ptab[i, T_FMP] + fr * (ptab[i + 1, T_FMP] - ptab[i, T_FMP])
    fmg = ptab[i, T_FMG] + fr * (ptab[i + 1, T_FMG] - ptab[i, T_FMG])
    ep = ptab[i, T_EP] + fr * (ptab[i + 1, T_EP] - ptab[i, T_EP])
    dep = ptab[i, T_DEP] + fr * (ptab[i + 1, T_DEP] - ptab[i, T_DEP])
    n_g = par[P_NG]
    if n_g > 1.0:
        pos = theta_g * par[P_INVDG]
        pos -= n_g * math.floor(pos * (1.0 / n_g))
        fi = math.floor(pos)
        fr = pos - fi
        j = int(fi)
        if j >= n_g:
            j = 0
        eg = gtab[j, 0] + fr * (gtab[j + 1, 0] - gtab[j, 0])
        deg = gtab[j, 1] + fr * (gtab[j + 1, 1] - gtab[j, 1])
    else:
        eg = 0.0
        deg = 0.0
    rbp = par[P_RBP]
    rbg = par[P_RBG]
    cphi = par[P_CPHI]
    sphi = par[P_SPHI]
    # Eq. 25 and its rate (the prescribed rotations cancel: r_bp Θ_p = r_bg Θ_g)
    delta = (
        rbp * y[0] - rbg * y[1] + (y[2] - y[3]) * cphi + (y[4] - y[5]) * sphi - ep - eg
    )
    ddelta = (
        rbp * y[6]
        - rbg * y[7]
        + (y[8] - y[9]) * cphi
        + (y[10] - y[11]) * sphi
        - dep * wp
        - deg * wg
    )
    # Eqs. 26-27: gap function and mesh force
    contact = 1.0
    if par[P_GAP] != 0.0:
        if delta > b:
            f = delta - b
        elif delta < -b:
            f = delta + b
        else:
            f = 0.0
            contact = 0.0
    else:
        f = delta
    damped = contact != 0.0 or par[P_DAMPGAP] != 0.0
    fd = k * f + par[P_CM] * ddelta if damped else 0.0
    # Eqs. 29-32: friction per pair, tabulated per unit normal load
    normal = abs(fd) * contact
    spf = 1.0
    if par[P_SPEXP] != 0.0 and par[P_PROF] != 0.0:
        spf = (w / par[P_W0]) ** par[P_SPEXP]
    ff = normal * ffr * spf
    mp = normal * fmp * spf
    mg = normal * fmg * spf
    # drive: feed-forward torque + tracking of the prescribed angle
    td = par[P_TIN] + par[P_IGFF] * alpha - par[P_KC] * y[0] - par[P_CC] * y[6]
    dy[0] = y[6]
    dy[1] = y[7]
    dy[2] = y[8]
    dy[3] = y[9]
    dy[4] = y[10]
    dy[5] = y[11]
    dy[6] = (td - par[P_IP] * alpha - fd * rbp - mp) / par[P_IP]
    dy[7] = (-par[P_TB] - par[P_IGR] * alpha + fd * rbg + mg) / par[P_IG]
    fx = fd * cphi + ff * sphi
    fy = fd * sphi - ff * cphi
    dy[8] = (-fx - par[P_CPX] * y[8] - par[P_KPX] * y[2]) / par[P_MP]
    dy[9] = (fx - par[P_CGX] * y[9] - par[P_KGX] * y[3]) / par[P_MG]
    dy[10] = (-fy - par[P_CPY] * y[10] - par[P_KPY] * y[4]) / par[P_MP]
    dy[11] = (fy - par[P_CGY] * y[11] - par[P_KGY] * y[5]) / par[P_MG]
    aux[A_FD] = fd
    aux[A_FF] = ff
    aux[A_DELTA] = delta
    aux[A_K] = k
    aux[A_TD] = td


@njit(cache=True, inline="always")
def _record(
    out: NDArray[np.float64],
    n: int,
    y: NDArray[np.float64],
    dy: NDArray[np.float64],
    aux: NDArray[np.float64],
    b: float,
) -> None:
    for c in range(12):
        out[n, c] = y[c]
    for c in range(6):
        out[n, 12 + c] = dy[6 + c]
    out[n, 18] = aux[A_FD]
    out[n, 19] = aux[A_FF]
    out[n, 20] = aux[A_DELTA]
    out[n, 21] = aux[A_K]
    out[n, 22] = b
    out[n, 23] = aux[A_TD]


@njit(cache=True, inline="always")
def _diverged(y: NDArray[np.float64], limit: float) -> bool:
    for c in range(2, 6):
        if not abs(y[c]) < limit:
            return True
    for c in (0, 1, 6, 7, 8, 9, 10, 11):  # noqa: SIM110 (numba: no generators)
        if not abs(y[c]) < 1e12:
            return True
    return False


@njit(cache=True)
def rk4_run(
    y0: NDArray[np.float64],
    t0: float,
    h: float,
    n_steps: int,
    par: NDArray[np.float64],
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
    btab: NDArray[np.float64],
    out: NDArray[np.float64],
    record_from: int,
) -> tuple[int, int, NDArray[np.float64]]:
    """Integrate ``n_steps`` classical RK4 steps of :func:`rhs` from ``(t0, y0)``.

    Parameters
    ----------
    y0 : ndarray, shape (12,)
        Initial state.
    t0 : float
        Initial time [s].
    h : float
        Step [s].
    n_steps : int
        Number of steps.
    par, ptab, gtab, btab : ndarray
        See the module docstring; ``btab`` has 2 n_steps + 1 entries or one.
    out : ndarray, shape (n_steps + 1 - record_from, len(CHANNELS))
        Output: state, accelerations and forces at the nodes ``record_from ...
        n_steps`` (node n at t0 + n h).
    record_from : int
        First node recorded (the nodes before are the discarded settling).

    Returns
    -------
    status : int
        :data:`STATUS_OK` or :data:`STATUS_DIVERGED`.
    step : int
        Number of the node where integration stopped.
    y : ndarray, shape (12,)
        Final state.
    """
    y = y0.copy()
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    aux = np.empty(5)
    dummy = np.empty(5)
    const_b = btab.shape[0] == 1
    limit = par[P_LIMIT]
    half = 0.5 * h
    for n in range(n_steps + 1):
        t = t0 + n * h
        b1 = btab[0] if const_b else btab[2 * n]
        rhs(t, y, b1, par, ptab, gtab, k1, aux)
        if n >= record_from:
            _record(out, n - record_from, y, k1, aux, b1)
        if n == n_steps:
            break
        b2 = btab[0] if const_b else btab[2 * n + 1]
        b4 = btab[0] if const_b else btab[2 * n + 2]
        for c in range(N_STATE):
            tmp[c] = y[c] + half * k1[c]
        rhs(t + half, tmp, b2, par, ptab, gtab, k2, dummy)
        for c in range(N_STATE):
            tmp[c] = y[c] + half * k2[c]
        rhs(t + half, tmp, b2, par, ptab, gtab, k3, dummy)
        for c in range(N_STATE):
            tmp[c] = y[c] + h * k3[c]
        rhs(t + h, tmp, b4, par, ptab, gtab, k4, dummy)
        for c in range(N_STATE):
            y[c] += h / 6.0 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c])
        if _diverged(y, limit):
            return STATUS_DIVERGED, n + 1, y
    return STATUS_OK, n_steps, y


@njit(cache=True)
def rk4_run_lanes(
    y0: NDArray[np.float64],
    t0: float,
    h: float,
    n_steps: int,
    par: NDArray[np.float64],
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
    btab: NDArray[np.float64],
    out: NDArray[np.float64],
    record_from: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Run :func:`rk4_run` for several independent runs (lanes) sharing h and n_steps.

    Parameters
    ----------
    y0 : ndarray, shape (n_lanes, 12)
    t0, h, n_steps, record_from
        As in :func:`rk4_run`.
    par : ndarray, shape (n_lanes, N_PARAMS)
    ptab : ndarray, shape (n_lanes, n_p + 1, 6)
    gtab : ndarray, shape (n_lanes, n_g + 1, 2)
    btab : ndarray, shape (n_lanes, 2 n_steps + 1) or (n_lanes, 1)
    out : ndarray, shape (n_lanes, n_steps + 1 - record_from, len(CHANNELS))

    Returns
    -------
    status, step : ndarray of int, shape (n_lanes,)
    y : ndarray, shape (n_lanes, 12)
    """
    n_lanes = y0.shape[0]
    status = np.zeros(n_lanes, dtype=np.int64)
    step = np.zeros(n_lanes, dtype=np.int64)
    yf = np.empty((n_lanes, N_STATE))
    for lane in range(n_lanes):
        s, n, y = rk4_run(
            y0[lane],
            t0,
            h,
            n_steps,
            par[lane],
            ptab[lane],
            gtab[lane],
            btab[lane],
            out[lane],
            record_from,
        )
        status[lane] = s
        step[lane] = n
        yf[lane] = y
    return status, step, yf
