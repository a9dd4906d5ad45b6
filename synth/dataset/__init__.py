"""The dataset generator: sampling plans, runs, simulators, labels and storage.

Layout (data flow: plan file → plan → runs → signals and labels → store):

===================  ===================================================================
module               owns
===================  ===================================================================
``distributions``    Fixed / Uniform / LogUniform / Choice, and numbers at the plan
                     file's edge (its units ↔ SI, exactly)
``parameters``       :data:`PARAMETERS`: each drawn parameter's plan-file key, label
                     column, unit, range, default and the record field it sets
``sizes``            :class:`SpallSize`, :class:`Progressions`, the growth laws
``machines``         :class:`Machines`: monitored machines of a plan
``plan``             :class:`Plan`: what varies and how, read from / written to TOML
``feasibility``      refusing a plan whose extremes the physics cannot simulate
``classes``          the severity classes' expected counts and their balance check
``runspec``          :class:`RunSpec`: one run, its label row
``assign``           a design point to a run's values and spall
``groups``           the records of progressions and monitored machines
``draw``             :func:`draw_runs`
``simulator``        the simulator contract, :class:`PhysicsSimulator` and the
                     generic binding of a run to the physics
``labels``           :func:`label_frame`, the label table
``blocks``           the unit of work and the local / Dask executors
``generate``         :func:`generate_dataset`, the manifest, the code fingerprint
``store``            the on-disk layout and the lazy reader :func:`open_dataset`
===================  ===================================================================

The run-level train / validation / test splits of the evaluation protocol are
in ``diagnose.splits`` (``synth`` never imports ``diagnose``).
"""

from __future__ import annotations

from synth.dataset.classes import expected_class_counts
from synth.dataset.distributions import (
    Choice,
    Distribution,
    Fixed,
    LogUniform,
    Mixture,
    Uniform,
)
from synth.dataset.draw import RunSpec, draw_runs
from synth.dataset.generate import GenerationReport, code_fingerprint, generate_dataset
from synth.dataset.labels import label_frame
from synth.dataset.machines import Machines
from synth.dataset.parameters import PARAMETERS, SPEED_PROFILES, Parameter
from synth.dataset.plan import BUNDLED_PLANS, DESIGNS, Plan, severity_class
from synth.dataset.simulator import (
    PhysicsSimulator,
    RunFailed,
    RunSignals,
    Simulator,
    physics_response,
    resimulate,
    simulate_physics,
    twin_spec,
)
from synth.dataset.sizes import Progressions, SpallSize
from synth.dataset.store import Dataset, Location, open_dataset

__all__ = [
    "BUNDLED_PLANS",
    "DESIGNS",
    "PARAMETERS",
    "SPEED_PROFILES",
    "Choice",
    "Dataset",
    "Distribution",
    "Fixed",
    "GenerationReport",
    "Location",
    "LogUniform",
    "Machines",
    "Mixture",
    "Parameter",
    "PhysicsSimulator",
    "Plan",
    "Progressions",
    "RunFailed",
    "RunSignals",
    "RunSpec",
    "Simulator",
    "SpallSize",
    "Uniform",
    "code_fingerprint",
    "draw_runs",
    "expected_class_counts",
    "generate_dataset",
    "label_frame",
    "open_dataset",
    "physics_response",
    "resimulate",
    "severity_class",
    "simulate_physics",
    "twin_spec",
]
