"""The CNN's cost: training to early stop, and inference per window on one core.

    python benchmarks/bench_cnn.py [--data DIR] [--epochs 40] [--input angle|raw]
        [--repeat 200] [--out OUTDIR]

* **Size.** Parameters and multiply-accumulates per window of
  :class:`diagnose.models.cnn.SpallNet` on the dataset's channels (MFLOP =
  2 x MMAC), beside WDCNN's published 54.5 k parameters and 1.4 MFLOP.
* **Inference.** Median wall time per window of a batch-1 forward pass on one
  thread (``torch.set_num_threads(1)``), over ``--repeat`` windows after a
  warm-up; the reference figure is WDCNN's published 0.7 ms per window (a
  different machine, so a scale, not a ratio measured here). Also the mean
  CPU time of this process per window (``time.process_time``: on a loaded
  machine the wall time counts the other processes' turns too) and the
  per-window time at batch 64.
* **Training** (with ``--data``): ``gearspall train --model cnn`` on the
  dataset (default split, early stopping on the validation runs) on two
  threads; wall time, epochs run and the time per epoch. The issue's goal is
  <= 10 minutes on the default benchmark size (384 independent runs plus the
  monitored machines) on 2 cores.

Prints a Markdown table and writes it with the exact command to
OUTDIR/bench_cnn.md and .json when ``--out`` is given.
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import sys
import tempfile
import time
from pathlib import Path

WDCNN = {"parameters": 54_500, "mflop": 1.4, "ms_per_window": 0.7}


def _inference(n_channels: int, length: int, n_classes: int, repeat: int) -> dict:
    import torch

    from diagnose.models.cnn import SpallNet, count_macs, count_parameters

    torch.set_num_threads(1)
    net = SpallNet(n_channels, length, n_classes)
    net.reset_parameters(torch.Generator().manual_seed(0))
    net.eval()
    g = torch.Generator().manual_seed(1)
    one = torch.randn(1, n_channels, length, generator=g)
    batch = torch.randn(64, n_channels, length, generator=g)
    times, cpu = [], []
    with torch.no_grad():
        for _ in range(20):
            net(one)
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            net(one)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        batched = []
        for _ in range(max(3, repeat // 40)):
            t0 = time.perf_counter()
            net(batch)
            batched.append((time.perf_counter() - t0) / 64)
    return {
        "channels": n_channels,
        "length": length,
        "parameters": count_parameters(net),
        "mflop": 2 * count_macs(net) / 1e6,
        "ms_per_window": 1e3 * statistics.median(times),
        "cpu_ms_per_window": 1e3 * sum(cpu) / len(cpu),
        "ms_per_window_batch64": 1e3 * statistics.median(batched),
    }


def _training(data: Path, epochs: int, representation: str) -> dict:
    from diagnose.models import train_model

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        metrics = train_model(
            data,
            model="cnn",
            task="all",
            out=Path(tmp) / "cnn",
            seed=0,
            epochs=epochs,
            representation=representation,
            progress=True,
        )
        wall = time.perf_counter() - t0
        cfg = json.loads((Path(tmp) / "cnn" / "config.json").read_text())
    run = cfg["training"]["epochs_run"]
    det = metrics["test"].get("detect", {})
    return {
        "train_s": wall,
        "epochs_run": run,
        "s_per_epoch": wall / run,
        "test_detect_auroc": det.get("auroc"),
        "test_detect_balanced_accuracy": det.get("balanced_accuracy"),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, help="dataset for the training figure")
    p.add_argument("--epochs", type=int, default=40)
    p.add_argument("--input", choices=("angle", "raw"), default="angle")
    p.add_argument("--repeat", type=int, default=200)
    p.add_argument("--out", type=Path)
    a = p.parse_args(argv)
    n_channels, n_classes = 4, 10
    if a.data is not None:
        from diagnose.models.train import dataset_layout
        from synth.dataset import open_dataset

        lay = dataset_layout(open_dataset(a.data))
        n_channels, n_classes = len(lay["channels"]), len(lay["severity_names"])
    inf = _inference(n_channels, 2048, n_classes, a.repeat)
    rows = [
        ("parameters", f"{inf['parameters']:,}", f"{WDCNN['parameters']:,}"),
        ("MFLOP per window", f"{inf['mflop']:.2f}", f"{WDCNN['mflop']}"),
        ("ms per window, batch 1, 1 thread", f"{inf['ms_per_window']:.3f}", "0.7"),
        (
            "CPU ms per window, batch 1 (this process)",
            f"{inf['cpu_ms_per_window']:.3f}",
            "",
        ),
        (
            "ms per window, batch 64, 1 thread",
            f"{inf['ms_per_window_batch64']:.3f}",
            "",
        ),
    ]
    result: dict = {"inference": inf, "wdcnn_reference": WDCNN}
    if a.data is not None:
        tr = _training(a.data, a.epochs, a.input)
        result["training"] = tr
        rows += [
            ("training to early stop, 2 threads [s]", f"{tr['train_s']:.0f}", ""),
            ("epochs run / s per epoch", f"{tr['epochs_run']} / {tr['s_per_epoch']:.1f}", ""),
            ("test detection AUROC", f"{tr['test_detect_auroc']:.3f}", ""),
        ]  # fmt: skip
    cmd = shlex.join([sys.executable.rsplit("/", 1)[-1], *sys.argv])
    lines = [
        f"`{cmd}`",
        "",
        f"| figure ({n_channels} channels x 2048 samples) | SpallNet | WDCNN (published) |",
        "|---|---|---|",
        *(f"| {a_} | {b} | {c} |" for a_, b, c in rows),
    ]
    print("\n".join(lines))
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "bench_cnn.md").write_text("\n".join(lines) + "\n")
        (a.out / "bench_cnn.json").write_text(
            json.dumps(result | {"command": cmd}, indent=1) + "\n"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
