"""gearspall.synth: physics of a spalled high-contact-ratio spur gear pair.

After Cheng, Huang, Xiong & Sang, "Dynamic Analysis of a High-Contact-Ratio
Spur Gear System with Localized Spalling and Experimental Validation",
*Machines* 2022, 10, 154. Conventions (units, axes, the zero of the pinion
angle) are stated once in ``docs/conventions.md``, the model in
``docs/physics.md`` and the layout of the package in ``docs/layout.md``.

The names below are imported on first use (PEP 562), so ``import synth`` is
cheap: numba, scipy and zarr load only with the stage that needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "Backlash": "synth.excitation",
    "Friction": "synth.excitation",
    "GearPair": "synth.params",
    "IntegrationError": "synth.dynamics",
    "ManufacturingErrors": "synth.excitation",
    "MeshStiffness": "synth.stiffness",
    "Plan": "synth.dataset",
    "Response": "synth.dynamics",
    "Spall": "synth.params",
    "TransmissionError": "synth.excitation",
    "generate_dataset": "synth.dataset",
    "mesh_stiffness": "synth.stiffness",
    "open_dataset": "synth.dataset",
    "simulate": "synth.dynamics",
    "verify_dataset": "synth.dataset",
}

__all__ = [
    "Backlash",
    "Friction",
    "GearPair",
    "IntegrationError",
    "ManufacturingErrors",
    "MeshStiffness",
    "Plan",
    "Response",
    "Spall",
    "TransmissionError",
    "__version__",
    "generate_dataset",
    "mesh_stiffness",
    "open_dataset",
    "simulate",
    "verify_dataset",
]

if TYPE_CHECKING:
    from synth.dataset import Plan, generate_dataset, open_dataset, verify_dataset
    from synth.dynamics import IntegrationError, Response, simulate
    from synth.excitation import (
        Backlash,
        Friction,
        ManufacturingErrors,
        TransmissionError,
    )
    from synth.params import GearPair, Spall
    from synth.stiffness import MeshStiffness, mesh_stiffness


def __getattr__(name: str) -> Any:
    """Import a public name from its stage on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'synth' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    """List the module attributes, the lazy ones included."""
    return sorted({*globals(), *_EXPORTS})
