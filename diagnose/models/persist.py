"""Model files that cannot run code when loaded, written byte for byte reproducibly.

* **scikit-learn** pipelines are written with skops [1]_ (a zip of a JSON
  schema and ``.npy`` arrays). Loading never unpickles: skops rebuilds only
  types it trusts (scikit-learn's estimators, NumPy and SciPy containers) and
  the explicit list :data:`SKLEARN_TRUSTED`; a file naming any other type is
  refused before anything is built. skops names the arrays and references
  after ``id()`` of the objects and stamps the zip entries with the time, so
  :func:`save_sklearn` renumbers them in order of appearance and writes the
  zip with a fixed date: the same model gives the same bytes.
* **torch** weights are written as safetensors [2]_: a JSON header and raw
  tensor bytes, with no code path to execute.

Both loaders first compare the file's SHA-256 with the one recorded in the
model's config, so a replaced file is refused even before it is parsed; and a
file that is not of the expected format (a pickle, say) fails the format's own
parser, which executes nothing.

References
----------
.. [1] skops, https://skops.readthedocs.io (``skops.io``: secure persistence).
.. [2] safetensors, https://huggingface.co/docs/safetensors.
"""

from __future__ import annotations

import hashlib
import io
import re
import zipfile
from pathlib import Path
from typing import Any

__all__ = [
    "SKLEARN_TRUSTED",
    "ModelFileError",
    "file_sha256",
    "load_sklearn",
    "load_torch",
    "save_sklearn",
    "save_torch",
]

SKLEARN_TRUSTED: tuple[str, ...] = (
    "diagnose.features.GearFeatures",
    "numpy.dtype",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
    "sklearn.tree._tree.Tree",
)
"""Types trusted beyond skops's defaults: our feature step, NumPy dtypes and the
tree structures of random forests and histogram gradient boosting (plain
arrays of nodes, no code)."""


class ModelFileError(ValueError):
    """A model file that is not what its config says (one-line message)."""


def file_sha256(data: bytes) -> str:
    """SHA-256 of some bytes (hex)."""
    return hashlib.sha256(data).hexdigest()


def _read_checked(path: Path, sha256: str) -> bytes:
    if not path.is_file():
        raise OSError(f"model file missing: {path}")
    data = path.read_bytes()
    if file_sha256(data) != sha256:
        raise ModelFileError(
            f"{path} is not the file this model saved (SHA-256 differs from "
            "config.json): refusing to load it"
        )
    return data


_REF = re.compile(r'("__id__": )(\d+)|"(\d+)\.npy"')


def _canonical_skops(data: bytes) -> bytes:
    """Renumber skops's id-based names in order of appearance; fixed zip dates."""
    src = zipfile.ZipFile(io.BytesIO(data))
    schema = src.read("schema.json").decode()
    mapping: dict[str, str] = {}

    def new(n: str) -> str:
        return mapping.setdefault(n, str(len(mapping) + 1))

    def sub(m: re.Match[str]) -> str:
        if m.group(2):
            return m.group(1) + new(m.group(2))
        return f'"{new(m.group(3))}.npy"'

    schema = _REF.sub(sub, schema)
    others = [n for n in src.namelist() if n != "schema.json"]
    if any(not n[:-4].isdigit() or not n.endswith(".npy") for n in others):
        raise RuntimeError(f"unexpected entries in a skops file: {others}")
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as z:
        entries = [("schema.json", schema.encode())]
        entries += sorted(
            ((f"{new(n[:-4])}.npy", src.read(n)) for n in others),
            key=lambda e: int(e[0][:-4]),
        )
        for name, body in entries:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, body)
    return out.getvalue()


def _skops_io() -> Any:
    """Import ``skops.io`` without importing torch.

    On import skops lists scikit-learn's estimators
    (``sklearn.utils.discovery.all_estimators``), which walks and imports every
    scikit-learn package, among them the torch adapter of the bundled
    array-API layer, and that imports torch (seconds, and against "torch loads
    only for a CNN"). A ``None`` entry in ``sys.modules`` makes that one
    import fail, which the walk skips; the estimator list is the same.
    """
    import sys

    if "skops.io" in sys.modules:
        return sys.modules["skops.io"]
    key = "sklearn.externals.array_api_compat.torch"
    blocked = key not in sys.modules
    if blocked:
        sys.modules[key] = None  # type: ignore[assignment]
    try:
        import skops.io as sio
    finally:
        if blocked and sys.modules.get(key, 0) is None:
            del sys.modules[key]
    return sio


def save_sklearn(obj: Any, path: Path) -> str:
    """Write a scikit-learn object with skops; return the file's SHA-256."""
    sio = _skops_io()

    data = _canonical_skops(sio.dumps(obj))
    path.write_bytes(data)
    return file_sha256(data)


def load_sklearn(path: Path, sha256: str) -> Any:
    """Load a skops file whose SHA-256 is ``sha256``, trusting only known types.

    Raises
    ------
    ModelFileError
        Hash mismatch, not a skops file, or a type outside the trusted set.
    """
    sio = _skops_io()

    data = _read_checked(path, sha256)
    if not zipfile.is_zipfile(io.BytesIO(data)):
        raise ModelFileError(f"{path} is not a skops file (not a zip archive)")
    try:
        untrusted = sorted(
            set(sio.get_untrusted_types(data=data)) - set(SKLEARN_TRUSTED)
        )
    except Exception as exc:  # a damaged schema
        raise ModelFileError(f"{path} is not a readable skops file ({exc})") from None
    if untrusted:
        raise ModelFileError(
            f"{path} names types this gearspall does not trust: {', '.join(untrusted)}"
        )
    return sio.loads(data, trusted=list(SKLEARN_TRUSTED))


def save_torch(state: dict[str, Any], path: Path) -> str:
    """Write torch tensors as safetensors; return the file's SHA-256."""
    from safetensors.torch import save

    data = save({k: v.detach().contiguous() for k, v in sorted(state.items())})
    path.write_bytes(data)
    return file_sha256(data)


def load_torch(path: Path, sha256: str) -> dict[str, Any]:
    """Load safetensors weights whose SHA-256 is ``sha256``.

    Raises
    ------
    ModelFileError
        Hash mismatch, or not a safetensors file.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load

    data = _read_checked(path, sha256)
    try:
        return dict(load(data))
    except (SafetensorError, ValueError, RuntimeError) as exc:
        raise ModelFileError(f"{path} is not a safetensors file ({exc})") from None
