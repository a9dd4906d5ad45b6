"""One simulation run of a dataset: :class:`RunSpec`, its label row.

A :class:`RunSpec` holds everything drawn for one run, in SI units; its
:func:`dataclasses.asdict` is the run's row of ``labels.parquet``.
:func:`record_fields` is the generic binding of the drawn parameters to the
simulation records (:data:`~synth.dataset.parameters.PARAMETERS`, ``sets``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from synth.dataset.machines import MACHINE_KINDS
from synth.dataset.parameters import PARAMETERS, SPEED_PROFILES
from synth.params import Spall, check_spall_contact

__all__ = ["RunSpec", "record_fields"]

_NAN = math.nan


@dataclass(frozen=True, slots=True, kw_only=True)
class RunSpec:
    r"""Everything drawn for one simulation run (SI units); ``asdict`` is its label row.

    Parameters
    ----------
    run_id : int
        Index of the run in the dataset (its row in ``signals``) [-].
    seed : int
        Seed of the run's own randomness (sensor noise, anything stochastic
        in the simulation): ``numpy.random.default_rng(seed)`` [-].
    pair_seed : int
        Seed of the gear pair's manufacturing-error realisation (pitch
        error pattern, eccentricity phases); shared by the records of a
        progression [-].
    duration, fs : float
        Stored signal length [s] and sampling rate [Hz].
    spalled : bool
        Whether the pinion carries a spall.
    spall_width, spall_length, spall_depth, spall_x_start : float
        The spall (:class:`synth.params.Spall`) [m]; NaN when healthy.
    spall_angle : float
        Chord slope theta_s [rad]; NaN when healthy.
    spall_tooth : int
        Spalled pinion tooth; -1 when healthy.
    speed_rpm : float
        Mean pinion speed [rpm].
    speed_profile : str
        One of :data:`SPEED_PROFILES`.
    speed_variation : float
        Relative speed change of the profile [-].
    speed_fluctuation_frequency : float
        Frequency of the ``fluctuation`` profile [Hz].
    load_torque : float
        Load torque on the gear [N m].
    roughness, fractal_dimension : float
        Flank roughness R_a [m] and W-M fractal dimension D [-].
    backlash : float
        Nominal half backlash [m].
    te_amplitude : float
        Mesh-periodic transmission-error amplitude [m].
    support_stiffness_factor, support_damping_factor : float
        Factors on the simulator's support stiffness and damping [-].
    eccentricity_pinion, eccentricity_gear : float
        Eccentricity / runout of each member [m].
    pitch_error : float
        RMS of the per-tooth pitch-error steps of both members [m].
    snr_db : float
        Accelerometer signal-to-noise ratio [dB] (inf: no noise).
    resonance_frequency, resonance_damping : float
        Transfer-path resonance [Hz] and damping ratio [-].
    pair : str, default "paper"
        The gear pair (:attr:`Plan.pair`).
    sensor_unit : str, default "m/s^2"
        Unit of the stored accelerations (:attr:`Plan.sensor_unit`).
    speed_cell, load_cell, spall_level : int
        Index into the plan's speed cells, load cells and spall levels; -1
        when the run is not on a cell / level.
    progression, progression_step : int
        Progression index and record within it; -1 for independent runs.
    spall_x_position : float
        The drawn chord start as a fraction of the room the active flank
        leaves for this spall (``spall.x_position``) [-]; NaN when the plan
        gives ``x_start_mm`` or the run is healthy.
    spall_between : int
        k when the size was drawn between spall levels k and k + 1
        (``[spall_sizes] between``), else -1.
    spall_contact : {"paper", "slices"}, default "paper"
        The contact model the run was simulated with
        (:class:`synth.dynamics.MeshModel`).
    machine_id : int
        The machine (one gear pair, its errors, supports and sensor path):
        shared by every record of a progression or monitored machine; an
        independent run is a machine of its own, ``machine_id = run_id``
        [-]. Always >= 0.
    machine_record : int
        Index of the record within its machine (0 for an independent run;
        a monitored machine's healthy records come first) [-].
    machine_kind : {"run", "progression", "monitored"}
        :data:`synth.dataset.machines.MACHINE_KINDS`.
    """

    run_id: int
    seed: int
    pair_seed: int
    duration: float
    fs: float
    spalled: bool
    spall_width: float = _NAN
    spall_length: float = _NAN
    spall_depth: float = _NAN
    spall_angle: float = _NAN
    spall_x_start: float = _NAN
    spall_tooth: int = -1
    speed_rpm: float
    speed_profile: str
    speed_variation: float
    speed_fluctuation_frequency: float
    load_torque: float
    roughness: float
    fractal_dimension: float
    backlash: float
    te_amplitude: float
    support_stiffness_factor: float
    support_damping_factor: float
    eccentricity_pinion: float
    eccentricity_gear: float
    pitch_error: float
    snr_db: float
    resonance_frequency: float
    resonance_damping: float
    pair: str = "paper"
    sensor_unit: str = "m/s^2"
    speed_cell: int = -1
    load_cell: int = -1
    spall_level: int = -1
    progression: int = -1
    progression_step: int = -1
    spall_x_position: float = _NAN
    spall_between: int = -1
    spall_contact: str = "paper"
    machine_id: int = -1
    machine_record: int = 0
    machine_kind: str = "run"

    def __post_init__(self) -> None:
        if self.duration <= 0 or self.fs <= 0:
            raise ValueError(f"run {self.run_id}: duration and fs must be > 0")
        if self.speed_profile not in SPEED_PROFILES:
            raise ValueError(
                f"run {self.run_id}: unknown speed_profile {self.speed_profile!r}"
            )
        check_spall_contact(self.spall_contact)
        if self.machine_kind not in MACHINE_KINDS:
            raise ValueError(
                f"run {self.run_id}: unknown machine_kind {self.machine_kind!r}"
            )
        if self.machine_id < 0:  # an independent run is its own machine
            object.__setattr__(self, "machine_id", self.run_id)
        if self.spalled:
            self.spall()  # validates the geometry (depth <= width/2, ...)

    @property
    def n_samples(self) -> int:
        """Samples of the stored signal [-]."""
        return round(self.duration * self.fs)

    def spall(self) -> Spall | None:
        """Return the run's :class:`synth.params.Spall` (None when healthy).

        Built from the fields whose registry entry ``sets`` a ``spall.*``
        field (:func:`record_fields`).
        """
        if not self.spalled:
            return None
        return Spall(**record_fields(self, "spall"))

    @classmethod
    def from_row(cls, row: Mapping[str, Any]) -> RunSpec:
        """Rebuild a run from its label row (extra columns are ignored).

        Columns a dataset of an older plan format lacks (``machine_id``,
        ``spall_contact``, ...) take their defaults, which are what those
        datasets simulated.
        """
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            if f.name not in row and f.default is not dataclasses.MISSING:
                continue
            v = row[f.name]
            if isinstance(v, np.generic):
                v = v.item()
            kwargs[f.name] = v
        return cls(**kwargs)


def record_fields(spec: RunSpec, record: str) -> dict[str, Any]:
    """Return the fields of one simulation record that the drawn parameters set.

    The generic binding of :data:`~synth.dataset.parameters.PARAMETERS`: every
    parameter whose ``sets`` is ``"record.field"`` gives ``field`` its value
    (``form="both"``: the same value for pinion and gear; ``"factor"`` is
    returned as the factor, to be applied to the record's own value).

    Parameters
    ----------
    spec : RunSpec
        The run.
    record : str
        ``"spall"``, ``"sensor"`` or a record of :class:`synth.dynamics.Conditions`.

    Returns
    -------
    dict of str to value
        By field name of the record.
    """
    out: dict[str, Any] = {}
    for name, p in PARAMETERS.items():
        target, _, attr = (p.sets or "").partition(".")
        if target == record:
            value = getattr(spec, name)
            out[attr] = (value, value) if p.form == "both" else value
    return out
