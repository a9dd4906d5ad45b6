"""RK4's error against DOP853 as the step shrinks, at 600 and 3000 rpm (issue 13).

Run: ``python benchmarks/step_error.py [--periods 50] [--refine 1 2 4 8]
[--speeds 600 3000]``. Prints the Markdown table of docs/integration_accuracy.md.

Case: the paper's healthy pair with the model's defaults (fractal backlash of
the ``"contact"`` drive, Xu friction, static TE), output at 10 kHz, no settling
span, over ``--periods`` mesh periods. The default step h0 (ω_max h ≤ 0.35) is
divided by each ``--refine`` factor. The number of W-M backlash terms is held
at the one the default step keeps (``Backlash(n_terms=...)``): otherwise a
smaller step keeps more terms (:func:`synth.dynamics.tables.wm_term_count`),
the equations change with h and the error no longer measures the integrator.

Reference: ``scipy.integrate.solve_ivp`` DOP853 (rtol 1e-10, atol 1e-14 rad,
1e-15 m and their rates × 1e3) on the compiled right-hand side with the backlash
summed directly at each time, evaluated at the 10 kHz output times. Error: the
largest over the six displacement channels of |RK4 − ref|₂ / |ref − mean(ref)|₂
(relative L2). Observed order: log2 of the ratio of errors at h and h/2.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from synth import _kernels as K
from synth.dynamics import Backlash, Integration, build_model, run_model
from synth.params import GearPair

FS = 10_000.0
ATOL = np.r_[np.full(2, 1e-14), np.full(4, 1e-15), np.full(2, 1e-11), np.full(4, 1e-12)]


def reference(model, t_eval: np.ndarray) -> np.ndarray:
    """DOP853 (rtol 1e-10) on the compiled rhs, the backlash summed directly."""
    dy, aux = np.empty(12), np.empty(5)

    def f(t, y):
        K.rhs(t, y, model.backlash_at(t), model.par, model.ptab, model.gtab, dy, aux)
        return dy.copy()

    sol = solve_ivp(
        f,
        (t_eval[0], t_eval[-1]),
        model.y0,
        method="DOP853",
        rtol=1e-10,
        atol=ATOL,
        t_eval=t_eval,
    )
    if not sol.success:
        raise RuntimeError(f"DOP853 reference failed: {sol.message}")
    return sol.y.T


def relative_l2(out: np.ndarray, ref: np.ndarray) -> float:
    """Largest over the displacement channels of |error| / |fluctuation of ref|."""
    return max(
        float(
            np.linalg.norm(out[:, c] - ref[:, c])
            / np.linalg.norm(ref[:, c] - ref[:, c].mean())
        )
        for c in range(6)
    )


def study(pair: GearPair, rpm: float, periods: float, refine: list[int]) -> list[tuple]:
    """Rows (factor, h, ω_max h, error) for one speed."""
    duration = periods / pair.mesh_frequency(rpm)
    integ = Integration(settle_time=0.0)
    m0 = build_model(pair, speed_rpm=rpm, duration=duration, fs=FS, integration=integ)
    backlash = Backlash(n_terms=m0.wm_terms)
    rows, ref = [], None
    for k in refine:
        m = build_model(
            pair,
            speed_rpm=rpm,
            duration=duration,
            fs=FS,
            backlash=backlash,
            integration=Integration(settle_time=0.0, step=m0.step / k),
        )
        out = run_model(m)[:: m.decimation]
        if ref is None:
            ref = reference(m, np.arange(out.shape[0]) / FS)
        w_h = m.step * m.natural_frequencies[-1]
        rows.append((k, m.step, w_h, relative_l2(out, ref)))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=50.0, help="mesh periods")
    ap.add_argument("--refine", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--speeds", type=float, nargs="+", default=[600.0, 3000.0])
    args = ap.parse_args(argv)
    pair = GearPair.paper()
    print(
        "| speed [rpm] | h [us] | omega_max h | relative L2 vs DOP853 | observed order |"
    )
    print("|---|---|---|---|---|")
    for rpm in args.speeds:
        t0 = time.perf_counter()
        rows = study(pair, rpm, args.periods, sorted(args.refine))
        for i, (_, h, w_h, err) in enumerate(rows):
            order = "" if i == 0 else f"{math.log2(rows[i - 1][3] / err):.2f}"
            print(f"| {rpm:.0f} | {h * 1e6:.3f} | {w_h:.4f} | {err:.3e} | {order} |")
        print(f"<!-- {rpm:.0f} rpm: {time.perf_counter() - t0:.0f} s -->", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
