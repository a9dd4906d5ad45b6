r"""Every compiled (numba) kernel of ``synth``, in one module (Eqs. 25-34 in [1]_).

Why one module of more than 600 lines: the kernels share the parameter-vector
and table-column indices defined at the top (``P_*``, ``T_*``), numba's
``inline="always"`` helpers must sit next to the loops that inline them, and
keeping every hand-written loop in one place (as ROSS keeps its
``_numba_kernels.py``) makes the readable twin of each easy to find. Nothing
here imports from ``synth``: the kernels take arrays and floats only.

Each kernel names the readable Python it replaces and that the tests hold it
against: :func:`rhs` and :func:`rk4_run` against
:meth:`synth.dynamics.DynamicModel.rhs` and ``scipy.integrate.solve_ivp``;
:func:`fir_decimate` against ``scipy.signal.resample_poly``; :func:`wm_uniform`,
:func:`wm_taylor_table` / :func:`taylor_eval` and :func:`contact_backlash_nodes`
against the direct sums of :mod:`synth.excitation`; :func:`mean_abs_deviation`
against ``roughness_normaliser_direct``; :func:`sensor_filter` against
``scipy.signal.sosfilt`` and ``sosfiltfilt``.

State (12,) in vibration coordinates about the prescribed mean rotation::

    y = [u_p, u_g, x_p, x_g, y_p, y_g,  du_p, du_g, dx_p, dx_g, dy_p, dy_g]

with :math:`\theta_p=\Theta_p(t)+u_p`, :math:`\theta_g=(z_p/z_g)\Theta_p(t)+u_g`
(:mod:`synth.dynamics` explains the choice).

Tables (built by :func:`synth.dynamics.build_model`):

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
.. [1] Cheng et al. (2022), Machines 10(2), 154: Eqs. 25-34, integrated here
   (the full reference: docs/physics.md §10).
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
    "contact_backlash_nodes",
    "fir_decimate",
    "mean_abs_deviation",
    "prescribed_angle",
    "prescribed_uniform",
    "rhs",
    "rk4_channels",
    "rk4_decimate",
    "rk4_run",
    "rotations",
    "sensor_filter",
    "taylor_eval",
    "wm_taylor_table",
    "wm_uniform",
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
def _consts(par: NDArray[np.float64]) -> tuple:  # type: ignore[type-arg]
    """Loop-invariant scalars of ``par`` (reciprocals precomputed), as tuples."""
    spexp = par[P_SPEXP] if par[P_PROF] != 0.0 else 0.0
    mech = (
        par[P_RBP],
        par[P_RBG],
        par[P_CPHI],
        par[P_SPHI],
        par[P_IP],
        1.0 / par[P_IP],
        1.0 / par[P_IG],
        1.0 / par[P_MP],
        1.0 / par[P_MG],
        par[P_KPX],
        par[P_KPY],
        par[P_KGX],
        par[P_KGY],
        par[P_CPX],
        par[P_CPY],
        par[P_CGX],
        par[P_CGY],
        par[P_CM],
    )
    drive = (
        par[P_TIN],
        par[P_TB],
        par[P_KC],
        par[P_CC],
        par[P_RATIO],
        par[P_IGFF],
        par[P_IGR],
        par[P_W0],
        par[P_PROF],
        par[P_PA],
        par[P_PF],
    )
    tabs = (
        par[P_INVDP],
        par[P_NP],
        1.0 / par[P_NP],
        par[P_INVDG],
        par[P_NG],
        1.0 / par[P_NG],
        par[P_GAP],
        par[P_DAMPGAP],
        spexp,
    )
    return mech, drive, tabs


@njit(cache=True, inline="always")
def _interp_index(theta: float, invd: float, n: float, inv_n: float) -> tuple:  # type: ignore[type-arg]
    """Row and fraction of a periodic uniform table (float modulo, no integer div)."""
    pos = theta * invd
    pos -= n * math.floor(pos * inv_n)
    fi = math.floor(pos)
    i = int(fi)
    if i >= n:
        i = 0
    return i, pos - fi


@njit(cache=True, inline="always")
def _rhs_s(
    t: float,
    q: tuple,  # type: ignore[type-arg]
    v: tuple,  # type: ignore[type-arg]
    b: float,
    c: tuple,  # type: ignore[type-arg]
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
) -> tuple:  # type: ignore[type-arg]
    """Scalar right-hand side: accelerations (6-tuple), F_d, F_f, δ, k, T_a.

    ``q``, ``v``: displacements and velocities (6-tuples); ``c``: :func:`_consts`.
    Everything stays in registers once inlined into the RK4 loop.
    """
    return _rhs_p(_prescribed_s(t, c), q, v, b, c, ptab, gtab)


@njit(cache=True, inline="always")
def _prescribed_s(t: float, c: tuple) -> tuple:  # type: ignore[type-arg]
    """Prescribed pinion angle, speed, acceleration and friction speed factor at t.

    ``(Θ_p, dΘ_p/dt, d²Θ_p/dt², (dΘ_p/dt / ω_0)^P_SPEXP)``; the last is 1 at
    constant speed. ``c``: :func:`_consts`.
    """
    pf = c[1][10]
    return _prescribed_sc(t, math.sin(pf * t), math.cos(pf * t), c)


@njit(cache=True, inline="always")
def _prescribed_sc(t: float, s: float, co: float, c: tuple) -> tuple:  # type: ignore[type-arg]
    """:func:`_prescribed_s` given s, co = sin, cos(P_PF t) (used by the fluctuation).

    The RK4 loop advances s, co by rotation along its half steps.
    """
    drive = c[1]
    w0, prof, pa, pf = drive[7], drive[8], drive[9], drive[10]
    spexp = c[2][8]
    if prof == 0.0:
        return w0 * t, w0, 0.0, 1.0
    if prof == 1.0:  # ramp from t = 0 with acceleration P_PA
        if t <= 0.0:
            th0, w, alpha = w0 * t, w0, 0.0
        else:
            th0, w, alpha = w0 * t + 0.5 * pa * t * t, w0 + pa * t, pa
    else:
        th0 = w0 * t + w0 * pa * (1.0 - co) / pf
        w = w0 * (1.0 + pa * s)
        alpha = w0 * pa * pf * co
    spf = (w / w0) ** spexp if spexp != 0.0 else 1.0
    return th0, w, alpha, spf


@njit(cache=True, inline="always")
def _rhs_p(
    pres: tuple,  # type: ignore[type-arg]
    q: tuple,  # type: ignore[type-arg]
    v: tuple,  # type: ignore[type-arg]
    b: float,
    c: tuple,  # type: ignore[type-arg]
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
) -> tuple:  # type: ignore[type-arg]
    """:func:`_rhs_s` with the prescribed rotation ``pres`` (:func:`_prescribed_s`).

    The RK4 loop evaluates the prescribed rotation once per distinct time (node and
    half step), not once per stage.
    """
    mech, drive, tabs = c
    rbp, rbg, cphi, sphi, ip, inv_ip, inv_ig, inv_mp, inv_mg = mech[:9]
    kpx, kpy, kgx, kgy, cpx, cpy, cgx, cgy, cm = mech[9:]
    tin, tb, kc, cc, ratio, igff, igr = drive[:7]
    invdp, n_p, inv_np, invdg, n_g, inv_ng, gap, dampgap, spexp = tabs
    th0, w, alpha, spf = pres
    theta_p = th0 + q[0]
    theta_g = ratio * th0 + q[1]
    wp = w + v[0]
    wg = ratio * w + v[1]
    # pinion table: one index for all columns
    i, fr = _interp_index(theta_p, invdp, n_p, inv_np)
    r0 = ptab[i]
    r1 = ptab[i + 1]
    k = r0[T_K] + fr * (r1[T_K] - r0[T_K])
    ffr = r0[T_FF] + fr * (r1[T_FF] - r0[T_FF])
    fmp = r0[T_FMP] + fr * (r1[T_FMP] - r0[T_FMP])
    fmg = r0[T_FMG] + fr * (r1[T_FMG] - r0[T_FMG])
    ep = r0[T_EP] + fr * (r1[T_EP] - r0[T_EP])
    dep = r0[T_DEP] + fr * (r1[T_DEP] - r0[T_DEP])
    if n_g > 1.0:
        j, fg = _interp_index(theta_g, invdg, n_g, inv_ng)
        eg = gtab[j, 0] + fg * (gtab[j + 1, 0] - gtab[j, 0])
        deg = gtab[j, 1] + fg * (gtab[j + 1, 1] - gtab[j, 1])
    else:
        eg = 0.0
        deg = 0.0
    # Eq. 25 and its rate (the prescribed rotations cancel: r_bp Θ_p = r_bg Θ_g)
    delta = rbp * q[0] - rbg * q[1] + (q[2] - q[3]) * cphi + (q[4] - q[5]) * sphi
    delta = delta - ep - eg
    ddelta = rbp * v[0] - rbg * v[1] + (v[2] - v[3]) * cphi + (v[4] - v[5]) * sphi
    ddelta = ddelta - dep * wp - deg * wg
    # Eqs. 26-27: gap function and mesh force
    contact = 1.0
    if gap != 0.0:
        if delta > b:
            f = delta - b
        elif delta < -b:
            f = delta + b
        else:
            f = 0.0
            contact = 0.0
    else:
        f = delta
    fd = k * f + cm * ddelta if (contact != 0.0 or dampgap != 0.0) else 0.0
    # Eqs. 29-32: friction per pair, tabulated per unit normal load
    normal = abs(fd) * contact
    if spexp != 0.0:
        normal *= spf
    ff = normal * ffr
    mp = normal * fmp
    mg = normal * fmg
    # drive: feed-forward torque + tracking of the prescribed angle
    td = tin + igff * alpha - kc * q[0] - cc * v[0]
    fx = fd * cphi + ff * sphi
    fy = fd * sphi - ff * cphi
    acc = (
        (td - ip * alpha - fd * rbp - mp) * inv_ip,
        (-tb - igr * alpha + fd * rbg + mg) * inv_ig,
        (-fx - cpx * v[2] - kpx * q[2]) * inv_mp,
        (fx - cgx * v[3] - kgx * q[3]) * inv_mg,
        (-fy - cpy * v[4] - kpy * q[4]) * inv_mp,
        (fy - cgy * v[5] - kgy * q[5]) * inv_mg,
    )
    return acc, fd, ff, delta, k, td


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

    The array form of the scalar kernel the RK4 loops inline.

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
    q = (y[0], y[1], y[2], y[3], y[4], y[5])
    v = (y[6], y[7], y[8], y[9], y[10], y[11])
    acc, fd, ff, delta, k, td = _rhs_s(t, q, v, b, _consts(par), ptab, gtab)
    for c in range(6):
        dy[c] = v[c]
        dy[6 + c] = acc[c]
    aux[A_FD] = fd
    aux[A_FF] = ff
    aux[A_DELTA] = delta
    aux[A_K] = k
    aux[A_TD] = td


@njit(cache=True, inline="always")
def _axpy(x: tuple, a: float, y: tuple) -> tuple:  # type: ignore[type-arg]
    """Return x + a y for 6-tuples."""
    return (
        x[0] + a * y[0],
        x[1] + a * y[1],
        x[2] + a * y[2],
        x[3] + a * y[3],
        x[4] + a * y[4],
        x[5] + a * y[5],
    )


@njit(cache=True, inline="always")
def _rk4_sum(x: tuple, h6: float, k1: tuple, k2: tuple, k3: tuple, k4: tuple) -> tuple:  # type: ignore[type-arg]
    """Return x + h/6 (k1 + 2 (k2 + k3) + k4) for 6-tuples."""
    return (
        x[0] + h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
        x[1] + h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
        x[2] + h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
        x[3] + h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
        x[4] + h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
        x[5] + h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
    )


@njit(cache=True, inline="always")
def _finite_state(q: tuple, v: tuple, limit: float) -> bool:  # type: ignore[type-arg]
    """Test the state: |x|, |y| < limit, rotations and velocities < 1e12, no NaN."""
    ok = (abs(q[2]) < limit) & (abs(q[3]) < limit)
    ok &= (abs(q[4]) < limit) & (abs(q[5]) < limit)
    ok &= (abs(q[0]) < 1e12) & (abs(q[1]) < 1e12)
    ok &= (abs(v[0]) < 1e12) & (abs(v[1]) < 1e12) & (abs(v[2]) < 1e12)
    ok &= (abs(v[3]) < 1e12) & (abs(v[4]) < 1e12) & (abs(v[5]) < 1e12)
    return ok


@njit(cache=True, inline="always")
def _start(
    y0: NDArray[np.float64], t0: float, h: float, par: NDArray[np.float64], c: tuple
) -> tuple:  # type: ignore[type-arg]
    """State tuples, fluctuation rotation and prescribed rotation at the first node.

    Returns ``q, v, rot, sn, cn, p1``: ``rot = (fluct, pf, rc, rs)`` holds the
    rotation by half a step of the fluctuation phase P_PF t, ``sn, cn`` its sine
    and cosine at the current node (unused at constant speed and for ramps).
    """
    q = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5])
    v = (y0[6], y0[7], y0[8], y0[9], y0[10], y0[11])
    half = 0.5 * h
    pf = par[P_PF]
    fluct = par[P_PROF] == 2.0
    rc = math.cos(pf * half)
    rs = math.sin(pf * half)
    sn = math.sin(pf * t0)
    cn = math.cos(pf * t0)
    return q, v, (fluct, pf, rc, rs), sn, cn, _prescribed_sc(t0, sn, cn, c)


@njit(cache=True, inline="always")
def _half_step_backlash(btab: NDArray[np.float64], n: int, n_steps: int) -> tuple:  # type: ignore[type-arg]
    """Backlash at node n, the half step after it and the next node (``btab``)."""
    if btab.shape[0] == 1:
        bc = btab[0]
        return bc, bc, bc
    return (
        btab[2 * n],
        btab[min(2 * n + 1, 2 * n_steps)],
        btab[min(2 * n + 2, 2 * n_steps)],
    )


@njit(cache=True, inline="always")
def _advance(
    n: int,
    t0: float,
    h: float,
    q: tuple,  # type: ignore[type-arg]
    v: tuple,  # type: ignore[type-arg]
    a1: tuple,  # type: ignore[type-arg]
    b2: float,
    b4: float,
    rot: tuple,  # type: ignore[type-arg]
    sn: float,
    cn: float,
    c: tuple,  # type: ignore[type-arg]
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
) -> tuple:  # type: ignore[type-arg]
    """One classical RK4 step from node n (stage 1 ``a1`` given): new q, v, p1, sn, cn.

    The prescribed rotation is evaluated once per distinct time: the half step
    (stages 2 and 3) and the next node (stage 4, then stage 1 of the next step);
    the fluctuation's sine and cosine advance by rotation, re-anchored on exact
    values every 128 steps.
    """
    half = 0.5 * h
    h6 = h / 6.0
    t = t0 + n * h
    t1 = t0 + (n + 1) * h
    fluct, pf, rc, rs = rot
    if fluct:
        sh = sn * rc + cn * rs
        ch = cn * rc - sn * rs
        if (n + 1) % 128 == 0:
            sn = math.sin(pf * t1)
            cn = math.cos(pf * t1)
        else:
            sn = sh * rc + ch * rs
            cn = ch * rc - sh * rs
        p2 = _prescribed_sc(t + half, sh, ch, c)
        p1 = _prescribed_sc(t1, sn, cn, c)
    else:
        p2 = _prescribed_sc(t + half, 0.0, 1.0, c)
        p1 = _prescribed_sc(t1, 0.0, 1.0, c)
    q2 = _axpy(q, half, v)
    v2 = _axpy(v, half, a1)
    a2 = _rhs_p(p2, q2, v2, b2, c, ptab, gtab)[0]
    q3 = _axpy(q, half, v2)
    v3 = _axpy(v, half, a2)
    a3 = _rhs_p(p2, q3, v3, b2, c, ptab, gtab)[0]
    q4 = _axpy(q, h, v3)
    v4 = _axpy(v, h, a3)
    a4 = _rhs_p(p1, q4, v4, b4, c, ptab, gtab)[0]
    return (
        _rk4_sum(q, h6, v, v2, v3, v4),
        _rk4_sum(v, h6, a1, a2, a3, a4),
        p1,
        sn,
        cn,
    )


@njit(cache=True, inline="always")
def _write_row(
    row: NDArray[np.float64],
    q: tuple,  # type: ignore[type-arg]
    v: tuple,  # type: ignore[type-arg]
    a1: tuple,  # type: ignore[type-arg]
    fd: float,
    ff: float,
    delta: float,
    k: float,
    b: float,
    td: float,
) -> None:
    """Write one node's :data:`CHANNELS` into ``row`` (24,)."""
    for j in range(6):
        row[j] = q[j]
        row[6 + j] = v[j]
        row[12 + j] = a1[j]
    row[18] = fd
    row[19] = ff
    row[20] = delta
    row[21] = k
    row[22] = b
    row[23] = td


