"""gearspall.diagnose: signal processing and models for recorded gear vibration."""

from __future__ import annotations

__all__: list[str] = []
