"""Text rendering of an analysis: the summary ``gearspall analyze`` prints.

:func:`format_summary` turns the dict of :func:`diagnose.report.analyze_recording`
into a few lines per section (recording and speed, mesh harmonics and
sidebands, fault frequency, indicators, physics score, verdict). Every number
computed in a demodulation band names that band.
"""

from __future__ import annotations

from typing import Any

from diagnose.fault_score import SHAFTS

__all__ = ["band_text", "fmt", "format_summary", "teeth_text", "verdict_lines"]


def format_summary(result: dict[str, Any]) -> str:
    """Human-readable summary of :func:`diagnose.report.analyze_recording`'s result."""
    return "\n".join(
        [
            *_recording_lines(result),
            *_table_lines(result),
            _fault_line(result),
            *_indicator_lines(result),
            _verdict_line(result),
            *_model_line(result),
        ]
    )


def fmt(value: Any, digits: int = 4) -> str:
    """Format a number to ``digits`` significant digits; ``"n/a"`` for None."""
    if value is None:
        return "n/a"
    if isinstance(value, str):
        return value
    return f"{value:.{digits}g}"


def _model_line(result: dict[str, Any]) -> list[str]:
    """Describe the trained model's verdict (``gearspall analyze --model``), if any."""
    m = result.get("model")
    if not m:
        return []
    parts = []
    if "spall_probability" in m:
        state = "detected" if m["spall_detected"] else "not detected"
        parts.append(f"spall probability {fmt(m['spall_probability'], 2)} ({state})")
    if "severity" in m:
        parts.append(f"severity {m['severity']}")
    if "size" in m:
        v = m["size"]["volume"]
        parts.append(
            f"volume {fmt(v['value'], 3)} mm^3 "
            f"[{fmt(v['lower'], 3)}, {fmt(v['upper'], 3)}] if spalled"
        )
    return [f"model {m['model']}: " + "; ".join(parts)]


def _recording_lines(result: dict[str, Any]) -> list[str]:
    """Describe the source, sampling, teeth, speed and shaft and mesh frequencies."""
    lines: list[str] = []
    teeth = result["teeth"]
    span = result.get("span_s") or [0.0, result["duration_s"]]
    lines.append(
        f"{result['source'] or '<recording>'}  channel {result['channel']}  "
        f"fs {fmt(result['fs_hz'], 8)} Hz ({result['fs_source']})  "
        f"{fmt(result['duration_s'])} s (from {fmt(span[0])} s to {fmt(span[1])} s)"
    )
    nominal = result["rpm_nominal"]
    lines.append(
        f"teeth {teeth_text(teeth)}  pinion speed "
        f"{fmt(result['rpm_refined'], 6)} rpm"
        + (
            f" (nominal {fmt(nominal)}; {result['rpm_source']})"
            if nominal
            else f" ({result['rpm_source']})"
        )
    )
    gear = result["gear_shaft_frequency_hz"]
    lines.append(
        f"mesh frequency {fmt(result['mesh_frequency_hz'], 6)} Hz; shaft frequency "
        f"pinion {fmt(result['shaft_frequency_hz'], 6)} Hz, gear "
        + (f"{fmt(gear, 6)} Hz" if gear is not None else "unknown (no gear count)")
    )
    return lines


def teeth_text(teeth: dict[str, Any]) -> str:
    """``"32/80"``, or ``"23/?"`` when the gear count is unknown."""
    gear = "?" if teeth["gear"] is None else teeth["gear"]
    return f"{teeth['pinion']}/{gear}"


def band_text(band_hz: Any) -> str:
    """``"band 3200-6400 Hz"`` for a band ``[lo, hi]`` [Hz]."""
    if not band_hz:
        return "band n/a"
    return f"band {band_hz[0]:.0f}-{band_hz[1]:.0f} Hz"