@njit(cache=True, inline="always")
def _channel(
    j: int,
    q: tuple,  # type: ignore[type-arg]
    v: tuple,  # type: ignore[type-arg]
    a1: tuple,  # type: ignore[type-arg]
    fd: float,
    ff: float,
    delta: float,
    k: float,
    b: float,
    td: float,
) -> float:
    """Channel ``j`` of :data:`CHANNELS` at one node."""
    if j < 6:
        return q[j]
    if j < 12:
        return v[j - 6]
    if j < 18:
        return a1[j - 12]
    if j == 18:
        return fd
    if j == 19:
        return ff
    if j == 20:
        return delta
    if j == 21:
        return k
    if j == 22:
        return b
    return td


@njit(cache=True, inline="always")
def _state_array(q: tuple, v: tuple) -> NDArray[np.float64]:  # type: ignore[type-arg]
    y = np.empty(N_STATE)
    for j in range(6):
        y[j] = q[j]
        y[6 + j] = v[j]
    return y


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

    The state, the stages and the parameters live in registers (scalar tuples);
    per step: four inlined right-hand sides (:func:`_advance`), one output row,
    one finiteness test. The whole step loop is one numba body, its helpers
    inlined (``inline="always"``), so those tuples never leave registers.
    :func:`rk4_decimate` and :func:`rk4_channels` are the same loop with another
    output.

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
    c = _consts(par)
    q, v, rot, sn, cn, p1 = _start(y0, t0, h, par, c)
    limit = par[P_LIMIT]
    status = STATUS_OK
    last = n_steps
    for n in range(n_steps + 1):
        b1, b2, b4 = _half_step_backlash(btab, n, n_steps)
        a1, fd, ff, delta, k, td = _rhs_p(p1, q, v, b1, c, ptab, gtab)
        if n >= record_from:
            _write_row(out[n - record_from], q, v, a1, fd, ff, delta, k, b1, td)
        if n == n_steps:
            break
        q, v, p1, sn, cn = _advance(
            n, t0, h, q, v, a1, b2, b4, rot, sn, cn, c, ptab, gtab
        )
        if not _finite_state(q, v, limit):
            status = STATUS_DIVERGED
            last = n + 1
            break
    return status, last, _state_array(q, v)


