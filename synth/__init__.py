"""gearspall.synth: physics of a spalled high-contact-ratio spur gear pair.

After Cheng, Huang, Xiong & Sang, "Dynamic Analysis of a High-Contact-Ratio
Spur Gear System with Localized Spalling and Experimental Validation",
*Machines* 2022, 10, 154. Conventions (units, axes, the zero of the pinion
angle) are stated once in ``docs/conventions.md``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from synth.params import GearPair, Spall
from synth.stiffness import MeshStiffness, mesh_stiffness

__all__ = ["GearPair", "MeshStiffness", "Spall", "__version__", "mesh_stiffness"]
