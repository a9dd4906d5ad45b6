r"""One-call gear analysis of a recording: the report behind ``gearspall analyze``.

:func:`analyze_recording` runs the chain on one channel of a
:class:`~diagnose.io.Recording` and returns a JSON-ready dict with stable keys
(:data:`REPORT_KEYS`); :func:`analyze_file` does the same from a file, the way
the command does, and writes the JSON and the figure. The dict is turned into
the human summary by :func:`diagnose.report_text.format_summary` and into a
four-panel figure by :func:`diagnose.report_plot.plot_analysis` (both also
importable from here); the verdict is decided by :mod:`diagnose.verdict`.

Speed and shafts
----------------
The pinion (``teeth[0]`` teeth) drives the gear (``teeth[1]``); ``rpm`` and a
tach channel refer to the **pinion**, whose once-per-revolution tach pulse is
the convention of simulated recordings (docs/conventions.md). With a tach the
speed is measured (pulse times, or the mean of an rpm channel) and the TSA is
synchronised to the pulses; with a nominal ``rpm`` (or the recording's
``speed_rpm`` metadata) the speed is refined on the mesh line
(:func:`diagnose.speed.mesh_line_speed`) and the refined value is reported as
``rpm_refined``, provided the mesh line stands at least 10 dB above its local
median floor; otherwise a :class:`~diagnose.io.RecordingWarning` is issued, the
nominal speed is kept and ``rpm_source`` says so. A tach recognised by the
reader (``recording.tach``) is not used here unless named as ``tach_channel``
(:func:`analyze_file` names it when neither ``rpm`` nor ``tach_channel`` is
given).

Length: about 790 lines, above the project's 600-line guide: the module holds
:func:`analyze_recording` and every step it runs (span, channel and tach
choice, speed, line tables, fault frequency, TSA indicators, baseline files),
each a short function,
so that the chain reads top to bottom in one place; the verdict, the text and
the figure are modules of their own.

Verdict and its threshold
-------------------------
With a healthy ``baseline`` (recordings or a saved
:class:`~diagnose.band_baseline.BandBaseline`) the verdict is the band scan of
:mod:`diagnose.recording_verdict`: per shaft, the envelope lines at the
shaft's harmonics in the demodulation band where the record most exceeds its
healthy baseline, against a threshold at a stated false-alarm rate; the
verdict names that band, and how many healthy segments set the threshold.
Without one, the physics-derived score of
:func:`diagnose.fault_score.physics_score` [dB] is compared with an explicit
``threshold_db`` or reported uncalibrated (:mod:`diagnose.verdict`).

Gear count unknown
------------------
``teeth=(z_pinion,)`` or ``(z_pinion, None)``: the mesh, the pinion lines and
the pinion verdict are computed; the gear's lines, TSA, physics score and
verdict are not (reported as None).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from diagnose._validate import tooth_count
from diagnose.band_baseline import BandBaseline
from diagnose.fault_score import physics_score
from diagnose.impulses import estimate_fault_frequency
from diagnose.indicators import crest_factor, gear_indicators, kurtosis, rms
from diagnose.io import Recording, RecordingWarning, read_recording
from diagnose.mesh_fit import check_mesh_fit
from diagnose.recording_verdict import band_verdict, baseline_from_recordings
from diagnose.report_text import format_summary
from diagnose.spectral import amplitude_spectrum, mesh_harmonics, sidebands
from diagnose.speed import mesh_line_speed
from diagnose.tach import tach_pulse_times
from diagnose.tsa import TSAResult, tsa
from diagnose.verdict import verdict

if TYPE_CHECKING:  # resolved at run time by __getattr__ below (matplotlib on use)
    from diagnose.report_plot import plot_analysis

__all__ = [
    "REPORT_KEYS",
    "analyze_file",
    "analyze_recording",
    "format_summary",
    "load_baseline",
    "pick_channel",
    "plot_analysis",
    "shaft_tsa",
]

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
    "span_s",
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
# rpm to be refined on it [dB] (diagnose.speed.refine_speed's min_snr_db).
_RPM_LINE_DB = 10.0
# Relative std of an rpm tach channel above which its mean is flagged [-].
_TACH_RPM_SPREAD = 0.01
# Units that mark an accelerometer channel (the default channel to analyse).
_ACCELERATION_UNITS = frozenset({"m/s^2", "m/s2", "m/s²", "g"})
# Minimum samples given to the fault-frequency estimator (see _fault_frequency).
_FAULT_SEGMENT = 2**17


def __getattr__(name: str) -> Any:
    """Resolve :func:`plot_analysis` from :mod:`diagnose.report_plot` on first use."""
    if name == "plot_analysis":
        return importlib.import_module("diagnose.report_plot").plot_analysis
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def analyze_recording(
    recording: Recording,
    *,
    teeth: Sequence[int | None],
    rpm: float | None = None,
    tach_channel: str | None = None,
    channel: str | None = None,
    baseline: Sequence[Recording] | BandBaseline | None = None,
    threshold_db: float | None = None,
    alpha: float = 0.01,
    segment_s: float | None = None,
    start_s: float = 0.0,
    duration_s: float | None = None,
    statistic: str | None = None,
) -> dict[str, Any]:
    """Analyse one channel of a recording of a gear pair.

    Parameters
    ----------
    recording : Recording
        The recording (:func:`diagnose.read_recording`).
    teeth : (int, int) or (int,)
        Tooth counts ``(z_pinion, z_gear)`` [-]; the pinion's alone (or
        ``z_gear`` None) when the gear's is unknown.
    rpm : float, optional
        Nominal pinion speed [rev/min], refined on the mesh line. Default:
        the recording's ``speed_rpm`` metadata, unless a tach is used.
    tach_channel : str, optional
        Name of the pinion tach: the recording's tach column, or one of its
        data channels (then read as once-per-revolution pulses).
    channel : str, optional
        Channel to analyse; default the first acceleration channel (unit
        m/s^2 or g), else the first data channel, never the tach.
    baseline : sequence of Recording, or BandBaseline, optional
        Healthy recordings of the same machine (the same channel name is
        used, or the same position if the name is absent), or a baseline
        saved by ``gearspall baseline build``: the band-scan verdict
        (:func:`diagnose.recording_verdict.band_verdict`).
    threshold_db : float, optional
        Explicit threshold on the physics-derived score [dB], without
        ``baseline``.
    alpha : float, default 0.01
        False-alarm rate per record and shaft of the band-scan verdict [-].
    segment_s : float, optional
        Segment length of the band scan [s], common to the record and the
        baseline; default :func:`diagnose.band_scores.default_segment_s`
        (a saved baseline fixes its own).
    start_s, duration_s : float, optional
        Analyse ``[start_s, start_s + duration_s)`` of the record only [s]
        (default: all of it).
    statistic : {"line-db", "phase-locked"}, optional
        Segment statistic of the band scan
        (:func:`diagnose.recording_verdict.score_record`): default
        ``"line-db"`` for baseline recordings, a saved baseline's own
        otherwise (a different one given is refused).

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
        ``verdict`` holds ``spall_detected``, ``score``, ``suspect_shaft``,
        ``threshold`` and ``threshold_source`` (and with a baseline the
        band scan's per-shaft ``shafts``, each naming its band).

    Raises
    ------
    ValueError
        Bad teeth, unknown or constant channel, no speed reference, both
        ``rpm`` and a tach, a span outside the record, a record too short
        for one pinion revolution, or a statistic without a baseline or other
        than a saved baseline's.
    """
    z_pinion, z_gear = _check_teeth(teeth)
    if rpm is not None and tach_channel is not None:
        raise ValueError("give either rpm or tach_channel, not both")
    if statistic is not None and not baseline:
        raise ValueError(
            f"statistic {statistic!r} is a band-scan setting: it needs a healthy "
            "baseline"
        )
    recording, span = _excerpt(recording, start_s, duration_s)
    fs = float(recording.fs)
    tach, tach_kind = _find_tach(recording, tach_channel)
    name = pick_channel(recording, channel, exclude=tach_channel)
    x = _vibration(recording, name)
    n = x.size
    speed = _speed(recording, x, z_pinion, rpm, tach, tach_kind, tach_channel)
    pulse_times, rpm_nominal, rpm_used, rpm_source = speed
    fp = rpm_used / 60.0
    fm = z_pinion * fp
    fg = None if z_gear is None else fp * z_pinion / z_gear
    if (n - 1) / fs * fp < 1.0:
        raise ValueError(
            f"the record ({n / fs:.4g} s) holds less than one pinion revolution "
            f"({1 / fp:.4g} s)"
        )
    if rpm_source.startswith("nominal rpm refined"):
        check_mesh_fit(x, fs, mesh_hz=fm, shaft_hz=fp, z_pinion=z_pinion)
    harmonics, sideband_rows = _line_tables(x, fs, fm, (fp, fg), (z_pinion, z_gear))
    fault = _fault_frequency(x, fs, fp, fg)
    indicators, tsa_info = _indicators(x, fs, pulse_times, rpm_used, z_pinion, z_gear)
    physics = None
    if z_gear is not None:
        ps = physics_score(x, fs, pinion_hz=fp, z_pinion=z_pinion, z_gear=z_gear)
        physics = ps.as_dict()
        for shaft in physics:
            physics[shaft]["envelope_band_hz"] = [0.5 * fm, fs / 2]
    if baseline:
        decision = _band_scan(
            recording, x, name, fp, rpm_used, (z_pinion, z_gear), baseline,
            segment_s=segment_s, statistic=statistic, alpha=alpha,
        )  # fmt: skip
    else:
        score = None if physics is None else ps.score_db
        decision = verdict(score, threshold_db=threshold_db)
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
        "span_s": list(span),
        "harmonics": harmonics,
        "sidebands": sideband_rows,
        "indicators": indicators,
        "physics": physics,
        "tsa": tsa_info,
        "verdict": decision,
    }
    return _jsonable(result)  # type: ignore[no-any-return]


def _band_scan(
    recording: Recording,
    x: NDArray[np.float64],
    name: str,
    pinion_hz: float,
    rpm: float,
    teeth: tuple[int, int | None],
    baseline: Sequence[Recording] | BandBaseline,
    *,
    segment_s: float | None,
    statistic: str | None,
    alpha: float,
) -> dict[str, Any]:
    """Return the band-scan verdict of channel ``name`` against a healthy baseline."""
    if not isinstance(baseline, BandBaseline):
        baseline = baseline_from_recordings(
            baseline, teeth=teeth, rpm=rpm, channel=name,
            channel_index=recording.channels.index(name), segment_s=segment_s,
            statistic=statistic or "line-db",
        )  # fmt: skip
    elif tuple(baseline.teeth) != teeth:
        raise ValueError(
            f"the baseline was built for teeth {_teeth_text(baseline.teeth)}, "
            f"the analysis has {_teeth_text(teeth)}"
        )
    elif statistic is not None and statistic != baseline.statistic:
        raise ValueError(
            f"the baseline was built with statistic {baseline.statistic!r}, "
            f"not {statistic!r}: rebuild it with that statistic or leave the "
            "statistic out"
        )
    return band_verdict(
        x, recording.fs, pinion_hz=pinion_hz, baseline=baseline, alpha=alpha,
        source=recording.source,
    )  # fmt: skip


def _teeth_text(teeth: Sequence[int | None]) -> str:
    return "/".join("?" if z is None else str(z) for z in teeth)


def analyze_file(
    path: str | Path,
    *,
    teeth: Sequence[int | None],
    rpm: float | None = None,
    tach_channel: str | None = None,
    fs: float | None = None,
    channel: str | None = None,
    baseline: Sequence[str | Path] = (),
    threshold_db: float | None = None,
    alpha: float = 0.01,
    segment_s: float | None = None,
    start_s: float = 0.0,
    duration_s: float | None = None,
    json_path: str | Path | None = None,
    plot_path: str | Path | None = None,
    model: Any = None,
    statistic: str | None = None,
) -> dict[str, Any]:
    """Read a recording file, analyse it and write the requested outputs.

    What ``gearspall analyze`` does: :func:`diagnose.read_recording` (with
    ``fs`` and ``tach_channel``), the healthy ``baseline`` files likewise,
    then :func:`analyze_recording`. With neither ``rpm`` nor ``tach_channel``
    a tach column the reader recognised by name is used, and ``rpm_source``
    says so. The outputs are written after the analysis (a caller that wants
    to fail early checks their directories first, as the command does).

    Parameters
    ----------
    path : str or Path
        Recording file (CSV, gzip allowed).
    teeth, rpm, tach_channel, channel, threshold_db, alpha, segment_s, statistic
        As in :func:`analyze_recording` (``tach_channel`` is a column name).
    start_s, duration_s : float, optional
        As in :func:`analyze_recording`.
    fs : float, optional
        Sampling rate [Hz] for files that state none (never guessed).
    baseline : sequence of str or Path, default ()
        Healthy recordings of the same machine and sensor, or one ``.json``
        baseline saved by ``gearspall baseline build``.
    json_path : str or Path, optional
        Write the report there as JSON (NaN and inf written as null).
    plot_path : str or Path, optional
        Write the four-panel figure there (:func:`plot_analysis`).
    model : diagnose.models.TrainedModel, optional
        A loaded model (:func:`diagnose.models.load_model`): its spall
        probability, severity and size with its interval are added under the
        key ``model``, beside the physics verdict.

    Returns
    -------
    dict
        :func:`analyze_recording`'s result (plus ``model`` with a model).

    Raises
    ------
    OSError
        No such recording file, or an output that cannot be written.
    ValueError
        As :func:`diagnose.read_recording` and :func:`analyze_recording`.
    """
    path = Path(path)
    if not path.exists():
        raise OSError(f"no such file: {path}")
    rec = read_recording(path, fs=fs, tach=tach_channel)
    if model is not None:  # refuse another gear pair, fs or channel set up front
        model.check_recording(rec, teeth=teeth)
    healthy = load_baseline(baseline, fs=fs)
    # the reader strips units from names ("tach (V)" -> "tach"): use its name.
    # A tach it recognised by name is used when no speed is given at all.
    auto_tach = rpm is None and tach_channel is None and rec.tach is not None
    use_tach = tach_channel is not None or auto_tach
    result = analyze_recording(
        rec,
        teeth=teeth,
        rpm=rpm,
        tach_channel=rec.tach_name if use_tach else None,
        channel=channel,
        baseline=healthy,
        threshold_db=threshold_db,
        alpha=alpha,
        segment_s=segment_s,
        start_s=start_s,
        duration_s=duration_s,
        statistic=statistic,
    )
    if auto_tach:
        result["rpm_source"] += (
            " - tach column recognised by name (no --rpm or --tach-channel given)"
        )
    if model is not None:
        result["model"] = _jsonable(model.predict_recording(rec, teeth=teeth, rpm=rpm))
    _write_outputs(rec, result, json_path, plot_path)
    return result


def load_baseline(
    paths: Sequence[str | Path], *, fs: float | None = None
) -> list[Recording] | BandBaseline | None:
    """Healthy recordings from files, or one saved baseline (``.json``); None if none.

    Parameters
    ----------
    paths : sequence of str or Path
        Recording files, or a single ``.json`` file of
        :meth:`~diagnose.band_baseline.BandBaseline.save`.
    fs : float, optional
        Sampling rate [Hz] for recordings that state none.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        return None
    for p in paths:
        if not p.exists():
            raise OSError(f"no such baseline file: {p}")
    if any(p.suffix.lower() == ".json" for p in paths):
        if len(paths) > 1:
            raise ValueError("give either one baseline .json or healthy recordings")
        return BandBaseline.load(paths[0])
    return [read_recording(p, fs=fs) for p in paths]


def shaft_tsa(
    x: NDArray[np.float64],
    fs: float,
    pulse_times: NDArray[np.float64] | None,
    pinion_rpm: float,
    ratio: float,
) -> TSAResult | None:
    """TSA of one shaft, or None if the record holds no complete revolution of it.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    pulse_times : ndarray or None
        Pinion tach pulse times [s], or None to use ``pinion_rpm``.
    pinion_rpm : float
        Pinion speed [rev/min].
    ratio : float
        Revolutions of the shaft per pinion revolution (1 for the pinion).
    """
    f_shaft = pinion_rpm / 60.0 * ratio
    if (x.size - 1) / fs * f_shaft < 1.0:
        return None
    if pulse_times is not None:
        if (pulse_times[-1] - pulse_times[0]) * f_shaft < 1.0:
            return None
        return tsa(x, fs, pulse_times=pulse_times, speed_ratio=ratio)
    return tsa(x, fs, rpm=pinion_rpm, speed_ratio=ratio)


def _write_outputs(
    recording: Recording,
    result: dict[str, Any],
    json_path: str | Path | None,
    plot_path: str | Path | None,
) -> None:
    """Write the report as JSON and the figure, where asked."""
    if json_path is not None:
        with open(json_path, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=2, allow_nan=False)
            fh.write("\n")
    if plot_path is not None:
        from diagnose.report_plot import plot_analysis

        fig = plot_analysis(recording, result, plot_path)
        import matplotlib.pyplot as plt

        plt.close(fig)


# --------------------------------------------------------------------------
# the steps of analyze_recording


def _check_teeth(teeth: Sequence[int | None]) -> tuple[int, int | None]:
    try:
        counts = tuple(teeth)
    except TypeError:
        raise ValueError(f"teeth must be (z_pinion, z_gear), got {teeth!r}") from None
    if len(counts) not in (1, 2):
        raise ValueError(
            f"teeth must be (z_pinion, z_gear) or (z_pinion,), got {teeth!r}"
        )
    z_pinion = tooth_count(counts[0], "pinion tooth count")
    if len(counts) == 1 or counts[1] is None:
        return z_pinion, None
    return z_pinion, tooth_count(counts[1], "gear tooth count")


def _excerpt(
    recording: Recording, start_s: float, duration_s: float | None
) -> tuple[Recording, tuple[float, float]]:
    """Restrict the recording to ``[start, start + duration)``; return it, the span."""
    total = recording.n_samples / recording.fs
    start = float(start_s)
    if not (math.isfinite(start) and 0 <= start < total):
        raise ValueError(
            f"--start {start_s:g} s is outside the record (0 to {total:.6g} s)"
        )
    stop = total
    if duration_s is not None:
        dur = _positive_float(duration_s, "duration")
        if start + dur > total * (1 + 1e-9):
            raise ValueError(
                f"--start {start:g} s + --duration {dur:g} s runs past the record's "
                f"end ({total:.6g} s)"
            )
        stop = min(total, start + dur)
    if start == 0 and stop == total:
        return recording, (0.0, total)
    i0 = round(start * recording.fs)
    i1 = round(stop * recording.fs)
    tach = None if recording.tach is None else recording.tach[i0:i1]
    part = dataclasses.replace(recording, data=recording.data[:, i0:i1], tach=tach)
    return part, (i0 / recording.fs, i1 / recording.fs)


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


def pick_channel(
    recording: Recording, channel: str | None, *, exclude: str | None = None
) -> str:
    """Return ``channel``, else the first accelerometer channel, else the first one."""
    if channel is not None:
        if channel not in recording.channels:
            raise ValueError(
                f"no channel {channel!r}; channels are {', '.join(recording.channels)}"
            )
        if channel == exclude:
            raise ValueError(f"channel {channel!r} is the tach channel")
        return channel
    candidates = [
        (name, unit)
        for name, unit in zip(recording.channels, recording.units, strict=True)
        if name != exclude
    ]
    if not candidates:
        raise ValueError("the recording has no data channel besides the tach")
    for name, unit in candidates:
        if unit.replace(" ", "") in _ACCELERATION_UNITS:
            return name
    return candidates[0][0]


def _vibration(recording: Recording, name: str) -> NDArray[np.float64]:
    """Return the channel to analyse, mean removed; a ValueError if it is constant."""
    x = recording.channel(name)
    if x.size == 0 or np.ptp(x) == 0:
        value = f" ({x[0]:g} throughout)" if x.size else ""
        raise ValueError(
            f"channel {name!r} is constant{value}: no vibration to analyse "
            "(disconnected sensor?)"
        )
    out: NDArray[np.float64] = x - x.mean()
    return out


def _speed(
    recording: Recording,
    x: NDArray[np.float64],
    z_pinion: int,
    rpm: float | None,
    tach: NDArray[np.float64] | None,
    tach_kind: str | None,
    tach_channel: str | None,
) -> tuple[NDArray[np.float64] | None, float | None, float, str]:
    """Return (pulse times, nominal rpm, rpm used, where the rpm came from)."""
    fs = float(recording.fs)
    if tach is not None and tach_kind == "pulse":
        pulse_times = tach_pulse_times(tach, fs)
        rpm_used = 60.0 * (pulse_times.size - 1) / (pulse_times[-1] - pulse_times[0])
        return pulse_times, None, rpm_used, f"tach pulses '{tach_channel}'"
    if tach is not None:
        rpm_used = _tach_rpm(tach, tach_channel)
        return None, None, rpm_used, f"tach rpm '{tach_channel}' (mean)"
    if rpm is None:
        meta = recording.metadata.get("speed_rpm")
        if meta is None:
            raise ValueError(
                "no speed: give a nominal pinion rpm or a tach channel "
                "(the recording has no speed_rpm metadata)"
            )
        rpm = _positive_float(meta, "speed_rpm metadata")
    rpm_nominal = _positive_float(rpm, "rpm")
    rpm_used, rpm_source = _refined_rpm(x, fs, z_pinion, rpm_nominal)
    return None, rpm_nominal, rpm_used, rpm_source


def _tach_rpm(tach: NDArray[np.float64], tach_channel: str | None) -> float:
    """Mean of an rpm tach channel; a RecordingWarning if it varies by > 1 %."""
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
            stacklevel=4,
        )
    return rpm_used