@njit(cache=True)
def _fir_row(
    row: NDArray[np.float64],
    ring: NDArray[np.float64],
    mask: int,
    centre: int,
    taps: NDArray[np.float64],
) -> None:
    """``row += Σ_i taps[i] ring[(centre - i) & mask]``, in the order of i.

    Eight taps per pass over the channels (one load and store of ``row`` per
    eight products instead of per product), the sum still accumulated in the
    order i = 0, 1, ... as in :func:`fir_decimate`, so the result is the same bit
    for bit.
    """
    n_taps = taps.shape[0]
    n_ch = row.shape[0]
    i = 0
    while i + 7 < n_taps:
        s0 = ring[(centre - i) & mask]
        s1 = ring[(centre - i - 1) & mask]
        s2 = ring[(centre - i - 2) & mask]
        s3 = ring[(centre - i - 3) & mask]
        s4 = ring[(centre - i - 4) & mask]
        s5 = ring[(centre - i - 5) & mask]
        s6 = ring[(centre - i - 6) & mask]
        s7 = ring[(centre - i - 7) & mask]
        h0, h1, h2, h3 = taps[i], taps[i + 1], taps[i + 2], taps[i + 3]
        h4, h5, h6, h7 = taps[i + 4], taps[i + 5], taps[i + 6], taps[i + 7]
        for j in range(n_ch):
            a = (((row[j] + h0 * s0[j]) + h1 * s1[j]) + h2 * s2[j]) + h3 * s3[j]
            row[j] = (((a + h4 * s4[j]) + h5 * s5[j]) + h6 * s6[j]) + h7 * s7[j]
        i += 8
    while i < n_taps:
        hi = taps[i]
        src = ring[(centre - i) & mask]
        for j in range(n_ch):
            row[j] += hi * src[j]
        i += 1


