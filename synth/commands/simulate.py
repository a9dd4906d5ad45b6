"""``gearspall simulate``: one run of the 6-DOF gear model to a recording CSV."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from synth.cli import UserError
from synth.dynamics import (
    Backlash,
    Friction,
    Load,
    ManufacturingErrors,
    MeshModel,
    Response,
    SpeedProfile,
    TransmissionError,
    simulate,
)
from synth.params import SPALL_CONTACT_MODELS, GearPair, parse_spall

__all__ = ["HELP", "MAX_FS", "add_arguments", "plot_response", "run"]

MAX_FS = 1e6
"""Highest output sample rate of ``gearspall simulate`` [Hz] (the integrator step
is at most 1/fs; above 1 MHz a run is a memory/time accident, not a recording)."""

HELP = "simulate the 6-DOF spalled gear pair and write a recording CSV"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall simulate``."""
    parser.add_argument("--rpm", type=float, required=True, help="pinion speed [rpm]")
    parser.add_argument(
        "--spall",
        default="none",
        help="none, paper (Table 1) or W,L,H,ANGLE_DEG,X_START: width, length, depth "
        "[mm], angle [deg], chord start x [mm] (default: none)",
    )
    parser.add_argument(
        "--duration", type=float, default=2.0, help="recorded duration [s]"
    )
    parser.add_argument("--fs", type=float, default=10_000.0, help="sample rate [Hz]")
    parser.add_argument(
        "--out", type=Path, required=True, help="output CSV (.csv or .csv.gz)"
    )
    parser.add_argument("--plot", type=Path, help="optional PNG: waveform and spectrum")
    parser.add_argument(
        "--power",
        type=float,
        default=20.0,
        help="input power [kW] (default 20, Table 2)",
    )
    parser.add_argument(
        "--torque", type=float, help="input torque [N m] (overrides --power)"
    )
    parser.add_argument(
        "--backlash",
        type=float,
        default=20.0,
        help="half backlash b0 [um] (default 20)",
    )
    parser.add_argument(
        "--te", type=float, default=10.0, help="mesh transmission-error amplitude [um]"
    )
    parser.add_argument(
        "--no-friction", action="store_true", help="switch friction off"
    )
    parser.add_argument(
        "--spall-contact",
        choices=SPALL_CONTACT_MODELS,
        default="paper",
        help="how the spall's lost contact enters the mesh stiffness: paper (the "
        "Hertzian term only, Eqs. 11, 23; default) or slices (the spalled pair's "
        "stiffness times the loaded fraction of the face; docs/physics.md 3.5)",
    )
    parser.add_argument(
        "--errors",
        action="store_true",
        help="draw realistic eccentricity and pitch errors (see --eccentricity, "
        "--pitch-error, --seed)",
    )
    parser.add_argument(
        "--eccentricity", type=float, default=10.0, help="eccentricity scale [um]"
    )
    parser.add_argument(
        "--pitch-error", type=float, default=5.0, help="RMS single pitch error [um]"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed for --errors")
    parser.add_argument(
        "--end-rpm", type=float, help="ramp linearly to this pinion speed [rpm]"
    )
    parser.add_argument(
        "--max-frequency",
        type=float,
        help="highest frequency of interest [Hz]; fs must be at least twice it",
    )


def plot_response(path: Path, r: Response) -> None:
    """Horizontal pinion acceleration (ay_p), its spectrum, and the mesh force."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 9))
    axes[0].plot(r.time, r.ay_p, lw=0.6)
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("ay_p [m/s^2] (horizontal)")
    x = r.ay_p - r.ay_p.mean()
    win = np.hanning(x.size)
    amp = 2 * np.abs(np.fft.rfft(x * win)) / win.sum()
    freq = np.fft.rfftfreq(x.size, 1 / r.fs)
    axes[1].semilogy(freq, amp + 1e-30, lw=0.6)
    f_mesh = r.pair.mesh_frequency(r.speed_rpm)
    axes[1].set_xlim(0, min(r.fs / 2, 6 * f_mesh))
    for n in range(1, 7):
        axes[1].axvline(n * f_mesh, color="r", lw=0.4, alpha=0.5)
    axes[1].set_xlabel(f"frequency [Hz] (red: mesh harmonics, f_m = {f_mesh:.4g} Hz)")
    axes[1].set_ylabel("amplitude [m/s^2]")
    axes[2].plot(r.time, r.mesh_force, lw=0.6)
    axes[2].set_xlabel("time [s]")
    axes[2].set_ylabel("mesh force [N]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _check_flags(args: argparse.Namespace) -> None:
    """Refuse non-finite or out-of-range flags, naming the flag."""
    for name in (
        "rpm", "duration", "fs", "power", "backlash", "te", "eccentricity",
        "pitch_error",
    ):  # fmt: skip
        v = getattr(args, name)
        if not math.isfinite(v):
            raise UserError(
                f"--{name.replace('_', '-')} must be a finite number, got {v}"
            )
    for name in ("torque", "end_rpm", "max_frequency"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name.replace('_', '-')} must be a number > 0, got {v}")
    if args.rpm <= 0:
        raise UserError(f"--rpm must be > 0, got {args.rpm:g}")
    if args.duration <= 0:
        raise UserError(f"--duration must be > 0 s, got {args.duration:g}")
    if args.fs <= 0:
        raise UserError(f"--fs must be > 0 Hz, got {args.fs:g}")
    if args.fs > MAX_FS:
        raise UserError(f"--fs must be <= {MAX_FS:g} Hz, got {args.fs:g}")
    if args.seed < 0:
        raise UserError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.power < 0:
        raise UserError(f"--power must be >= 0 kW, got {args.power:g}")


def _check_run(args: argparse.Namespace, pair: GearPair, load: Load) -> None:
    """Refuse a sampling rate below the mesh frequency and a load beyond capacity."""
    top_rpm = max(args.rpm, args.end_rpm or 0.0)
    f_mesh = pair.mesh_frequency(top_rpm)
    if args.fs <= 2 * f_mesh:
        raise UserError(
            f"--fs {args.fs:g} Hz must be above twice the mesh frequency "
            f"({f_mesh:g} Hz at {top_rpm:g} rpm), i.e. > {2 * f_mesh:g} Hz"
        )
    low_rpm = min(args.rpm, args.end_rpm or math.inf)
    why = load.overload(pair, low_rpm * 2 * math.pi / 60)
    if why is None:
        return
    if args.torque is not None:
        source, hint = f"--torque {args.torque:g} N m", "lower --torque"
    else:
        f_cap = pair.max_mesh_force
        min_rpm = args.power * 1e3 / (f_cap * pair.pinion.base_radius) * 60 / math.tau
        source = f"--power {args.power:g} kW at {low_rpm:g} rpm"
        hint = f"raise --rpm to >= {min_rpm:.3g} rpm or give --torque"
    raise UserError(f"{source} is {why}: {hint}")


def run(args: argparse.Namespace) -> int:
    """Run the simulation and write the outputs."""
    _check_flags(args)
    pair = GearPair.paper()
    load = Load(power=args.power * 1e3, torque=args.torque)
    _check_run(args, pair, load)
    spall = parse_spall(args.spall)
    errors = ManufacturingErrors()
    if args.errors:
        errors = ManufacturingErrors.random(
            np.random.default_rng(args.seed),
            pair,
            eccentricity=args.eccentricity * 1e-6,
            pitch_error_rms=args.pitch_error * 1e-6,
        )
    profile = SpeedProfile()
    if args.end_rpm is not None:
        profile = SpeedProfile(kind="ramp", end_rpm=args.end_rpm)
    r = simulate(
        pair,
        spall,
        speed_rpm=args.rpm,
        duration=args.duration,
        fs=args.fs,
        load=load,
        backlash=Backlash(half_gap=args.backlash * 1e-6),
        friction=Friction(enabled=not args.no_friction),
        mesh=MeshModel(spall_contact=args.spall_contact),
        transmission_error=TransmissionError(amplitude=args.te * 1e-6),
        errors=errors,
        profile=profile,
        max_frequency=args.max_frequency,
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    r.to_csv(args.out)
    if args.plot is not None:
        plot_response(args.plot, r)
    print(
        f"wrote {args.out} ({r.n_samples} samples at {r.fs:g} Hz, "
        f"Omega = {r.omega:.4g}, "
        f"step {r.step * 1e6:.3g} us)"
    )
    return 0
