"""The report figure of an analysis (matplotlib, Agg backend).

:func:`plot_analysis` draws :func:`diagnose.report.analyze_recording`'s result
for its recording, as an engineer would put it in a report: a header line
(file, channel, fs, speed, teeth, verdict per shaft with its band), the
amplitude spectrum over the mesh harmonics, a zoom on the strongest mesh
harmonic with its sideband families marked, the squared envelope spectrum in
the band the verdict used (else the mesh band up, and the title says which)
with the shaft orders marked, the pinion TSA with its residual, and the
indicator table. Axes carry the recording's units. matplotlib is imported
only when a figure is drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.demod_bands import Band, squared_envelope_spectra
from diagnose.io import Recording
from diagnose.report import shaft_tsa
from diagnose.report_text import band_text, fmt, teeth_text
from diagnose.spectral import amplitude_spectrum
from diagnose.tach import tach_pulse_times
from diagnose.tsa_signals import residual_signal

__all__ = ["header_line", "plot_analysis"]


def plot_analysis(
    recording: Recording,
    result: dict[str, Any],
    path: str | Path | None = None,
) -> Any:
    """Report figure of an analysis (Agg backend).

    Parameters
    ----------
    recording : Recording
        The analysed recording (the span in ``result["span_s"]`` is drawn).
    result : dict
        :func:`diagnose.report.analyze_recording`'s result for it.
    path : str or Path, optional
        Write the figure there (format from the suffix, e.g. ``.png``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fs = result["fs_hz"]
    name = result["channel"]
    unit = recording.units[recording.channels.index(name)] or "unit not stated"
    span = result.get("span_s") or [0.0, recording.n_samples / fs]
    i0, i1 = round(span[0] * fs), round(span[1] * fs)
    x = recording.channel(name)[i0:i1]
    x = x - x.mean()
    fig = plt.figure(figsize=(11, 15), constrained_layout=True)
    grid = fig.add_gridspec(4, 2, height_ratios=[1, 1, 1, 1.2])
    _spectrum_panel(fig.add_subplot(grid[0, :]), x, fs, result, unit)
    _zoom_panel(fig.add_subplot(grid[1, 0]), x, fs, result, unit)
    _envelope_panel(fig.add_subplot(grid[1, 1]), x, fs, result, unit)
    tach = None if recording.tach is None else recording.tach[i0:i1]
    _tsa_panel(fig.add_subplot(grid[2, :]), tach, x, fs, result, unit)
    _indicator_panel(fig.add_subplot(grid[3, :]), result)
    fig.suptitle(header_line(result), fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def header_line(result: dict[str, Any]) -> str:
    """File, channel, fs, speed, teeth and the verdict per shaft (with its band)."""
    src = Path(result["source"] or "<recording>").name
    span = result.get("span_s") or [0.0, result["duration_s"]]
    head = (
        f"{src}  channel {result['channel']}  fs {fmt(result['fs_hz'], 6)} Hz  "
        f"{fmt(span[0], 4)}-{fmt(span[1], 4)} s  pinion "
        f"{fmt(result['rpm_refined'], 6)} rpm  teeth {teeth_text(result['teeth'])}"
    )
    v = result["verdict"]
    if v.get("method") == "band scan":
        parts = [
            f"{shaft}: {'FAULT' if s['fault'] else 'no fault'} "
            f"({band_text(s['band_hz'])}, u {s['u']:.2f} vs {s['threshold_u']:.2f})"
            for shaft, s in v["shafts"].items()
        ]
        verdict = "; ".join(parts) + f"; baseline {v['baseline_segments']} segments"
    elif v["spall_detected"] is None:
        verdict = "verdict: none (no baseline or threshold)"
    else:
        verdict = (
            f"physics score {'above' if v['spall_detected'] else 'below'} the given "
            f"threshold (higher shaft: {v['suspect_shaft']})"
        )
    return head + "\n" + verdict


def _spectrum_panel(
    ax: Any, x: NDArray[np.float64], fs: float, result: dict[str, Any], unit: str
) -> None:
    """Draw the spectrum over the mesh harmonics, harmonics marked (legend)."""
    fm = result["mesh_frequency_hz"]
    freq, amp = amplitude_spectrum(x, fs)
    top = min(fs / 2, (len(result["harmonics"]) + 0.5) * fm)
    keep = freq <= top
    ax.semilogy(freq[keep], amp[keep], lw=0.6, color="0.3", label="spectrum")
    first = True
    for row in result["harmonics"]:
        if row["frequency_hz"] is not None:
            ax.axvline(
                row["frequency_hz"], color="C3", lw=1.0, alpha=0.8,
                label="mesh harmonics" if first else None,
            )  # fmt: skip
            first = False
    ax.legend(loc="upper right", fontsize=8)
    ax.set(
        xlabel="frequency [Hz]",
        ylabel=f"amplitude [{unit}]",
        title=f"amplitude spectrum (Hann); mesh {fmt(fm, 6)} Hz",
    )


def _zoom_panel(
    ax: Any, x: NDArray[np.float64], fs: float, result: dict[str, Any], unit: str
) -> None:
    """Zoom on the strongest mesh harmonic with its sideband families."""
    rows = [r for r in result["harmonics"] if r["amplitude"] is not None]
    if not rows:
        ax.set_title("no mesh harmonic below Nyquist")
        return
    best = max(rows, key=lambda r: r["amplitude"])
    f0, k = best["frequency_hz"], best["harmonic"]
    width = 6.5 * result["shaft_frequency_hz"]
    freq, amp = amplitude_spectrum(x, fs)
    keep = np.abs(freq - f0) <= width
    ax.semilogy(freq[keep], amp[keep], lw=0.8, color="0.3", label="spectrum")
    ax.axvline(f0, color="C3", lw=1.2, label=f"mesh harmonic {k}")
    shafts = [("pinion", result["shaft_frequency_hz"], "C0", "--")]
    if result["gear_shaft_frequency_hz"] is not None:
        shafts.append(("gear", result["gear_shaft_frequency_hz"], "C2", ":"))
    for shaft, f_shaft, color, style in shafts:
        for n in range(1, 7):
            for sign in (-1, 1):
                ax.axvline(
                    f0 + sign * n * f_shaft, color=color, lw=0.8, ls=style,
                    label=f"{shaft} sidebands ±1..6" if (n, sign) == (1, 1) else None,
                )  # fmt: skip
    ax.legend(loc="upper right", fontsize=7)
    ax.set(
        xlabel="frequency [Hz]",
        ylabel=f"amplitude [{unit}]",
        title=f"zoom: mesh harmonic {k} ({fmt(f0, 6)} Hz), sidebands",
    )


def _envelope_panel(
    ax: Any, x: NDArray[np.float64], fs: float, result: dict[str, Any], unit: str
) -> None:
    """Squared envelope spectrum in the verdict's band, shaft orders marked."""
    fm, fp = result["mesh_frequency_hz"], result["shaft_frequency_hz"]
    fg = result["gear_shaft_frequency_hz"]
    v = result["verdict"]
    if v.get("method") == "band scan":
        shaft = v["suspect_shaft"] or "pinion"
        lo, hi = v["shafts"][shaft]["band_hz"]
        why = f"{shaft} verdict's band"
    else:
        lo, hi = 0.5 * fm, fs / 2
        why = "mesh band up, no baseline"
    f_max = 12 * max(fp, fg or 0.0)
    ef, ea = squared_envelope_spectra(x[np.newaxis], fs, [Band(lo, hi)], f_max_hz=f_max)
    keep = ef > 0
    ax.plot(ef[keep], ea[0, 0, keep], lw=0.7, color="0.3", label="squared envelope")
    for j in range(1, 11):
        ax.axvline(j * fp, color="C0", lw=0.8, ls="--", alpha=0.7,
                   label="pinion orders" if j == 1 else None)  # fmt: skip
        if fg is not None:
            ax.axvline(j * fg, color="C2", lw=0.6, ls=":", alpha=0.7,
                       label="gear orders" if j == 1 else None)  # fmt: skip
    ax.legend(loc="upper right", fontsize=7)
    ax.set(
        xlabel="envelope frequency [Hz]",
        ylabel=f"amplitude [({unit})²]",
        title=f"sq. envelope, {band_text([lo, hi])} ({why})",
    )


def _tsa_panel(
    ax: Any,
    tach: NDArray[np.float64] | None,
    x: NDArray[np.float64],
    fs: float,
    result: dict[str, Any],
    unit: str,
) -> None:
    """Draw the pinion TSA and its residual over one revolution."""
    pulse = None
    if result["rpm_source"].startswith("tach pulses") and tach is not None:
        pulse = tach_pulse_times(tach, fs)
    res = shaft_tsa(x, fs, pulse, result["rpm_refined"], 1.0)
    if res is not None:
        angle = np.degrees(res.angle)
        resid = residual_signal(res.signal, n_teeth=result["teeth"]["pinion"])
        ax.plot(angle, res.signal, lw=0.8, label=f"TSA ({res.n_revolutions} rev)")
        ax.plot(angle, resid, lw=0.8, label="residual")
        ax.legend(loc="upper right", fontsize=8)
    ax.set(
        xlabel="pinion angle [deg]",
        ylabel=f"amplitude [{unit}]",
        title="pinion time-synchronous average and residual",
    )


def _indicator_panel(ax: Any, result: dict[str, Any]) -> None:
    """Tabulate the indicators and physics scores."""
    ax.axis("off")
    ind = result["indicators"]
    pinion = ind.get("pinion") or {}
    gear = ind.get("gear") or {}
    names = list(dict.fromkeys([*ind["signal"], *pinion]))
    cells = [
        [key, fmt(ind["signal"].get(key)), fmt(pinion.get(key)), fmt(gear.get(key))]
        for key in names
    ]
    physics = result["physics"]
    if physics is not None:
        band = band_text(physics["pinion"].get("envelope_band_hz"))
        cells.append(
            [
                f"physics score [dB] (envelope {band})",
                "",
                fmt(physics["pinion"]["score_db"], 4),
                fmt(physics["gear"]["score_db"], 4),
            ]
        )
    table = ax.table(
        cellText=cells,
        colLabels=["indicator", "signal", "pinion TSA", "gear TSA"],
        loc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ax.set_title("condition indicators")