FIR_BLOCK = 4
"""Output rows :func:`rk4_decimate` filters together (one pass over their windows)."""


@njit(cache=True)
def fir_block_taps(
    taps: NDArray[np.float64], q: int, n_rows: int
) -> NDArray[np.float64]:
    """Taps of ``n_rows`` consecutive output rows on one window, for :func:`_fir_block`.

    Row k of the result holds ``taps`` shifted by (n_rows - 1 - k) q and zeros
    elsewhere, over the window of all the rows (2 L + 1 + (n_rows - 1) q nodes,
    padded with zeros to a multiple of eight): entry s multiplies the node s
    before the newest one.
    """
    n_taps = taps.shape[0]
    span = n_taps + (n_rows - 1) * q
    span = (span + 7) // 8 * 8
    tp = np.zeros((n_rows, span))
    for k in range(n_rows):
        off = (n_rows - 1 - k) * q
        for i in range(n_taps):
            tp[k, off + i] = taps[i]
    return tp


@njit(cache=True)
def _fir_block(
    acc: NDArray[np.float64],
    ring: NDArray[np.float64],
    mask: int,
    newest: int,
    tp: NDArray[np.float64],
) -> None:
    """Rows of :func:`_fir_row` for several outputs at once: ``acc[k]`` for row k.

    ``acc[k] = Σ_s tp[k, s] ring[(newest - s) & mask]``, s ascending, eight taps
    per pass as :func:`_fir_row`; each group of eight ring rows is read once
    (from the L1 cache) for all the rows instead of once per row, which is what
    bounded the single-row filter. Row k's sum runs over its own taps in the
    order of :func:`fir_decimate`; the zero taps of :func:`fir_block_taps` add
    +0.0 (the ring holds finite values, zeros where never written), so each row
    equals :func:`fir_decimate`'s bit for bit.
    """
    n_rows, span = tp.shape
    n_ch = acc.shape[1]
    acc[:] = 0.0
    for s in range(0, span, 8):
        s0 = ring[(newest - s) & mask]
        s1 = ring[(newest - s - 1) & mask]
        s2 = ring[(newest - s - 2) & mask]
        s3 = ring[(newest - s - 3) & mask]
        s4 = ring[(newest - s - 4) & mask]
        s5 = ring[(newest - s - 5) & mask]
        s6 = ring[(newest - s - 6) & mask]
        s7 = ring[(newest - s - 7) & mask]
        for k in range(n_rows):
            h0, h1, h2, h3 = tp[k, s], tp[k, s + 1], tp[k, s + 2], tp[k, s + 3]
            h4, h5, h6, h7 = tp[k, s + 4], tp[k, s + 5], tp[k, s + 6], tp[k, s + 7]
            row = acc[k]
            for j in range(n_ch):
                a = (((row[j] + h0 * s0[j]) + h1 * s1[j]) + h2 * s2[j]) + h3 * s3[j]
                row[j] = (((a + h4 * s4[j]) + h5 * s5[j]) + h6 * s6[j]) + h7 * s7[j]


