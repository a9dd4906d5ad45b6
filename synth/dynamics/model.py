r"""The assembled 6-DOF model of one run and its integration.

A :class:`DynamicModel` (built by :func:`synth.dynamics.build_model`) is
everything the compiled integrator needs: the parameter vector and tables of
:mod:`synth._kernels`, the step and the initial state. :func:`run_model`
integrates it; :meth:`DynamicModel.rhs` is the readable twin of the compiled
right-hand side (Eqs. 25-34 in [1]_), for ``scipy.integrate.solve_ivp``.

References
----------
.. [1] Cheng et al. (2022), Machines 10(2), 154: Eqs. 25-34 as a model
   object (the full reference: docs/physics.md §10).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth import _kernels as _k
from synth.excitation import (
    Backlash,
    contact_backlash,
    fractal_backlash,
)
from synth.params import GearPair, Spall

__all__ = [
    "DynamicModel",
    "IntegrationError",
    "prescribed_rotation",
    "run_model",
    "run_model_channels",
    "run_model_decimated",
]


class IntegrationError(ValueError):
    """The integration diverged or produced a non-finite state."""


def prescribed_rotation(
    par: NDArray[np.float64], t: NDArray[np.float64] | float
) -> tuple[Any, Any, Any]:
    """Prescribed pinion angle [rad], speed [rad/s], acceleration [rad/s^2] at t.

    The speed profile encoded in the kernel's parameter vector ``par``
    (constant, ramp from t = 0, or sinusoidal fluctuation); the readable twin
    of :func:`synth._kernels.prescribed_uniform`.
    """
    t = np.asarray(t, dtype=np.float64)
    w0 = par[_k.P_W0]
    if par[_k.P_PROF] == 0:
        return w0 * t, np.full_like(t, w0), np.zeros_like(t)
    if par[_k.P_PROF] == 1:
        a = np.where(t > 0, par[_k.P_PA], 0.0)
        tp = np.maximum(t, 0.0)
        return w0 * t + 0.5 * a * tp**2, w0 + a * tp, a
    amp, wf = par[_k.P_PA], par[_k.P_PF]
    return (
        w0 * t + w0 * amp * (1 - np.cos(wf * t)) / wf,
        w0 * (1 + amp * np.sin(wf * t)),
        w0 * amp * wf * np.cos(wf * t),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class DynamicModel:
    r"""Everything the integrator needs for one run.

    Built by :func:`synth.dynamics.build_model`.

    Attributes
    ----------
    pair, spall : GearPair, Spall or None
    speed_rpm : float
        Nominal (start / mean) pinion speed [rpm].
    par : ndarray, shape (N_PARAMS,)
        Parameter vector of :mod:`synth._kernels`.
    ptab, gtab : ndarray
        Pinion- and gear-angle tables (see :mod:`synth._kernels`).
    btab : ndarray
        Backlash at the half-step nodes [m].
    step : float
        Integrator step h [s].
    decimation : int
        Integrator samples per output sample.
    t0 : float
        Time of the first node [s] (negative: settling).
    n_steps : int
        Number of RK4 steps.
    y0 : ndarray, shape (12,)
        Initial state.
    k_mean : float
        Mean mesh stiffness of the healthy pair [N/m].
    omega_n : float
        :math:`\sqrt{k_{mean}/m_e}` [rad/s].
    natural_frequencies : ndarray, shape (6,)
        Of the linearised system at the largest table stiffness [rad/s].
    wm_terms : int
        Number of W-M terms used in the backlash.
    backlash : Backlash
        Backlash parameters (for the Python right-hand side).
    input_torque : float
        T_in [N m].
    info : mapping
        Derived values: ``mesh_damping`` [N s/m], ``drive_stiffness``
        [N m/rad], ``drive_damping`` [N m s/rad], ``friction_loss_torque``
        [N m], ``mean_friction_per_load`` [-], ``contact_share`` (the load
        shares of the stiffness table).
    """

    pair: GearPair
    spall: Spall | None
    speed_rpm: float
    par: NDArray[np.float64]
    ptab: NDArray[np.float64]
    gtab: NDArray[np.float64]
    btab: NDArray[np.float64]
    step: float
    decimation: int
    t0: float
    n_steps: int
    y0: NDArray[np.float64]
    k_mean: float
    omega_n: float
    natural_frequencies: NDArray[np.float64]
    wm_terms: int
    backlash: Backlash
    input_torque: float
    info: Mapping[str, Any] = field(default_factory=dict)

    def prescribed(self, t: NDArray[np.float64] | float) -> tuple[Any, Any, Any]:
        """Prescribed pinion angle [rad], speed [rad/s], acceleration [rad/s^2]."""
        return prescribed_rotation(self.par, t)

    def backlash_at(self, t: float) -> float:
        """Backlash b at time t from the W-M series directly [m] (Python path)."""
        if self.btab.shape[0] == 1:
            return float(self.btab[0])
        th = self.prescribed(t)[0]
        if self.backlash.drive == "contact":
            return float(
                contact_backlash(
                    np.array([th]),
                    self.backlash,
                    self.info["contact_share"],
                    self.pair.z_pinion,
                    n_terms=self.wm_terms,
                )[0]
            )
        return float(
            fractal_backlash(
                self.pair.z_pinion * th, self.backlash, n_terms=self.wm_terms
            )
        )

    def rhs(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """Evaluate the equations of :func:`synth._kernels.rhs` in plain Python/NumPy.

        For ``scipy.integrate.solve_ivp`` (tests and the benchmark): the tables are
        interpolated with ``numpy.interp`` and the backlash series is summed directly.

        Parameters
        ----------
        t : float
            Time [s].
        y : ndarray, shape (12,)
            State.

        Returns
        -------
        dy : ndarray, shape (12,)
        """
        p = self.par
        th0, w, alpha = (float(v) for v in self.prescribed(t))
        ratio = p[_k.P_RATIO]
        theta_p = th0 + y[0]
        theta_g = ratio * th0 + y[1]
        wp, wg = w + y[6], ratio * w + y[7]
        n_p = int(p[_k.P_NP])
        xp = np.arange(n_p + 1) / p[_k.P_INVDP]
        tp = theta_p % (2 * np.pi)
        k, ffr, fmp, fmg, ep, dep = (
            np.interp(tp, xp, self.ptab[:, c]) for c in range(6)
        )
        if int(p[_k.P_NG]) > 1:
            xg = np.arange(int(p[_k.P_NG]) + 1) / p[_k.P_INVDG]
            tg = theta_g % (2 * np.pi)
            eg, deg = (np.interp(tg, xg, self.gtab[:, c]) for c in range(2))
        else:
            eg = deg = 0.0
        rbp, rbg, cphi, sphi = p[_k.P_RBP], p[_k.P_RBG], p[_k.P_CPHI], p[_k.P_SPHI]
        delta = (
            rbp * y[0]
            - rbg * y[1]
            + (y[2] - y[3]) * cphi
            + (y[4] - y[5]) * sphi
            - ep
            - eg
        )
        ddelta = (
            rbp * y[6]
            - rbg * y[7]
            + (y[8] - y[9]) * cphi
            + (y[10] - y[11]) * sphi
            - dep * wp
            - deg * wg
        )
        b = self.backlash_at(t)
        contact = True
        if p[_k.P_GAP]:
            if delta > b:
                f = delta - b
            elif delta < -b:
                f = delta + b
            else:
                f, contact = 0.0, False
        else:
            f = delta
        fd = k * f + p[_k.P_CM] * ddelta if (contact or p[_k.P_DAMPGAP]) else 0.0
        normal = abs(fd) if contact else 0.0
        spf = (w / p[_k.P_W0]) ** p[_k.P_SPEXP] if p[_k.P_PROF] else 1.0
        ff, mp, mg = normal * ffr * spf, normal * fmp * spf, normal * fmg * spf
        td = p[_k.P_TIN] + p[_k.P_IGFF] * alpha - p[_k.P_KC] * y[0] - p[_k.P_CC] * y[6]
        fx = fd * cphi + ff * sphi
        fy = fd * sphi - ff * cphi
        return np.array(
            [
                y[6],
                y[7],
                y[8],
                y[9],
                y[10],
                y[11],
                (td - p[_k.P_IP] * alpha - fd * rbp - mp) / p[_k.P_IP],
                (-p[_k.P_TB] - p[_k.P_IGR] * alpha + fd * rbg + mg) / p[_k.P_IG],
                (-fx - p[_k.P_CPX] * y[8] - p[_k.P_KPX] * y[2]) / p[_k.P_MP],
                (fx - p[_k.P_CGX] * y[9] - p[_k.P_KGX] * y[3]) / p[_k.P_MG],
                (-fy - p[_k.P_CPY] * y[10] - p[_k.P_KPY] * y[4]) / p[_k.P_MP],
                (fy - p[_k.P_CGY] * y[11] - p[_k.P_KGY] * y[5]) / p[_k.P_MG],
            ]
        )


def _integration_error(model: DynamicModel, step: int) -> IntegrationError:
    t_fail = model.t0 + step * model.step
    return IntegrationError(
        f"integration diverged at t = {t_fail:.6g} s (|x|, |y| > "
        f"{model.par[_k.P_LIMIT]:g} m or non-finite state); check the "
        "parameters or "
        "reduce the step"
    )


def _checked(
    model: DynamicModel, status: int, step: int, out: NDArray[np.float64]
) -> None:
    # one sum instead of an isfinite mask: NaN and inf propagate into it (the
    # kernel bounds the state, so a finite record cannot overflow the sum)
    if status != _k.STATUS_OK or not math.isfinite(float(out.sum())):
        raise _integration_error(model, step)


def _kernel_args(model: DynamicModel) -> tuple[Any, ...]:
    return (
        model.y0,
        model.t0,
        model.step,
        model.n_steps,
        model.par,
        model.ptab,
        model.gtab,
        model.btab,
    )


def run_model(model: DynamicModel, *, record_from: int = 0) -> NDArray[np.float64]:
    """Integrate a :class:`DynamicModel` with the compiled RK4 kernel.

    Parameters
    ----------
    model : DynamicModel
        From :func:`synth.dynamics.build_model` (change ``y0`` with
        ``dataclasses.replace``).
    record_from : int, default 0
        First step node kept.

    Returns
    -------
    out : ndarray, shape (n_steps + 1 - record_from, len(synth._kernels.CHANNELS))
        Node n at time ``model.t0 + (record_from + n) * model.step``.

    Raises
    ------
    IntegrationError
        On divergence or a non-finite state.
    """
    n_rec = model.n_steps + 1 - record_from
    out = np.empty((n_rec, len(_k.CHANNELS)))
    status, step, _ = _k.rk4_run(*_kernel_args(model), out, record_from)
    _checked(model, status, step, out)
    return out


def run_model_decimated(
    model: DynamicModel,
    *,
    record_from: int,
    taps: NDArray[np.float64],
    decimation: int,
    first: int,
    n_out: int,
) -> NDArray[np.float64]:
    """:func:`run_model` followed by the zero-phase FIR decimation, fused.

    Equals ``synth._kernels.fir_decimate(run_model(model,
    record_from=record_from), taps, decimation, first, n_out)`` bit for bit,
    without the record of every node (:func:`synth._kernels.rk4_decimate`);
    the windows must lie inside the record (``first * decimation >= L`` and
    ``(first + n_out - 1) * decimation + L <= n_steps - record_from``, L the
    FIR's half length).

    Returns
    -------
    out : ndarray, shape (n_out, len(synth._kernels.CHANNELS))
    """
    half = (taps.size - 1) // 2
    if first * decimation < half or (
        (first + n_out - 1) * decimation + half > model.n_steps - record_from
    ):
        raise ValueError("the FIR windows must lie inside the recorded nodes")
    status, step, _, out = _k.rk4_decimate(
        *_kernel_args(model), record_from, taps, decimation, first, n_out
    )
    _checked(model, status, step, out)
    return out


def run_model_channels(
    model: DynamicModel,
    *,
    record_from: int,
    channels: tuple[str, ...],
    n_rec: int | None = None,
) -> NDArray[np.float64]:
    """:func:`run_model` recording only ``channels`` (names of ``CHANNELS``).

    Returns
    -------
    out : ndarray, shape (len(channels), n_rec)
        Channels first, the nodes ``record_from ...`` (``n_rec`` of them, default
        all to the last); row j equals the column ``channels[j]`` of
        :func:`run_model`'s record bit for bit.
    """
    columns = np.array([_k.CHANNELS.index(c) for c in channels], dtype=np.int64)
    n_all = model.n_steps + 1 - record_from
    n_rec = n_all if n_rec is None else n_rec
    if not 0 <= n_rec <= n_all:
        raise ValueError(f"n_rec must be in [0, {n_all}], got {n_rec}")
    out = np.empty((columns.size, n_rec))
    status, step, _ = _k.rk4_channels(*_kernel_args(model), out, record_from, columns)
    _checked(model, status, step, out)
    return out