def _refined_rpm(
    x: NDArray[np.float64], fs: float, z_pinion: int, rpm_nominal: float
) -> tuple[float, str]:
    """Refine a nominal pinion rpm on the mesh line, or keep it (with a warning)."""
    f_mesh = z_pinion * rpm_nominal / 60.0
    if f_mesh * (1 - _RPM_SEARCH) >= fs / 2:
        raise ValueError(
            f"mesh frequency {z_pinion * rpm_nominal / 60:.6g} Hz is above "
            f"Nyquist {fs / 2:.6g} Hz: check --rpm, --teeth and --fs"
        )
    line = mesh_line_speed(
        x[np.newaxis], fs, line_hz=f_mesh, order=z_pinion, search=_RPM_SEARCH,
        min_snr_db=_RPM_LINE_DB,
    )  # fmt: skip
    if line.stands_out:
        return line.rpm, "nominal rpm refined on the mesh line"
    warnings.warn(
        f"no mesh line within {100 * _RPM_SEARCH:g} % of "
        f"{f_mesh:.6g} Hz stands {line.threshold_db:.3g} dB "
        f"above the floor (largest {line.height_db:.3g} dB): keeping the nominal "
        f"{rpm_nominal:.6g} rpm",
        RecordingWarning,
        stacklevel=4,
    )
    return rpm_nominal, (
        f"nominal rpm, not refined: no mesh line above the floor "
        f"({line.height_db:.3g} dB < {line.threshold_db:.3g} dB)"
    )


