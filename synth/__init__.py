"""gearspall.synth: physics of a spalled high-contact-ratio spur gear pair.

After Cheng, Huang, Xiong & Sang, "Dynamic Analysis of a High-Contact-Ratio
Spur Gear System with Localized Spalling and Experimental Validation",
*Machines* 2022, 10, 154. Conventions (units, axes, the zero of the pinion
angle) are stated once in ``docs/conventions.md``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from synth.dataset import generate_dataset
from synth.dynamics import IntegrationError, Response, simulate
from synth.excitation import Backlash, Friction, ManufacturingErrors, TransmissionError
from synth.params import GearPair, Spall
from synth.plan import Plan
from synth.stiffness import MeshStiffness, mesh_stiffness
from synth.store import open_dataset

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
]
