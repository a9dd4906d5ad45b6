"""The JSON config of a saved model, and the checks that it fits the data it meets.

A model directory holds ``config.json`` (this module), the weights
(:mod:`diagnose.models.persist`) and the training report. The config records
what the model was trained on and how (dataset manifest hash, gear pair,
channels, fs, window or feature settings, seed, split, calibration, package
versions) and carries no time stamp, so that the same seed gives the same
bytes. Loading refuses, in one line, a directory of another format version,
and a dataset or recording whose gear pair, sampling rate or channels differ
from the model's.
"""

from __future__ import annotations

import hashlib
import json
import math
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "CONFIG",
    "MODEL_FORMAT",
    "channel_sources",
    "check_dataset",
    "check_recording",
    "manifest_hash",
    "package_versions",
    "read_config",
    "write_config",
]

MODEL_FORMAT = 1
"""Version of the model-directory layout written and read here."""

CONFIG = "config.json"
_KIND = "gearspall-model"
# manifest keys that change while a dataset is written or re-opened, not its content
_VOLATILE = ("created", "updated", "status", "counts")


def manifest_hash(manifest: dict[str, Any]) -> str:
    """SHA-256 of a dataset manifest without its time stamps and status (hex)."""
    stable = {k: v for k, v in manifest.items() if k not in _VOLATILE}
    return hashlib.sha256(json.dumps(stable, sort_keys=True).encode()).hexdigest()


def package_versions(names: tuple[str, ...]) -> dict[str, str]:
    """Installed versions of ``gearspall`` and the named packages."""
    out = {}
    for name in ("gearspall", *names):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_config(directory: Path, config: dict[str, Any]) -> None:
    """Write ``config.json`` (format stamp first, NaN as null)."""
    body = {"kind": _KIND, "format_version": MODEL_FORMAT, **config}
    text = json.dumps(_finite(body), indent=1, sort_keys=False, allow_nan=False)
    (directory / CONFIG).write_text(text + "\n", encoding="utf-8")


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_finite(x) for x in v]
    return v


def read_config(directory: str | Path) -> dict[str, Any]:
    """Read and check a model directory's config.

    Raises
    ------
    OSError
        No such directory or no ``config.json`` in it.
    ValueError
        Not a gearspall model, or one of another format version.
    """
    d = Path(directory)
    if not d.is_dir():
        raise OSError(f"no such model directory: {d}")
    path = d / CONFIG
    if not path.is_file():
        raise OSError(f"{d} is not a gearspall model directory (no {CONFIG})")
    try:
        cfg = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON ({exc})") from None
    if not isinstance(cfg, dict) or cfg.get("kind") != _KIND:
        raise ValueError(f"{path} is not a gearspall model config")
    version = cfg.get("format_version")
    if version != MODEL_FORMAT:
        made_by = cfg.get("versions", {}).get("gearspall", "?")
        raise ValueError(
            f"{d} holds a model of format {version!r} (gearspall {made_by}); this "
            f"gearspall reads format {MODEL_FORMAT}: retrain it with gearspall train"
        )
    return cfg


def channel_sources(config: dict[str, Any]) -> list[str]:
    """Return the simulator's names of the model channels (``ax_p``, ...).

    A recording written by ``gearspall simulate`` names its channels so; either
    name is accepted.
    """
    return list(config.get("channel_sources") or config["channels"])


def check_dataset(config: dict[str, Any], dataset: Any) -> None:
    """Refuse a dataset whose gear pair, fs or channels differ from the model's."""
    from synth.dataset import Plan

    pair = Plan.from_dict(dataset.manifest["plan"]).gear_pair()
    _compare(
        config,
        teeth=(pair.z_pinion, pair.z_gear),
        fs=float(dataset.fs),
        channels=tuple(dataset.channels),
        what=f"dataset {dataset.url}",
    )


def check_recording(
    config: dict[str, Any],
    *,
    teeth: tuple[int, int],
    fs: float,
    channels: tuple[str, ...],
) -> None:
    """Refuse a recording whose gear pair, fs or channels differ from the model's."""
    _compare(config, teeth=teeth, fs=fs, channels=channels, what="the recording")


def _compare(
    config: dict[str, Any],
    *,
    teeth: tuple[int, int | None],
    fs: float,
    channels: tuple[str, ...],
    what: str,
) -> None:
    want_teeth = tuple(config["gear_pair"]["teeth"])
    if teeth[1] is None:  # the gear count not given: the model needs it
        raise ValueError(
            f"the model was trained for a {want_teeth[0]}/{want_teeth[1]}-tooth "
            f"pair; give both counts (--teeth {want_teeth[0]} {want_teeth[1]})"
        )
    if tuple(teeth) != want_teeth:
        raise ValueError(
            f"the model was trained for a {want_teeth[0]}/{want_teeth[1]}-tooth pair; "
            f"{what} is of a {teeth[0]}/{teeth[1]}-tooth pair"
        )
    want_fs = float(config["fs_hz"])
    if not math.isclose(fs, want_fs, rel_tol=1e-6):
        raise ValueError(
            f"the model was trained at fs {want_fs:g} Hz; {what} is sampled at "
            f"{fs:g} Hz (resample it, or train a model at that rate)"
        )
    missing = [
        c
        for c, src in zip(config["channels"], channel_sources(config), strict=True)
        if c not in channels and src not in channels
    ]
    if missing:
        raise ValueError(
            f"the model reads channels {', '.join(config['channels'])}; {what} lacks "
            f"{', '.join(missing)}"
        )