@njit(cache=True)
def rk4_decimate(
    y0: NDArray[np.float64],
    t0: float,
    h: float,
    n_steps: int,
    par: NDArray[np.float64],
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
    btab: NDArray[np.float64],
    record_from: int,
    taps: NDArray[np.float64],
    q_dec: int,
    first: int,
    n_out: int,
) -> tuple[int, int, NDArray[np.float64], NDArray[np.float64]]:
    """:func:`rk4_run` with :func:`fir_decimate` fused into its output.

    The recorded nodes go into a ring buffer (in cache) instead of a record of
    every node; each block of :data:`FIR_BLOCK` output rows is filtered as soon
    as the window of its last row is complete (:func:`_fir_block`), the rows
    left over at the end one by one (:func:`_fir_row`), with the products and
    sums of :func:`fir_decimate` in the same order, so ``y`` equals
    ``fir_decimate(out, taps, q_dec, first, n_out)`` of :func:`rk4_run`'s
    ``out`` bit for bit. Needs ``first * q_dec >= L`` (L = (len(taps) - 1) / 2)
    and the last window inside the record.

    Returns
    -------
    status, step, y_final
        As :func:`rk4_run`.
    out : ndarray, shape (n_out, len(CHANNELS))
        The decimated record.
    """
    n_ch = len(CHANNELS)
    half_len = (taps.shape[0] - 1) // 2
    tp = fir_block_taps(taps, q_dec, FIR_BLOCK)
    size = 1
    while size < tp.shape[1]:
        size *= 2
    mask = size - 1
    ring = np.zeros((size, n_ch))
    acc = np.empty((FIR_BLOCK, n_ch))
    y = np.zeros((n_out, n_ch))
    n_blocked = n_out - n_out % FIR_BLOCK
    m = 0
    centre = first * q_dec + half_len
    last_centre = centre + (n_out - 1) * q_dec
    lag = (FIR_BLOCK - 1) * q_dec
    c = _consts(par)
    q, v, rot, sn, cn, p1 = _start(y0, t0, h, par, c)
    limit = par[P_LIMIT]
    status = STATUS_OK
    last = n_steps
    for n in range(n_steps + 1):
        b1, b2, b4 = _half_step_backlash(btab, n, n_steps)
        a1, fd, ff, delta, k, td = _rhs_p(p1, q, v, b1, c, ptab, gtab)
        r = n - record_from
        if r >= 0 and r <= last_centre:
            _write_row(ring[r & mask], q, v, a1, fd, ff, delta, k, b1, td)
            if m < n_blocked:
                if r == centre + lag:
                    _fir_block(acc, ring, mask, r, tp)
                    y[m : m + FIR_BLOCK] = acc
                    m += FIR_BLOCK
                    centre += FIR_BLOCK * q_dec
            elif r == centre:
                _fir_row(y[m], ring, mask, centre, taps)
                m += 1
                centre += q_dec
        if n == n_steps:
            break
        q, v, p1, sn, cn = _advance(
            n, t0, h, q, v, a1, b2, b4, rot, sn, cn, c, ptab, gtab
        )
        if not _finite_state(q, v, limit):
            status = STATUS_DIVERGED
            last = n + 1
            break
    return status, last, _state_array(q, v), y


@njit(cache=True)
def rk4_channels(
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
    columns: NDArray[np.int64],
) -> tuple[int, int, NDArray[np.float64]]:
    """:func:`rk4_run` recording only some channels, channels first.

    ``out`` has shape (len(columns), n_rec) with n_rec <= n_steps + 1 -
    record_from; row j holds channel ``CHANNELS[columns[j]]`` at the nodes
    ``record_from ... record_from + n_rec - 1`` (the same values as the column
    of :func:`rk4_run`'s record).
    """
    n_col = columns.shape[0]
    n_rec = out.shape[1]
    c = _consts(par)
    q, v, rot, sn, cn, p1 = _start(y0, t0, h, par, c)
    limit = par[P_LIMIT]
    status = STATUS_OK
    last = n_steps
    for n in range(n_steps + 1):
        b1, b2, b4 = _half_step_backlash(btab, n, n_steps)
        a1, fd, ff, delta, k, td = _rhs_p(p1, q, v, b1, c, ptab, gtab)
        r = n - record_from
        if r >= 0 and r < n_rec:
            for j in range(n_col):
                out[j, r] = _channel(columns[j], q, v, a1, fd, ff, delta, k, b1, td)
        if n == n_steps:
            break
        q, v, p1, sn, cn = _advance(
            n, t0, h, q, v, a1, b2, b4, rot, sn, cn, c, ptab, gtab
        )
        if not _finite_state(q, v, limit):
            status = STATUS_DIVERGED
            last = n + 1
            break
    return status, last, _state_array(q, v)


@njit(cache=True)
def fir_decimate(
    x: NDArray[np.float64], taps: NDArray[np.float64], q: int, first: int, n_out: int
) -> NDArray[np.float64]:
    """Zero-phase FIR filter and keep every q-th row, rows ``first ... first+n_out-1``.

    ``y[m] = Σ_i taps[i] x[(first + m) q + L - i]`` with L = (len(taps) - 1) / 2,
    i.e. ``scipy.signal.resample_poly(x, 1, q, axis=0)`` (its default Kaiser FIR as
    ``taps``) on the output rows whose window lies inside ``x``; only those rows
    are computed (the anti-aliasing margin keeps them inside).

    Parameters
    ----------
    x : ndarray, shape (n, n_channels)
        Integrator-rate record (rows: nodes, contiguous channels).
    taps : ndarray, shape (2 L + 1,)
    q : int
        Decimation.
    first, n_out : int
        First output row and number of rows.

    Returns
    -------
    y : ndarray, shape (n_out, n_channels)
    """
    n_ch = x.shape[1]
    half = (taps.shape[0] - 1) // 2
    y = np.zeros((n_out, n_ch))
    for m in range(n_out):
        centre = (first + m) * q + half
        row = y[m]
        for i in range(taps.shape[0]):
            hi = taps[i]
            src = x[centre - i]
            for c in range(n_ch):
                row[c] += hi * src[c]
    return y