def _table_lines(result: dict[str, Any]) -> list[str]:
    """Tabulate the mesh harmonics and the first harmonic's sidebands."""
    lines: list[str] = []
    lines.append("mesh harmonics:  k  frequency [Hz]  amplitude  dB above floor")
    for row in result["harmonics"]:
        lines.append(
            f"                {row['harmonic']:2d}  {fmt(row['frequency_hz'], 7):>13}"
            f"  {fmt(row['amplitude']):>9}  {fmt(row['db_above_floor'], 3):>6}"
        )
    lines.append(
        "sidebands (k=1):  shaft   n  frequency [Hz]  dB re mesh  dB above floor"
    )
    for row in result["sidebands"]:
        if row["harmonic"] == 1:
            lines.append(
                f"                 {row['shaft']:6s} {row['order_n']:+3d}  "
                f"{fmt(row['frequency_hz'], 7):>13}  {fmt(row['db_re_mesh'], 3):>10}"
                f"  {fmt(row['db_above_floor'], 3):>6}"
            )
    return lines


def _fault_line(result: dict[str, Any]) -> str:
    """State the impulse-rate estimate, or why there is none."""
    fault = result["fault_frequency"]
    where = f"kurtogram {band_text(fault.get('band_hz'))}"
    if result["fault_frequency_hz"] is not None:
        return (
            f"fault frequency {fmt(result['fault_frequency_hz'], 5)} Hz "
            f"({where}, envelope line {fmt(fault.get('envelope_snr_db'), 3)} dB above "
            f"floor; agreement {fmt(fault['agreement'], 2)}, nearest shaft "
            f"{fault['nearest_shaft']} at {fmt(fault['nearest_shaft_ratio'], 4)}x)"
        )
    note = fault.get("note", "")
    if note.startswith("no significant periodicity"):
        return f"fault frequency ({where}): {note}"
    return f"fault frequency: not estimated ({note})"


def _indicator_lines(result: dict[str, Any]) -> list[str]:
    """List the signal and TSA indicators and the physics score per shaft."""
    ind = result["indicators"]

    def listing(values: dict[str, Any]) -> str:
        return ", ".join(f"{k} {fmt(v)}" for k, v in values.items())

    tsa = [
        f"{shaft} TSA: {listing(ind.get(shaft) or {}) or 'no TSA'}" for shaft in SHAFTS
    ]
    if result["physics"] is None:
        physics = ["physics score: not computed (gear tooth count unknown)"]
    else:
        physics = [
            f"physics {shaft}: sideband fraction {fmt(p['sideband_fraction'])}, "
            f"envelope fraction {fmt(p['envelope_fraction'])} "
            f"({band_text(p.get('envelope_band_hz'))}), "
            f"score {fmt(p['score_db'], 4)} dB"
            for shaft, p in ((s, result["physics"][s]) for s in SHAFTS)
        ]
    return [f"signal: {listing(ind['signal'])}", *tsa, *physics]


def _verdict_line(result: dict[str, Any]) -> str:
    """State the verdict and its threshold (one line per shaft for the band scan)."""
    v = result["verdict"]
    if v.get("method") == "band scan":
        return "\n".join(verdict_lines(v))
    if v["spall_detected"] is None:
        return (
            f"verdict: physics score {fmt(v['score'], 4)} dB, no threshold "
            f"({v['threshold_source']})"
        )
    word = "LOCALIZED FAULT indicated" if v["spall_detected"] else "no fault detected"
    return (
        f"verdict: {word}; physics score {fmt(v['score'], 4)} dB vs threshold "
        f"{fmt(v['threshold'], 4)} dB ({v['threshold_source']}); higher-scoring "
        f"shaft {v['suspect_shaft']}"
    )


def verdict_lines(v: dict[str, Any]) -> list[str]:
    """Per-shaft lines of a band-scan verdict, each naming its band."""
    lines = [f"verdict ({v['threshold_source']}):"]
    for shaft, s in v["shafts"].items():
        word = "LOCALIZED FAULT" if s["fault"] else "no fault"
        harmonics = ",".join(map(str, s["harmonics"]))
        sign = ">" if s["fault"] else "<="
        lines.append(
            f"  {shaft}: {word}; {band_text(s['band_hz'])}, envelope lines at "
            f"harmonics {harmonics} {fmt(s['score'], 3)} {s['unit']} vs "
            f"healthy {fmt(s['healthy_score'], 3)}; exceedance u {fmt(s['u'], 3)} "
            f"{sign} {fmt(s['threshold_u'], 3)} ({s['n_segments']} record segments)"
        )
    return lines
