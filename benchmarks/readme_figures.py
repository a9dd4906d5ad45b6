"""Regenerate the figures the README shows, into docs/figures/ (one command).

    python benchmarks/readme_figures.py [--out docs/figures] [--detectability DIR]
        [--bench RESULTS] [--steps N]

1. ``stiffness.png``: healthy vs spalled mesh stiffness of GearPair.paper() with
   Spall.paper() (the paper's Fig. 6), ``gearspall stiffness``'s plot.
2. ``bifurcation_omega.png``: Poincaré bifurcation diagram over Ω in [0.5, 1.3],
   healthy, b = 20 (Fig. 10), ``gearspall bifurcation``'s plot; ``--steps`` points
   (default 41; about a CPU-minute), 1024 recorded mesh periods.
3. ``report_simulated_spall.png`` (and ``report_spectraquest_b0_a1.png`` when the
   full SpectraQuest files are beside the repository): the analysis report of
   ``gearspall analyze``, by benchmarks/report_figures.py.
4. ``detectability_benchmark.png``: the heat map of ``gearspall detectability``
   run on the benchmark dataset (docs/detectability.md: 11 min on 2 cores). Too
   long for this command: pass ``--detectability DIR``, the output directory of
   that run, and its ``detectability.png`` is copied; without it the figure is
   left as it is.
5. ``bench_*.png``: the plots of ``gearspall bench`` (balanced accuracy vs SNR,
   detection by size level, predicted vs true volume; docs/benchmark.md). The
   benchmark itself is too long for this command: pass ``--bench RESULTS``, the
   ``--out`` directory of that run, and its plots are copied with a ``bench_``
   prefix; its ``results.md`` holds the tables the README and
   docs/benchmark.md quote.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from report_figures import DATA, simulated, spectraquest  # noqa: E402


def stiffness(out: Path) -> None:
    """Fig. 6 by the stiffness command's plot."""
    from synth import GearPair, Spall, mesh_stiffness
    from synth.commands.stiffness import plot

    pair = GearPair.paper()
    plot(
        out / "stiffness.png", mesh_stiffness(pair), mesh_stiffness(pair, Spall.paper())
    )
    print(f"wrote {out / 'stiffness.png'}")


def bifurcation(out: Path, steps: int) -> None:
    """Fig. 10 by the bifurcation command's plot."""
    from synth import GearPair
    from synth.nonlinear import plot_bifurcation, sweep

    result = sweep(
        GearPair.paper(), None, param="omega", values=np.linspace(0.5, 1.3, steps),
        backlash=20.0, progress=False,
    )  # fmt: skip
    plot_bifurcation(result, out / "bifurcation_omega.png")
    print(f"wrote {out / 'bifurcation_omega.png'}")


BENCH_PLOTS = (
    "balanced_accuracy_vs_snr.png",
    "detection_by_level.png",
    "volume_predicted_vs_true.png",
)
"""The plots of ``gearspall bench`` copied by ``--bench``."""


def main(argv: list[str] | None = None) -> int:
    """Write the figures; return the exit status."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    p.add_argument("--steps", type=int, default=41, help="Ω points of the diagram")
    p.add_argument(
        "--detectability", type=Path, help="output directory of gearspall detectability"
    )
    p.add_argument("--bench", type=Path, help="output directory of gearspall bench")
    a = p.parse_args(argv)
    if a.bench is not None and not (a.bench / "results.json").is_file():
        p.error(
            f"{a.bench}/results.json not found: give the --out directory of a finished gearspall bench"
        )
    a.out.mkdir(parents=True, exist_ok=True)
    stiffness(a.out)
    bifurcation(a.out, a.steps)
    simulated(a.out)
    if DATA.is_dir():
        spectraquest(DATA, a.out)
    if a.detectability is not None:
        src = a.detectability / "detectability.png"
        if not src.is_file():
            p.error(
                f"{src} not found: give the --out directory of gearspall detectability"
            )
        shutil.copyfile(src, a.out / "detectability_benchmark.png")
        print(f"copied {src} to {a.out / 'detectability_benchmark.png'}")
    if a.bench is not None:
        for name in BENCH_PLOTS:
            if (a.bench / name).is_file():
                shutil.copyfile(a.bench / name, a.out / f"bench_{name}")
                print(f"copied {a.bench / name} to {a.out / f'bench_{name}'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