@njit(cache=True)
def wm_uniform(
    b0: float,
    amps: NDArray[np.float64],
    rates: NDArray[np.float64],
    psi0: float,
    dpsi: float,
    n: int,
) -> NDArray[np.float64]:
    """``b0 - Σ_k amps[k] sin(rates[k] (psi0 + j dpsi))`` for j = 0 ... n-1.

    The backlash table of a constant speed (uniform mesh angle): the sines advance
    by rotation in four interleaved chains (step 4 dpsi), each re-anchored on exact
    sines every 256 of its nodes (error ~1e-13 of the amplitude).
    """
    out = np.full(n, b0)
    n_k = amps.shape[0]
    for k in range(n_k):
        a = amps[k]
        if a == 0.0:
            continue
        w = rates[k]
        # four interleaved rotation chains (nodes j, j+1, j+2, j+3; rotation by
        # 4 dpsi), so that the recurrence is not bound by its own latency
        rc = math.cos(4.0 * w * dpsi)
        rs = math.sin(4.0 * w * dpsi)
        for j0 in range(0, n, 1024):
            arg = w * (psi0 + j0 * dpsi)
            s0, c0 = math.sin(arg), math.cos(arg)
            arg = w * (psi0 + (j0 + 1) * dpsi)
            s1, c1 = math.sin(arg), math.cos(arg)
            arg = w * (psi0 + (j0 + 2) * dpsi)
            s2, c2 = math.sin(arg), math.cos(arg)
            arg = w * (psi0 + (j0 + 3) * dpsi)
            s3, c3 = math.sin(arg), math.cos(arg)
            j_end = min(j0 + 1024, n)
            j = j0
            while j + 3 < j_end:
                out[j] -= a * s0
                out[j + 1] -= a * s1
                out[j + 2] -= a * s2
                out[j + 3] -= a * s3
                s0, c0 = s0 * rc + c0 * rs, c0 * rc - s0 * rs
                s1, c1 = s1 * rc + c1 * rs, c1 * rc - s1 * rs
                s2, c2 = s2 * rc + c2 * rs, c2 * rc - s2 * rs
                s3, c3 = s3 * rc + c3 * rs, c3 * rc - s3 * rs
                j += 4
            if j < j_end:
                out[j] -= a * s0
            if j + 1 < j_end:
                out[j + 1] -= a * s1
            if j + 2 < j_end:
                out[j + 2] -= a * s2
    return out


