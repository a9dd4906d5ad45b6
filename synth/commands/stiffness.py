"""``gearspall stiffness``: mesh stiffness over one pinion revolution to CSV and PNG."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from synth.cli import UserError
from synth.params import GearPair, Spall
from synth.stiffness import MeshStiffness, mesh_stiffness

__all__ = ["HELP", "add_arguments", "parse_spall", "run"]

HELP = "mesh stiffness of the paper's gear pair over one pinion revolution"


def parse_spall(text: str) -> Spall | None:
    """Parse ``none``, ``paper`` or ``W,L,H,ANGLE_DEG,X_START`` (mm, degrees).

    Parameters
    ----------
    text : str
        The ``--spall`` value.

    Returns
    -------
    Spall or None
    """
    t = text.strip().lower()
    if t == "none":
        return None
    if t == "paper":
        return Spall.paper()
    parts = t.split(",")
    if len(parts) != 5:
        raise UserError(
            "--spall must be none, paper or W,L,H,ANGLE_DEG,X_START in mm and "
            "degrees, "
            f"got {text!r}"
        )
    try:
        w, length, h, ang, x0 = (float(p) for p in parts)
    except ValueError:
        raise UserError(
            f"--spall values must be numbers (mm, degrees), got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in (w, length, h, ang, x0)):
        raise UserError(f"--spall values must be finite numbers, got {text!r}")
    if not 0.0 <= ang < 90.0:
        raise UserError(f"--spall ANGLE_DEG must be in [0, 90) degrees, got {ang:g}")
    for name, v in (("W", w), ("L", length), ("H", h)):
        if not 0 < v <= 100.0:
            raise UserError(f"--spall {name} must be in (0, 100] mm, got {v:g}")
    if not 0 < x0 <= 2000.0:
        raise UserError(f"--spall X_START must be a centre-line x in mm, got {x0:g}")
    return Spall(
        width=w * 1e-3,
        length=length * 1e-3,
        depth=h * 1e-3,
        angle=math.radians(ang),
        x_start=x0 * 1e-3,
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall stiffness``."""
    parser.add_argument(
        "--spall",
        default="paper",
        help="none, paper (Table 1: 4,16,2,18,66) or W,L,H,ANGLE_DEG,X_START: width, "
        "length, depth [mm], angle [deg], chord start x along the centre line [mm] "
        "(default: paper)",
    )
    parser.add_argument(
        "--samples-per-mesh",
        type=int,
        default=100,
        help="angle samples per mesh period",
    )
    parser.add_argument("--out", required=True, type=Path, help="output CSV path")
    parser.add_argument(
        "--plot", type=Path, help="optional PNG: healthy vs spalled (Fig. 6)"
    )


def write_csv(path: Path, k: MeshStiffness) -> None:
    """Write ``pinion_angle_rad,stiffness_n_per_m,pairs_in_contact`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    with tmp.open("w", encoding="utf-8") as fh:
        fh.write("pinion_angle_rad,stiffness_n_per_m,pairs_in_contact\n")
        for a, s, n in zip(k.angle, k.stiffness, k.pairs_in_contact, strict=True):
            fh.write(f"{a:.17g},{s:.17g},{int(n)}\n")
    tmp.replace(path)


def plot(path: Path, healthy: MeshStiffness, spalled: MeshStiffness | None) -> None:
    """Healthy and spalled stiffness over a revolution, zoomed on the spalled tooth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    deg = np.degrees(healthy.angle)
    for ax in axes:
        ax.plot(deg, healthy.stiffness / 1e8, lw=1.0, label="healthy")
        if spalled is not None:
            ax.plot(deg, spalled.stiffness / 1e8, lw=1.0, label="spalled")
        ax.set_xlabel("pinion angle [deg] (0: tooth 0 enters mesh)")
        ax.set_ylabel("mesh stiffness [1e8 N/m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Time-varying mesh stiffness over one pinion revolution")
    axes[0].legend(loc="upper right")
    if spalled is not None:
        hit = np.flatnonzero(spalled.stiffness < healthy.stiffness * (1 - 1e-9))
        pitch = 360.0 / healthy.z_pinion
        if hit.size:
            lo, hi = deg[hit[0]] - pitch, deg[hit[-1]] + pitch
            axes[1].set_xlim(lo, hi)
            axes[1].set_title("zoom: passage of the spalled tooth")
    else:
        axes[1].set_xlim(0, 3 * 360.0 / healthy.z_pinion)
        axes[1].set_title("zoom: three mesh periods")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    """Compute, write and optionally plot the mesh stiffness."""
    spall = parse_spall(args.spall)
    pair = GearPair.paper()
    healthy = mesh_stiffness(pair, samples_per_mesh=args.samples_per_mesh)
    result = (
        healthy
        if spall is None
        else mesh_stiffness(pair, spall, samples_per_mesh=args.samples_per_mesh)
    )
    write_csv(args.out, result)
    if args.plot is not None:
        plot(args.plot, healthy, None if spall is None else result)
    drop = float(np.max(1.0 - result.stiffness / healthy.stiffness))
    print(
        f"contact ratio {pair.contact_ratio:.4f}; mean stiffness {result.mean:.4e} N/m "
        f"(healthy {healthy.mean:.4e}); largest local drop {100 * drop:.2f} %; "
        f"wrote {args.out}" + (f" and {args.plot}" if args.plot else "")
    )
    return 0
