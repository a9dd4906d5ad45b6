"""gearspall.diagnose: signal processing and models for recorded gear vibration."""

from __future__ import annotations

from diagnose.baseline import PhysicsDetector, physics_score
from diagnose.features import FEATURE_NAMES, GearFeatures
from diagnose.impulses import FaultFrequencyEstimate, estimate_fault_frequency
from diagnose.indicators import gear_indicators
from diagnose.io import Recording, RecordingError, RecordingWarning, read_recording
from diagnose.report import analyze_recording, format_summary, plot_analysis
from diagnose.spectral import (
    amplitude_spectrum,
    envelope_autocorrelation,
    envelope_spectrum,
    fast_kurtogram,
    mesh_harmonics,
    order_spectrum,
    real_cepstrum,
    sidebands,
    welch_psd,
)
from diagnose.tsa import (
    TSAResult,
    difference_signal,
    refine_speed,
    regular_signal,
    residual_signal,
    tach_pulse_times,
    tsa,
)

__all__: list[str] = [
    "FEATURE_NAMES",
    "FaultFrequencyEstimate",
    "GearFeatures",
    "PhysicsDetector",
    "Recording",
    "RecordingError",
    "RecordingWarning",
    "TSAResult",
    "amplitude_spectrum",
    "analyze_recording",
    "difference_signal",
    "envelope_autocorrelation",
    "envelope_spectrum",
    "estimate_fault_frequency",
    "fast_kurtogram",
    "format_summary",
    "gear_indicators",
    "mesh_harmonics",
    "order_spectrum",
    "physics_score",
    "plot_analysis",
    "read_recording",
    "real_cepstrum",
    "refine_speed",
    "regular_signal",
    "residual_signal",
    "sidebands",
    "tach_pulse_times",
    "tsa",
    "welch_psd",
]
