r"""One-call gear analysis of a recording: the report behind ``gearspall analyze``.

:func:`analyze_recording` runs the chain on one channel of a
:class:`~diagnose.io.Recording` and returns a JSON-ready dict with stable keys;
:func:`format_summary` turns it into the human summary, :func:`plot_analysis`
into a four-panel figure (Agg backend).

Speed and shafts
----------------
The pinion (``teeth[0]`` teeth) drives the gear (``teeth[1]``); ``rpm`` and a
tach channel refer to the **pinion**, whose once-per-revolution tach pulse is
the convention of simulated recordings (docs/conventions.md). With a tach the
speed is measured (pulse times, or the mean of an rpm channel) and the TSA is
synchronised to the pulses; with a nominal ``rpm`` (or the recording's
``speed_rpm`` metadata) the speed is refined on the mesh line
(:func:`diagnose.tsa.refine_speed`) and the refined value is reported as
``rpm_refined``, provided the mesh line stands at least 10 dB above its local
median floor; otherwise a :class:`~diagnose.io.RecordingWarning` is issued, the
nominal speed is kept and ``rpm_source`` says so. A tach recognised by the
reader (``recording.tach``) is not used here unless named as ``tach_channel``
(the CLI names it when neither ``--rpm`` nor ``--tach-channel`` is given).

Verdict and its threshold
-------------------------
``verdict["score"]`` is the physics-derived score of
:func:`diagnose.baseline.physics_score` [dB]. The score of a healthy gearbox
depends on the machine, the sensor position and the record length, so no
universal threshold exists. The threshold comes from, in this order:

1. ``baseline``: healthy recordings of the same machine, cut into segments of
   the analysed record's length; a :class:`~diagnose.baseline.PhysicsDetector`
   fitted on them sets ``mean + n_std * std`` per shaft and names the suspect
   shaft (the one most standard deviations above its healthy mean);
2. ``threshold_db``: a threshold the user calibrated elsewhere, applied to both
   shafts' scores (the suspect is the higher-scoring shaft);
3. neither: ``spall_detected`` and ``suspect_shaft`` are ``None`` and the
   score is reported uncalibrated. A verdict from an uncalibrated score would
   be a guess.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.baseline import SHAFTS, PhysicsDetector, gear_frequencies, physics_score
from diagnose.impulses import estimate_fault_frequency
from diagnose.indicators import crest_factor, gear_indicators, kurtosis, rms
from diagnose.io import Recording, RecordingWarning
from diagnose.spectral import (
    amplitude_spectrum,
    envelope_spectrum,
    mesh_harmonics,
    sidebands,
)
from diagnose.tsa import _refine_speed, residual_signal, tach_pulse_times, tsa

__all__ = ["REPORT_KEYS", "analyze_recording", "format_summary", "plot_analysis"]

#: Top-level keys of :func:`analyze_recording`'s result (stable).
REPORT_KEYS: tuple[str, ...] = (
    "source",
    "channel",
    "fs_hz",
    "fs_source",
    "n_samples",
    "duration_s",
    "teeth",
    "rpm_nominal",
    "rpm_refined",
    "rpm_source",
    "mesh_frequency_hz",
    "shaft_frequency_hz",
    "gear_shaft_frequency_hz",
    "fault_frequency_hz",
    "fault_frequency",
    "harmonics",
    "sidebands",
    "indicators",
    "physics",
    "tsa",
    "verdict",
)

# Mesh harmonics tabulated and sideband orders per side in the tables.
_N_HARMONICS = 5
_N_SIDEBANDS = 3
# Relative search window for refining a nominal rpm on the mesh line.
_RPM_SEARCH = 0.05
# Least height of the mesh line above its local median floor for the nominal
# rpm to be refined on it [dB] (diagnose.tsa.refine_speed's min_snr_db).
_RPM_LINE_DB = 10.0
# Relative std of an rpm tach channel above which its mean is flagged [-].
_TACH_RPM_SPREAD = 0.01
# Units that mark an accelerometer channel (the default channel to analyse).
_ACCELERATION_UNITS = frozenset({"m/s^2", "m/s2", "m/s²", "g"})
# Minimum samples given to the fault-frequency estimator (see _fault_frequency).
_FAULT_SEGMENT = 2**17


def analyze_recording(
    recording: Recording,
    *,
    teeth: tuple[int, int],
    rpm: float | None = None,
    tach_channel: str | None = None,
    channel: str | None = None,
    baseline: Sequence[Recording] | None = None,
    threshold_db: float | None = None,
    n_std: float = 3.0,
) -> dict[str, Any]:
    """Analyse one channel of a recording of a gear pair.

    Parameters
    ----------
    recording : Recording
        The recording (:func:`diagnose.read_recording`).
    teeth : (int, int)
        Tooth counts ``(z_pinion, z_gear)`` [-].
    rpm : float, optional
        Nominal pinion speed [rev/min], refined on the mesh line. Default:
        the recording's ``speed_rpm`` metadata, unless a tach is used.
    tach_channel : str, optional
        Name of the pinion tach: the recording's tach column, or one of its
        data channels (then read as once-per-revolution pulses).
    channel : str, optional
        Channel to analyse; default the first acceleration channel (unit
        m/s^2 or g), else the first data channel, never the tach.
    baseline : sequence of Recording, optional
        Healthy recordings of the same machine for the threshold (see the
        module docstring); the same channel name is used, or the same
        position if the name is absent.
    threshold_db : float, optional
        Explicit threshold on the physics-derived score [dB].
    n_std : float, default 3.0
        Threshold in healthy standard deviations, with ``baseline`` [-].

    Returns
    -------
    dict
        Keys :data:`REPORT_KEYS`; values are plain Python (floats, lists,
        dicts, ``None`` for undefined numbers), so ``json.dump`` writes them.
        ``harmonics`` and ``sidebands`` are lists of table rows (dicts) with
        the columns of :func:`diagnose.spectral.mesh_harmonics` and
        :func:`diagnose.spectral.sidebands` (plus ``shaft``); ``indicators``
        maps ``"signal"``, ``"pinion"``, ``"gear"`` to indicator dicts
        (:func:`diagnose.indicators.gear_indicators` on each shaft's TSA);
        ``verdict`` holds ``spall_detected``, ``score`` [dB],
        ``suspect_shaft``, ``threshold`` [dB] and ``threshold_source``.

    Raises
    ------
    ValueError
        Bad teeth, unknown or constant channel, no speed reference, both
        ``rpm`` and a tach, or a record too short for one pinion revolution.
    """
    z_pinion, z_gear = _check_teeth(teeth)
    if rpm is not None and tach_channel is not None:
        raise ValueError("give either rpm or tach_channel, not both")
    fs = float(recording.fs)
    tach, tach_kind = _find_tach(recording, tach_channel)
    name = _pick_channel(recording, channel, exclude=tach_channel)
    x = recording.channel(name)
    if x.size == 0 or np.ptp(x) == 0:
        value = f" ({x[0]:g} throughout)" if x.size else ""
        raise ValueError(
            f"channel {name!r} is constant{value}: no vibration to analyse "
            "(disconnected sensor?)"
        )
    x = x - x.mean()
    n = x.size

    # --- speed ------------------------------------------------------------
    pulse_times: NDArray[np.float64] | None = None
    if tach is not None and tach_kind == "pulse":
        pulse_times = tach_pulse_times(tach, fs)
        rpm_nominal = None
        rpm_used = 60.0 * (pulse_times.size - 1) / (pulse_times[-1] - pulse_times[0])
        rpm_source = f"tach pulses '{tach_channel}'"
    elif tach is not None:
        rpm_nominal = None
        rpm_used = float(np.mean(tach))
        if not rpm_used > 0:
            raise ValueError(f"tach channel '{tach_channel}' has a mean speed <= 0 rpm")
        spread = float(np.std(tach)) / rpm_used
        if spread > _TACH_RPM_SPREAD:
            warnings.warn(
                f"tach channel '{tach_channel}' varies by {100 * spread:.3g} % "
                f"(std / mean > {100 * _TACH_RPM_SPREAD:g} %): the analysis "
                f"assumes a constant {rpm_used:.6g} rpm (its mean)",
                RecordingWarning,
                stacklevel=2,
            )
        rpm_source = f"tach rpm '{tach_channel}' (mean)"
    else:
        if rpm is None:
            meta = recording.metadata.get("speed_rpm")
            if meta is None:
                raise ValueError(
                    "no speed: give a nominal pinion rpm or a tach channel "
                    "(the recording has no speed_rpm metadata)"
                )
            rpm = _positive_float(meta, "speed_rpm metadata")
        rpm_nominal = _positive_float(rpm, "rpm")
        if z_pinion * rpm_nominal / 60.0 * (1 - _RPM_SEARCH) >= fs / 2:
            raise ValueError(
                f"mesh frequency {z_pinion * rpm_nominal / 60:.6g} Hz is above "
                f"Nyquist {fs / 2:.6g} Hz: check --rpm, --teeth and --fs"
            )
        rpm_refined, line_db, need_db = _refine_speed(
            x[np.newaxis],
            fs,
            f_nom=z_pinion * rpm_nominal / 60.0,
            order=z_pinion,
            search=_RPM_SEARCH,
            min_snr_db=_RPM_LINE_DB,
        )
        if line_db >= need_db:
            rpm_used = rpm_refined
            rpm_source = "nominal rpm refined on the mesh line"
        else:
            rpm_used = rpm_nominal
            rpm_source = (
                f"nominal rpm, not refined: no mesh line above the floor "
                f"({line_db:.3g} dB < {need_db:.3g} dB)"
            )
            warnings.warn(
                f"no mesh line within {100 * _RPM_SEARCH:g} % of "
                f"{z_pinion * rpm_nominal / 60.0:.6g} Hz stands {need_db:.3g} dB "
                f"above the floor (largest {line_db:.3g} dB): keeping the nominal "
                f"{rpm_nominal:.6g} rpm",
                RecordingWarning,
                stacklevel=2,
            )
    freqs = gear_frequencies(rpm_used / 60.0, z_pinion=z_pinion, z_gear=z_gear)
    fp, fg, fm = (float(freqs[k]) for k in ("pinion_hz", "gear_hz", "mesh_hz"))
    if (n - 1) / fs * fp < 1.0:
        raise ValueError(
            f"the record ({n / fs:.4g} s) holds less than one pinion revolution "
            f"({1 / fp:.4g} s)"
        )

    # --- spectrum tables --------------------------------------------------
    freq, amp = amplitude_spectrum(x, fs)
    harmonics = mesh_harmonics(
        freq, amp, mesh_hz=fm, n_harmonics=_N_HARMONICS, shaft_hz=fp
    )
    sb_tables = []
    for shaft, f_shaft, z in (("pinion", fp, z_pinion), ("gear", fg, z_gear)):
        n_sb = min(_N_SIDEBANDS, max((z - 1) // 2, 1))
        if n_sb * f_shaft < fm and fm + n_sb * f_shaft < freq[-1]:
            table = sidebands(
                freq, amp, mesh_hz=fm, shaft_hz=f_shaft, n_harmonics=3, n_sidebands=n_sb
            )
            table.insert(0, "shaft", shaft)
            sb_tables.append(table)

    # --- fault frequency ----------------------------------------------------
    fault = _fault_frequency(x, fs, fp, fg)

    # --- TSA and indicators -----------------------------------------------
    indicators: dict[str, dict[str, Any]] = {
        "signal": {
            "rms": float(rms(x)),
            "kurtosis": float(kurtosis(x)),
            "crest_factor": float(crest_factor(x)),
        }
    }
    tsa_info: dict[str, Any] = {}
    for shaft, ratio, z in (
        ("pinion", 1.0, z_pinion),
        ("gear", z_pinion / z_gear, z_gear),
    ):
        res = _shaft_tsa(x, fs, pulse_times, rpm_used, ratio)
        if res is None:
            indicators[shaft] = {}
            tsa_info[shaft] = None
            continue
        indicators[shaft] = gear_indicators(res.signal, n_teeth=z)
        tsa_info[shaft] = {
            "n_revolutions": res.n_revolutions,
            "samples_per_rev": res.samples_per_rev,
            "rpm": res.rpm,
        }

    # --- physics-derived score and verdict --------------------------------
    ps = physics_score(x, fs, pinion_hz=fp, z_pinion=z_pinion, z_gear=z_gear)
    physics = ps.as_dict()
    verdict = _verdict(
        x,
        ps.score_db,
        name,
        recording,
        baseline,
        threshold_db,
        n_std,
        fs=fs,
        z_pinion=z_pinion,
        z_gear=z_gear,
        rpm=rpm_used,
        channel_index=recording.channels.index(name),
    )

    result = {
        "source": recording.source,
        "channel": name,
        "fs_hz": fs,
        "fs_source": getattr(recording, "fs_source", "caller"),
        "n_samples": int(n),
        "duration_s": n / fs,
        "teeth": {"pinion": z_pinion, "gear": z_gear},
        "rpm_nominal": rpm_nominal,
        "rpm_refined": float(rpm_used),
        "rpm_source": rpm_source,
        "mesh_frequency_hz": fm,
        "shaft_frequency_hz": fp,
        "gear_shaft_frequency_hz": fg,
        "fault_frequency_hz": fault.get("frequency_hz"),
        "fault_frequency": fault,
        "harmonics": harmonics.to_dict(orient="records"),
        "sidebands": [row for t in sb_tables for row in t.to_dict(orient="records")],
        "indicators": indicators,
        "physics": physics,
        "tsa": tsa_info,
        "verdict": verdict,
    }
    return _jsonable(result)  # type: ignore[no-any-return]


def format_summary(result: dict[str, Any]) -> str:
    """Human-readable summary of :func:`analyze_recording`'s result."""
    lines = []
    teeth = result["teeth"]
    lines.append(
        f"{result['source'] or '<recording>'}  channel {result['channel']}  "
        f"fs {_fmt(result['fs_hz'], 8)} Hz ({result['fs_source']})  "
        f"{_fmt(result['duration_s'])} s"
    )
    nominal = result["rpm_nominal"]
    lines.append(
        f"teeth {teeth['pinion']}/{teeth['gear']}  pinion speed "
        f"{_fmt(result['rpm_refined'], 6)} rpm"
        + (
            f" (nominal {_fmt(nominal)}; {result['rpm_source']})"
            if nominal
            else f" ({result['rpm_source']})"
        )
    )
    lines.append(
        f"mesh frequency {_fmt(result['mesh_frequency_hz'], 6)} Hz; shaft frequency "
        f"pinion {_fmt(result['shaft_frequency_hz'], 6)} Hz, gear "
        f"{_fmt(result['gear_shaft_frequency_hz'], 6)} Hz"
    )
    lines.append("mesh harmonics:  k  frequency [Hz]  amplitude  dB above floor")
    for row in result["harmonics"]:
        lines.append(
            f"                {row['harmonic']:2d}  {_fmt(row['frequency_hz'], 7):>13}"
            f"  {_fmt(row['amplitude']):>9}  {_fmt(row['db_above_floor'], 3):>6}"
        )
    lines.append(
        "sidebands (k=1):  shaft   n  frequency [Hz]  dB re mesh  dB above floor"
    )
    for row in result["sidebands"]:
        if row["harmonic"] == 1:
            lines.append(
                f"                 {row['shaft']:6s} {row['order_n']:+3d}  "
                f"{_fmt(row['frequency_hz'], 7):>13}  {_fmt(row['db_re_mesh'], 3):>10}"
                f"  {_fmt(row['db_above_floor'], 3):>6}"
            )
    fault = result["fault_frequency"]
    if result["fault_frequency_hz"] is None:
        note = fault.get("note", "")
        if note.startswith("no significant periodicity"):
            lines.append(f"fault frequency: {note}")
        else:
            lines.append(f"fault frequency: not estimated ({note})")
    else:
        lines.append(
            f"fault frequency {_fmt(result['fault_frequency_hz'], 5)} Hz "
            f"(agreement {_fmt(fault['agreement'], 2)}, nearest shaft "
            f"{fault['nearest_shaft']} at {_fmt(fault['nearest_shaft_ratio'], 4)}x)"
        )
    ind = result["indicators"]
    lines.append(
        "signal: " + ", ".join(f"{k} {_fmt(v)}" for k, v in ind["signal"].items())
    )
    for shaft in SHAFTS:
        values = ind.get(shaft) or {}
        text = ", ".join(f"{k} {_fmt(v)}" for k, v in values.items()) or "no TSA"
        lines.append(f"{shaft} TSA: {text}")
    for shaft in SHAFTS:
        p = result["physics"][shaft]
        lines.append(
            f"physics {shaft}: sideband fraction {_fmt(p['sideband_fraction'])}, "
            f"envelope fraction {_fmt(p['envelope_fraction'])}, "
            f"score {_fmt(p['score_db'], 4)} dB"
        )
    v = result["verdict"]
    if v["spall_detected"] is None:
        lines.append(
            f"verdict: score {_fmt(v['score'], 4)} dB, no threshold "
            f"({v['threshold_source']})"
        )
    else:
        word = (
            "SPALL/LOCALIZED FAULT DETECTED"
            if v["spall_detected"]
            else "no fault detected"
        )
        lines.append(
            f"verdict: {word}; score {_fmt(v['score'], 4)} dB vs threshold "
            f"{_fmt(v['threshold'], 4)} dB ({v['threshold_source']}); suspect shaft "
            f"{v['suspect_shaft']}"
        )
    return "\n".join(lines)


def plot_analysis(
    recording: Recording,
    result: dict[str, Any],
    path: str | Path | None = None,
) -> Any:
    """Four-panel figure of an analysis (Agg backend).

    Panels: the amplitude spectrum around the mesh harmonics with harmonics
    and pinion/gear sidebands marked; the envelope spectrum (band
    :math:`f_m/2 .. f_s/2`) with the shaft-frequency harmonics marked; the
    pinion TSA and its residual over one revolution; the indicator values.

    Parameters
    ----------
    recording : Recording
        The analysed recording.
    result : dict
        :func:`analyze_recording`'s result for it.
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
    x = recording.channel(result["channel"])
    x = x - x.mean()
    fm, fp, fg = (
        result["mesh_frequency_hz"],
        result["shaft_frequency_hz"],
        result["gear_shaft_frequency_hz"],
    )
    fig, axes = plt.subplots(
        4, 1, figsize=(11, 15), constrained_layout=True,
        gridspec_kw={"height_ratios": [1, 1, 1, 1.4]},
    )

    ax = axes[0]
    freq, amp = amplitude_spectrum(x, fs)
    top = min(fs / 2, (len(result["harmonics"]) + 0.5) * fm)
    keep = freq <= top
    ax.semilogy(freq[keep], amp[keep], lw=0.6, color="0.3")
    for row in result["harmonics"]:
        if row["frequency_hz"] is not None:
            ax.axvline(row["frequency_hz"], color="C3", lw=1.0, alpha=0.8)
    for row in result["sidebands"]:
        if row["frequency_hz"] is not None:
            color = "C0" if row["shaft"] == "pinion" else "C2"
            ax.axvline(row["frequency_hz"], color=color, lw=0.6, ls="--", alpha=0.7)
    ax.set(
        xlabel="frequency [Hz]",
        ylabel="amplitude",
        title="spectrum: mesh harmonics (red), pinion (blue) and gear (green) "
        "sidebands",
    )

    ax = axes[1]
    ef, ea = envelope_spectrum(x, fs, band=(0.5 * fm, 0.999 * fs / 2))
    keep = (ef > 0) & (ef <= 12 * max(fp, fg))
    ax.plot(ef[keep], ea[keep], lw=0.7, color="0.3")
    for k in range(1, 11):
        ax.axvline(k * fp, color="C0", lw=0.8, ls="--", alpha=0.7)
        ax.axvline(k * fg, color="C2", lw=0.6, ls=":", alpha=0.7)
    ax.set(
        xlabel="frequency [Hz]",
        ylabel="envelope amplitude",
        title="envelope spectrum (mesh band up): pinion (blue) and gear (green) "
        "shaft harmonics",
    )

    ax = axes[2]
    pulse = None
    if result["rpm_source"].startswith("tach pulses") and recording.tach is not None:
        pulse = tach_pulse_times(recording.tach, fs)
    res = _shaft_tsa(x, fs, pulse, result["rpm_refined"], 1.0)
    if res is not None:
        angle = np.degrees(res.angle)
        resid = residual_signal(res.signal, n_teeth=result["teeth"]["pinion"])
        ax.plot(angle, res.signal, lw=0.8, label=f"TSA ({res.n_revolutions} rev)")
        ax.plot(angle, resid, lw=0.8, label="residual")
        ax.legend(loc="upper right")
    ax.set(
        xlabel="pinion angle [deg]",
        ylabel="amplitude",
        title="pinion time-synchronous average and residual",
    )

    ax = axes[3]
    ax.axis("off")
    ind = result["indicators"]
    names = list(ind["signal"]) + [
        k for k in (ind.get("pinion") or {}) if k not in ind["signal"]
    ]
    names = list(dict.fromkeys(names + list(ind.get("pinion") or {})))
    cells = []
    for key in names:
        cells.append(
            [
                key,
                _fmt(ind["signal"].get(key)),
                _fmt((ind.get("pinion") or {}).get(key)),
                _fmt((ind.get("gear") or {}).get(key)),
            ]
        )
    v = result["verdict"]
    cells.append(
        [
            "physics score [dB]",
            "",
            _fmt(result["physics"]["pinion"]["score_db"], 4),
            _fmt(result["physics"]["gear"]["score_db"], 4),
        ]
    )
    table = ax.table(
        cellText=cells,
        colLabels=["indicator", "signal", "pinion TSA", "gear TSA"],
        loc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    verdict = (
        "no threshold"
        if v["spall_detected"] is None
        else ("FAULT" if v["spall_detected"] else "healthy")
    )
    ax.set_title(f"indicators; verdict: {verdict} (suspect {v['suspect_shaft']})")
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


# --------------------------------------------------------------------------
# helpers


def _check_teeth(teeth: Sequence[int]) -> tuple[int, int]:
    try:
        z_pinion, z_gear = teeth
    except (TypeError, ValueError):
        raise ValueError(f"teeth must be (z_pinion, z_gear), got {teeth!r}") from None
    for label, z in (("pinion", z_pinion), ("gear", z_gear)):
        if isinstance(z, bool) or not isinstance(z, (int, np.integer)) or z < 3:
            raise ValueError(f"{label} tooth count must be an integer >= 3, got {z!r}")
    return int(z_pinion), int(z_gear)


def _positive_float(value: Any, what: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number > 0, got {value!r}") from None
    if not (math.isfinite(out) and out > 0):
        raise ValueError(f"{what} must be a number > 0, got {value!r}")
    return out


def _find_tach(
    recording: Recording, tach_channel: str | None
) -> tuple[NDArray[np.float64] | None, str | None]:
    if tach_channel is None:
        return None, None
    if recording.tach is not None and recording.tach_name == tach_channel:
        return recording.tach, recording.tach_kind
    if tach_channel in recording.channels:
        return recording.channel(tach_channel), "pulse"
    have = [
        *recording.channels,
        *([recording.tach_name] if recording.tach_name else []),
    ]
    raise ValueError(
        f"no tach channel {tach_channel!r}; channels are {', '.join(have)}"
    )


def _pick_channel(
    recording: Recording, channel: str | None, *, exclude: str | None
) -> str:
    if channel is not None:
        if channel not in recording.channels:
            raise ValueError(
                f"no channel {channel!r}; channels are {', '.join(recording.channels)}"
            )
        if channel == exclude:
            raise ValueError(f"channel {channel!r} is the tach channel")
        return channel
    candidates = [
        (name, unit) for name, unit in zip(recording.channels, recording.units,
                                           strict=True) if name != exclude
    ]
    if not candidates:
        raise ValueError("the recording has no data channel besides the tach")
    for name, unit in candidates:
        if unit.replace(" ", "") in _ACCELERATION_UNITS:
            return name
    return candidates[0][0]


def _shaft_tsa(
    x: NDArray[np.float64],
    fs: float,
    pulse_times: NDArray[np.float64] | None,
    pinion_rpm: float,
    ratio: float,
) -> Any:
    """TSA of one shaft, or None if the record holds no complete revolution."""
    f_shaft = pinion_rpm / 60.0 * ratio
    if (x.size - 1) / fs * f_shaft < 1.0:
        return None
    if pulse_times is not None:
        if (pulse_times[-1] - pulse_times[0]) * f_shaft < 1.0:
            return None
        return tsa(x, fs, pulse_times=pulse_times, speed_ratio=ratio)
    return tsa(x, fs, rpm=pinion_rpm, speed_ratio=ratio)


def _fault_frequency(
    x: NDArray[np.float64], fs: float, fp: float, fg: float
) -> dict[str, Any]:
    """Impulse-rate estimate searched around both shaft rates.

    :func:`diagnose.impulses.estimate_fault_frequency` (kurtogram band,
    envelope spectrum, cepstrum, envelope autocorrelation) on the first
    ``_FAULT_SEGMENT`` samples or 100 revolutions of the slower shaft,
    whichever is longer (the whole record if shorter): the estimate's
    precision is then a small fraction of a bin of 100 revolutions, and a
    long record does not cost the kurtogram minutes.
    """
    n_harm = 5
    slow = min(fp, fg)
    n_use = min(x.size, max(_FAULT_SEGMENT, int(np.ceil(100 * fs / slow))))
    seg = x[:n_use]
    duration = n_use / fs
    fmin = max(0.5 * slow, (n_harm + 1) / duration)
    fmax = min(2.5 * max(fp, fg), 0.45 * fs)
    info: dict[str, Any] = {"frequency_hz": None, "samples_used": int(n_use)}
    if not fmin < fmax:
        info["note"] = (
            f"record too short ({duration:.3g} s) to search "
            f"{0.5 * slow:.3g}-{2.5 * max(fp, fg):.3g} Hz"
        )
        return info
    try:
        est = estimate_fault_frequency(
            seg, fs, fmin=fmin, fmax=fmax, expected_hz=fp, n_harmonics=n_harm
        )
    except ValueError as exc:  # e.g. "no periodic impulses found in [fmin, fmax]"
        info["note"] = str(exc)
        return info
    f = est.frequency_hz
    if not math.isfinite(f):
        info.update(
            methods=est.methods,
            agreement=est.agreement,
            band_hz=list(est.band_hz),
            envelope_snr_db=est.envelope_snr_db,
            search_hz=[fmin, fmax],
            note=(
                "no significant periodicity: no envelope-spectrum line stands "
                "above the floor"
            ),
        )
        return info
    ratios = {"pinion": f / fp, "gear": f / fg}
    nearest = min(ratios, key=lambda k: abs(math.log(ratios[k])))
    info.update(
        frequency_hz=f,
        methods=est.methods,
        agreement=est.agreement,
        spread=est.spread,
        band_hz=list(est.band_hz),
        envelope_snr_db=est.envelope_snr_db,
        n_harmonics=est.n_harmonics,
        search_hz=[fmin, fmax],
        nearest_shaft=nearest,
        nearest_shaft_ratio=ratios[nearest],
    )
    return info


def _verdict(
    x: NDArray[np.float64],
    score_db: NDArray[np.float64],
    name: str,
    recording: Recording,
    baseline: Sequence[Recording] | None,
    threshold_db: float | None,
    n_std: float,
    *,
    fs: float,
    z_pinion: int,
    z_gear: int,
    rpm: float,
    channel_index: int,
) -> dict[str, Any]:
    if baseline:
        segments = []
        for rec in baseline:
            if not math.isclose(rec.fs, fs, rel_tol=1e-9):
                raise ValueError(
                    f"baseline {rec.source or '<recording>'} has fs {rec.fs} Hz, "
                    f"the analysed recording {fs} Hz"
                )
            if name in rec.channels:
                y = rec.channel(name)
            elif channel_index < len(rec.channels):
                y = rec.data[channel_index]
            else:
                raise ValueError(
                    f"baseline {rec.source or '<recording>'} has no channel {name!r}"
                )
            n_seg = y.size // x.size
            segments += [y[i * x.size : (i + 1) * x.size] for i in range(n_seg)]
        if len(segments) < 2:
            raise ValueError(
                f"the baseline gives {len(segments)} healthy segment(s) of the "
                f"analysed record's length ({x.size} samples); at least 2 are needed"
            )
        det = PhysicsDetector(
            fs=fs,
            z_pinion=z_pinion,
            z_gear=z_gear,
            rpm=rpm,
            speed_tolerance=0.05,
            n_std=n_std,
        ).fit(np.stack(segments))
        z = (score_db - det.healthy_mean_) / np.maximum(det.healthy_std_, 1e-9)
        j = int(np.argmax(z))
        return {
            "spall_detected": bool(np.any(score_db > det.threshold_)),
            "score": float(score_db[j]),
            "suspect_shaft": SHAFTS[j],
            "threshold": float(det.threshold_[j]),
            "threshold_source": (
                f"healthy baseline: {len(segments)} segments, mean + {n_std:g} std "
                "per shaft"
            ),
            "healthy_mean_db": det.healthy_mean_.tolist(),
            "healthy_std_db": det.healthy_std_.tolist(),
        }
    j = int(np.argmax(score_db))
    if threshold_db is not None:
        thr = float(threshold_db)
        if not math.isfinite(thr):
            raise ValueError(
                f"threshold must be a finite number [dB], got {threshold_db}"
            )
        return {
            "spall_detected": bool(score_db[j] > thr),
            "score": float(score_db[j]),
            "suspect_shaft": SHAFTS[j],
            "threshold": thr,
            "threshold_source": "given threshold",
        }
    return {
        "spall_detected": None,
        "score": float(score_db[j]),
        "suspect_shaft": None,
        "threshold": None,
        "threshold_source": "none given: use --baseline healthy recordings or "
        "--threshold",
    }


def _jsonable(value: Any) -> Any:
    """Plain-Python copy with NaN/inf as None and NumPy scalars as Python ones."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    return f"{value:.{digits}g}"
