"""gearspall.diagnose: signal processing and models for recorded gear vibration."""

from __future__ import annotations

from diagnose.io import Recording, RecordingError, RecordingWarning, read_recording

__all__: list[str] = [
    "Recording",
    "RecordingError",
    "RecordingWarning",
    "read_recording",
]