def _line_tables(
    x: NDArray[np.float64],
    fs: float,
    fm: float,
    shafts_hz: tuple[float, float | None],
    teeth: tuple[int, int | None],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rows of the mesh-harmonic table and of both shafts' sideband tables."""
    fp = shafts_hz[0]
    freq, amp = amplitude_spectrum(x, fs)
    harmonics = mesh_harmonics(
        freq, amp, mesh_hz=fm, n_harmonics=_N_HARMONICS, shaft_hz=fp
    )
    rows: list[dict[str, Any]] = []
    for shaft, f_shaft, z in zip(("pinion", "gear"), shafts_hz, teeth, strict=True):
        if f_shaft is None or z is None:  # gear count unknown: no gear sidebands
            continue
        n_sb = min(_N_SIDEBANDS, max((z - 1) // 2, 1))
        if n_sb * f_shaft < fm and fm + n_sb * f_shaft < freq[-1]:
            table = sidebands(
                freq, amp, mesh_hz=fm, shaft_hz=f_shaft, n_harmonics=3, n_sidebands=n_sb
            )
            table.insert(0, "shaft", shaft)
            rows += table.to_dict(orient="records")
    return harmonics.to_dict(orient="records"), rows


def _indicators(
    x: NDArray[np.float64],
    fs: float,
    pulse_times: NDArray[np.float64] | None,
    rpm: float,
    z_pinion: int,
    z_gear: int | None,
) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Compute the indicators of the signal and of each shaft's TSA (and its size)."""
    indicators: dict[str, dict[str, Any]] = {
        "signal": {
            "rms": float(rms(x)),
            "kurtosis": float(kurtosis(x)),
            "crest_factor": float(crest_factor(x)),
        }
    }
    tsa_info: dict[str, Any] = {}
    shafts: list[tuple[str, float, int | None]] = [("pinion", 1.0, z_pinion)]
    shafts.append(("gear", 0.0 if z_gear is None else z_pinion / z_gear, z_gear))
    for shaft, ratio, z in shafts:
        res = None if z is None else shaft_tsa(x, fs, pulse_times, rpm, ratio)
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
    return indicators, tsa_info


def _fault_frequency(
    x: NDArray[np.float64], fs: float, fp: float, fg: float | None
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
    rates = {"pinion": fp} if fg is None else {"pinion": fp, "gear": fg}
    slow = min(rates.values())
    fast = max(rates.values())
    n_use = min(x.size, max(_FAULT_SEGMENT, int(np.ceil(100 * fs / slow))))
    seg = x[:n_use]
    duration = n_use / fs
    fmin = max(0.5 * slow, (n_harm + 1) / duration)
    fmax = min(2.5 * fast, 0.45 * fs)
    info: dict[str, Any] = {"frequency_hz": None, "samples_used": int(n_use)}
    if not fmin < fmax:
        info["note"] = (
            f"record too short ({duration:.3g} s) to search "
            f"{0.5 * slow:.3g}-{2.5 * fast:.3g} Hz"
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
    ratios = {k: f / r for k, r in rates.items()}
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