@njit(cache=True)
def contact_backlash_nodes(
    b0: float,
    theta: NDArray[np.float64],
    share: NDArray[np.float64],
    z_p: float,
    profile: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Backlash of the ``"contact"`` drive at pinion angles [m].

    ``b0 - Σ_j share_j(θ) R_j(φ)``, φ = z_p θ mod 2π, with ``share`` (slots, n + 1)
    the load shares over one revolution (last column = first) and ``profile``
    (slots, M + 1) the flank profile per slot on φ = 2π i / M (both linearly
    interpolated); = ``synth.excitation.contact_backlash`` within the table's
    interpolation error.
    """
    n = theta.shape[0]
    out = np.empty(n)
    n_s = share.shape[0]
    n_p = share.shape[1] - 1
    m = profile.shape[1] - 1
    two_pi = 2.0 * math.pi
    inv_dth = n_p / two_pi
    inv_dphi = m / two_pi
    for i in range(n):
        th = theta[i]
        t = th - two_pi * math.floor(th / two_pi)
        x = t * inv_dth
        ix = int(x)
        if ix >= n_p:
            ix = n_p - 1
        fx = x - ix
        ph = z_p * th
        ph = ph - two_pi * math.floor(ph / two_pi)
        y = ph * inv_dphi
        iy = int(y)
        if iy >= m:
            iy = m - 1
        fy = y - iy
        acc = 0.0
        for j in range(n_s):
            # no test for sh == 0 (a slot out of contact): its term is +-0, which
            # leaves acc as it is (finite tables), and the loop has no branch
            s0 = share[j, ix]
            sh = s0 + fx * (share[j, ix + 1] - s0)
            p0 = profile[j, iy]
            acc += sh * (p0 + fy * (profile[j, iy + 1] - p0))
        out[i] = b0 - acc
    return out


@njit(cache=True)
def prescribed_uniform(
    par: NDArray[np.float64], t0: float, dt: float, n: int
) -> NDArray[np.float64]:
    """Prescribed pinion angle, speed and acceleration at t_j = t0 + j dt, j < n.

    The profile of ``par`` (as in :func:`rhs`); for the fluctuation the sine and
    cosine of its phase advance by rotation, re-anchored on exact values every 256
    nodes (relative error ~1e-15), instead of three transcendentals per node.

    Returns
    -------
    out : ndarray, shape (3, n)
        Angle [rad], speed [rad/s], acceleration [rad/s^2].
    """
    out = np.empty((3, n))
    w0, prof, pa, pf = par[P_W0], par[P_PROF], par[P_PA], par[P_PF]
    if prof == 0.0:
        for j in range(n):
            out[0, j] = w0 * (t0 + j * dt)
            out[1, j] = w0
            out[2, j] = 0.0
    elif prof == 1.0:
        for j in range(n):
            t = t0 + j * dt
            if t <= 0.0:
                out[0, j] = w0 * t
                out[1, j] = w0
                out[2, j] = 0.0
            else:
                out[0, j] = w0 * t + 0.5 * pa * t * t
                out[1, j] = w0 + pa * t
                out[2, j] = pa
    else:
        rc = math.cos(pf * dt)
        rs = math.sin(pf * dt)
        s = 0.0
        co = 1.0
        for j in range(n):
            t = t0 + j * dt
            if j % 256 == 0:
                s = math.sin(pf * t)
                co = math.cos(pf * t)
            out[0, j] = w0 * t + w0 * pa * (1.0 - co) / pf
            out[1, j] = w0 * (1.0 + pa * s)
            out[2, j] = w0 * pa * pf * co
            s, co = s * rc + co * rs, co * rc - s * rs
    return out


@njit(cache=True)
def prescribed_angle(
    par: NDArray[np.float64], t0: float, dt: float, n: int
) -> NDArray[np.float64]:
    """Return the angle row of :func:`prescribed_uniform` alone, bit for bit.

    What the backlash tables and the pinion angle of a record need, without the
    speed and acceleration rows.

    Returns
    -------
    angle : ndarray, shape (n,)
        Prescribed pinion angle at t0 + j dt [rad].
    """
    out = np.empty(n)
    w0, prof, pa, pf = par[P_W0], par[P_PROF], par[P_PA], par[P_PF]
    if prof == 0.0:
        for j in range(n):
            out[j] = w0 * (t0 + j * dt)
    elif prof == 1.0:
        for j in range(n):
            t = t0 + j * dt
            if t <= 0.0:
                out[j] = w0 * t
            else:
                out[j] = w0 * t + 0.5 * pa * t * t
    else:
        rc = math.cos(pf * dt)
        rs = math.sin(pf * dt)
        s = 0.0
        co = 1.0
        for j in range(n):
            t = t0 + j * dt
            if j % 256 == 0:
                s = math.sin(pf * t)
                co = math.cos(pf * t)
            out[j] = w0 * t + w0 * pa * (1.0 - co) / pf
            s, co = s * rc + co * rs, co * rc - s * rs
    return out


@njit(cache=True)
def wm_taylor_table(
    b0: float,
    amps: NDArray[np.float64],
    rates: NDArray[np.float64],
    psi0: float,
    dpsi: float,
    n: int,
    order: int,
) -> NDArray[np.float64]:
    """Taylor coefficients of ``b(ψ) = b0 - Σ_k amps[k] sin(rates[k] ψ)`` on a grid.

    Row i holds ``b^(m)(ψ_i) / m!`` for m = 0 ... order at ψ_i = psi0 + i dpsi
    (i < n); the sines and cosines advance by rotation, re-anchored on exact values
    every 256 nodes, as in :func:`wm_uniform`.
    """
    c = np.zeros((n, order + 1))
    for i in range(n):
        c[i, 0] = b0
    cs = np.empty(order + 1)
    cc = np.empty(order + 1)
    for k in range(amps.shape[0]):
        a = amps[k]
        if a == 0.0:
            continue
        w = rates[k]
        # d^m/dψ^m of -a sin(w ψ) / m! = cs[m] sin(w ψ) + cc[m] cos(w ψ)
        p = -a
        for m in range(order + 1):
            r = m % 4
            cs[m] = p if r == 0 else (-p if r == 2 else 0.0)
            cc[m] = p if r == 1 else (-p if r == 3 else 0.0)
            p *= w / (m + 1)
        rc = math.cos(w * dpsi)
        rs = math.sin(w * dpsi)
        s = 0.0
        co = 1.0
        for i in range(n):
            if i % 256 == 0:
                arg = w * (psi0 + i * dpsi)
                s = math.sin(arg)
                co = math.cos(arg)
            row = c[i]
            for m in range(order + 1):
                row[m] += cs[m] * s + cc[m] * co
            s, co = s * rc + co * rs, co * rc - s * rs
    return c


@njit(cache=True)
def taylor_eval(
    coef: NDArray[np.float64], psi0: float, dpsi: float, psi: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Evaluate the Taylor table of :func:`wm_taylor_table` at ``psi``.

    Each point uses the expansion about its nearest grid node (|ε| ≤ dpsi / 2), by
    Horner's rule; the points must lie within the grid.
    """
    n = psi.shape[0]
    out = np.empty(n)
    order = coef.shape[1] - 1
    inv = 1.0 / dpsi
    last = coef.shape[0] - 1
    for j in range(n):
        x = (psi[j] - psi0) * inv
        i = min(max(int(x + 0.5), 0), last)  # x >= 0 inside the grid: rounds
        e = psi[j] - (psi0 + i * dpsi)
        row = coef[i]
        acc = row[order]
        for m in range(order - 1, -1, -1):
            acc = acc * e + row[m]
        out[j] = acc
    return out


@njit(cache=True)
def rotations(
    out: NDArray[np.float64], par: NDArray[np.float64], dt: float
) -> NDArray[np.float64]:
    """Total rotations of a record of :func:`rk4_run` sampled at t_j = j dt.

    Rows: θ_p, θ_g [rad], ω_p, ω_g [rad/s], α_p, α_g [rad/s^2] (prescribed rotation
    of :func:`prescribed_uniform` plus the vibration) and the dynamic transmission
    error r_bp u_p − r_bg u_g [m], in one pass over ``out`` (rows j = 0 ... n-1).
    """
    n = out.shape[0]
    pre = prescribed_uniform(par, 0.0, dt, n)
    ratio, rbp, rbg = par[P_RATIO], par[P_RBP], par[P_RBG]
    res = np.empty((7, n))
    for j in range(n):
        row = out[j]
        th, w, alpha = pre[0, j], pre[1, j], pre[2, j]
        res[0, j] = th + row[0]
        res[1, j] = ratio * th + row[1]
        res[2, j] = w + row[6]
        res[3, j] = ratio * w + row[7]
        res[4, j] = alpha + row[12]
        res[5, j] = ratio * alpha + row[13]
        res[6, j] = rbp * row[0] - rbg * row[1]
    return res


@njit(cache=True)
def _biquad_pass(
    sec: NDArray[np.float64],
    x: NDArray[np.float64],
    z: NDArray[np.float64],
    lo: int,
    hi: int,
    reverse: bool,
) -> None:
    """One second-order section over ``x[:, lo:hi]`` in place, state ``z`` (n_ch, 2).

    The transposed direct form II of ``scipy.signal.sosfilt`` (its operations in
    its order, so the same values bit for bit); backwards from ``hi - 1`` when
    ``reverse`` (= ``sosfilt`` of the reversed signal). Four channels are
    filtered together, their recursions interleaved in registers.
    """
    b0, b1, b2, a1, a2 = sec[0], sec[1], sec[2], sec[4], sec[5]
    n = hi - lo
    if x.shape[0] == 4:
        u0, u1, v0, v1 = z[0, 0], z[0, 1], z[1, 0], z[1, 1]
        w0, w1, r0, r1 = z[2, 0], z[2, 1], z[3, 0], z[3, 1]
        for kk in range(n):
            k = hi - 1 - kk if reverse else lo + kk
            xa, xb, xc, xd = x[0, k], x[1, k], x[2, k], x[3, k]
            ya = b0 * xa + u0
            yb = b0 * xb + v0
            yc = b0 * xc + w0
            yd = b0 * xd + r0
            u0 = b1 * xa - a1 * ya + u1
            v0 = b1 * xb - a1 * yb + v1
            w0 = b1 * xc - a1 * yc + w1
            r0 = b1 * xd - a1 * yd + r1
            u1 = b2 * xa - a2 * ya
            v1 = b2 * xb - a2 * yb
            w1 = b2 * xc - a2 * yc
            r1 = b2 * xd - a2 * yd
            x[0, k], x[1, k], x[2, k], x[3, k] = ya, yb, yc, yd
        z[0, 0], z[0, 1], z[1, 0], z[1, 1] = u0, u1, v0, v1
        z[2, 0], z[2, 1], z[3, 0], z[3, 1] = w0, w1, r0, r1
        return
    for i in range(x.shape[0]):
        s0, s1 = z[i, 0], z[i, 1]
        for kk in range(n):
            k = hi - 1 - kk if reverse else lo + kk
            xn = x[i, k]
            y = b0 * xn + s0
            s0 = b1 * xn - a1 * y + s1
            s1 = b2 * xn - a2 * y
            x[i, k] = y
        z[i, 0], z[i, 1] = s0, s1


@njit(cache=True)
def _sos_pass(
    sos: NDArray[np.float64],
    x: NDArray[np.float64],
    z: NDArray[np.float64],
    lo: int,
    hi: int,
    reverse: bool,
) -> None:
    """Apply ``scipy.signal.sosfilt`` to ``x[:, lo:hi]`` in place, state ``z``.

    ``z`` has shape (n_ch, n_sec, 2).

    Section after section over the whole span: each section sees the same
    input sequence as in ``sosfilt``'s sample-by-sample cascade, so the result
    is the same bit for bit.
    """
    for s in range(sos.shape[0]):
        zs = np.ascontiguousarray(z[:, s, :])
        _biquad_pass(sos[s], x, zs, lo, hi, reverse)
        z[:, s, :] = zs


@njit(cache=True)
def sensor_filter(
    x: NDArray[np.float64],
    path: NDArray[np.float64],
    aa: NDArray[np.float64],
    aa_zi: NDArray[np.float64],
    edge: int,
) -> NDArray[np.float64]:
    """Apply the sensor's filters at the input rate: transfer path, then zero phase.

    ``scipy.signal.sosfiltfilt(aa, scipy.signal.sosfilt(path, x, axis=-1),
    axis=-1)`` (odd extension of ``edge`` samples at both ends, initial states
    ``aa_zi`` = ``sosfilt_zi(aa)`` scaled by the first sample of each pass)
    with the same operations in the same order, so the same values bit for bit;
    the channels are filtered together (their recursions interleave) and the
    extension is built in place.

    Parameters
    ----------
    x : ndarray, shape (n_ch, n)
        Signals at the input rate.
    path : ndarray, shape (n_path, 6)
        Transfer-path sections (zero initial state).
    aa, aa_zi : ndarray, shapes (n_sec, 6), (n_sec, 2)
        Anti-alias sections and ``sosfilt_zi`` of them.
    edge : int
        Odd-extension length (``sosfiltfilt``'s default ``padlen``), < n.

    Returns
    -------
    ext : ndarray, shape (n_ch, n + 2 edge)
        The filtered signals are ``ext[:, edge:edge + n]`` (the rest is the
        extension).
    """
    n_ch, n = x.shape
    ext = np.empty((n_ch, n + 2 * edge))
    for i in range(n_ch):
        for k in range(n):
            ext[i, edge + k] = x[i, k]
    z = np.zeros((n_ch, path.shape[0], 2))
    _sos_pass(path, ext, z, edge, edge + n, False)
    for i in range(n_ch):
        left = 2 * ext[i, edge]
        right = 2 * ext[i, edge + n - 1]
        for k in range(edge):
            ext[i, k] = left - ext[i, 2 * edge - k]
            ext[i, edge + n + k] = right - ext[i, edge + n - 2 - k]
    n_sec = aa.shape[0]
    z = np.empty((n_ch, n_sec, 2))
    for i in range(n_ch):
        for s in range(n_sec):
            z[i, s, 0] = aa_zi[s, 0] * ext[i, 0]
            z[i, s, 1] = aa_zi[s, 1] * ext[i, 0]
    _sos_pass(aa, ext, z, 0, n + 2 * edge, False)
    last = n + 2 * edge - 1
    for i in range(n_ch):
        for s in range(n_sec):
            z[i, s, 0] = aa_zi[s, 0] * ext[i, last]
            z[i, s, 1] = aa_zi[s, 1] * ext[i, last]
    _sos_pass(aa, ext, z, 0, n + 2 * edge, True)
    return ext


@njit(cache=True, fastmath=True)
def mean_abs_deviation(
    amps: NDArray[np.float64],
    rates: NDArray[np.float64],
    mean: NDArray[np.float64],
    step: float,
    n: int,
) -> NDArray[np.float64]:
    """Mean over t_j = j step (j < n) of |Σ_k amps[k, d] sin(rates[k] t_j) − mean[d]|.

    The mean absolute deviation of unit W-M series (R_ac(D) of
    ``synth.excitation.roughness_normaliser``); replaces
    ``numpy.mean(abs(w - w.mean()))`` of ``roughness_normaliser_direct``.

    All columns d at once; the sines advance by rotation, re-anchored on exact
    sines every 64 samples (error ~1e-14).
    """
    n_k, n_d = amps.shape
    acc = np.zeros(n_d)
    cs = np.empty(n_k)
    sn = np.empty(n_k)
    rc = np.empty(n_k)
    rs = np.empty(n_k)
    w = np.empty(n_d)
    for k in range(n_k):
        rc[k] = math.cos(rates[k] * step)
        rs[k] = math.sin(rates[k] * step)
    for j in range(n):
        if j % 64 == 0:
            for k in range(n_k):
                cs[k] = math.cos(rates[k] * (j * step))
                sn[k] = math.sin(rates[k] * (j * step))
        for d in range(n_d):
            w[d] = -mean[d]
        for k in range(n_k):
            sk = sn[k]
            for d in range(n_d):
                w[d] += amps[k, d] * sk
            c, s = cs[k], sn[k]
            cs[k] = c * rc[k] - s * rs[k]
            sn[k] = s * rc[k] + c * rs[k]
        for d in range(n_d):
            acc[d] += abs(w[d])
    return acc / n
