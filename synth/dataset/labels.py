"""The label table of a dataset: one row per run.

Every :class:`~synth.dataset.draw.RunSpec` field (the drawn parameters in SI,
seeds, cells) is a column under the same name; :func:`label_frame` adds what
follows from them (spall end and volume, severity class, input torque, the
shaft, mesh and fault frequencies, the stored channels) and the status of the
run, which the generator updates as blocks finish.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import fields

import numpy as np
import pandas as pd

from synth.dataset.plan import Plan
from synth.dataset.runspec import RunSpec
from synth.sensor import Channel

__all__ = ["label_frame"]


def label_frame(
    specs: Sequence[RunSpec], plan: Plan, channels: Sequence[Channel]
) -> pd.DataFrame:
    """Label rows of planned runs (status ``pending``).

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs, in run-id order.
    plan : Plan
        Their plan (gear pair and severity bins).
    channels : sequence of Channel
        The stored channels.

    Returns
    -------
    pandas.DataFrame
        One row per run: every :class:`RunSpec` field (SI), then
        ``spall_x_end`` [m], ``removed_volume`` [m^3], ``severity`` (0 =
        healthy) and ``severity_name``, ``input_torque`` [N m],
        ``shaft_frequency_hz`` (pinion), ``gear_shaft_frequency_hz``,
        ``mesh_frequency_hz``, ``fault_frequency_hz`` (the spalled pinion's
        rotation frequency; all at the mean speed), ``n_revolutions``
        (pinion revolutions in the record at the mean speed; the complete ones
        between tach edges are one fewer or its floor), ``n_samples``,
        ``channel_names`` and
        ``channel_units`` (comma-separated), ``channel_orientations`` (where
        each sensor sits and which way it points, joined by " | "),
        ``status``, ``failure_reason``.
    """
    pair = plan.gear_pair()
    frame = pd.DataFrame(
        [{f.name: getattr(s, f.name) for f in fields(RunSpec)} for s in specs]
    )
    w, ang = frame["spall_width"].to_numpy(), frame["spall_angle"].to_numpy()
    frame["spall_x_end"] = frame["spall_x_start"].to_numpy() + w * np.cos(ang)
    vol = np.array([s.spall().removed_volume if s.spalled else math.nan for s in specs])
    frame["removed_volume"] = vol
    sev = [plan.severity(v) for v in vol]
    names = ("healthy", *plan.severity_names)
    frame["severity"] = np.asarray(sev, dtype=np.int64)
    frame["severity_name"] = [names[k] for k in sev]
    frame["input_torque"] = frame["load_torque"] * (
        pair.pinion.base_radius / pair.gear.base_radius
    )
    f_r = frame["speed_rpm"] / 60.0
    frame["shaft_frequency_hz"] = f_r
    frame["gear_shaft_frequency_hz"] = f_r / pair.gear_ratio
    frame["mesh_frequency_hz"] = f_r * pair.z_pinion
    frame["fault_frequency_hz"] = f_r
    frame["n_revolutions"] = f_r * plan.duration
    frame["n_samples"] = plan.n_samples
    frame["channel_names"] = ",".join(c.name for c in channels)
    frame["channel_units"] = ",".join(c.unit for c in channels)
    frame["channel_orientations"] = " | ".join(c.orientation for c in channels)
    frame["status"] = "pending"
    frame["failure_reason"] = ""
    return frame
