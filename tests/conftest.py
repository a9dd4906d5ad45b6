"""Test-run settings that make the suite safe to run in parallel (pytest-xdist).

pyproject.toml runs the suite on two worker processes (``-n 2 --dist
loadgroup``). Two things here keep the workers from stepping on each other:

* numba's on-disk cache (``cache=True`` kernels of ``synth._kernels``). Its
  save writes the index, then the data file, each by atomic rename, but the
  pair is not atomic: two processes compiling the same kernel for different
  signatures at once can leave an index entry naming the other's machine
  code. Each worker therefore gets its own cache directory (kept between runs
  under ``.pytest_cache``, so a second run loads instead of compiling). The
  dataset generator's worker processes and the CLI subprocesses inherit it.
* module-scoped fixtures (a simulated rig, a generated dataset, trained
  models). Under ``--dist load`` the tests of one module would be split across
  workers and each worker would build the fixture again; the tests of a module
  that uses one are put in one xdist group, so the fixture is built once.
  Modules without one are spread test by test.
"""

import os
from pathlib import Path

import pytest

_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER and "NUMBA_CACHE_DIR" not in os.environ:
    # before anything imports numba (it reads the variable on import)
    _root = Path(__file__).resolve().parent.parent
    os.environ["NUMBA_CACHE_DIR"] = str(_root / ".pytest_cache" / "numba" / _WORKER)

_SHARED_SCOPES = {"module", "package", "class"}


def pytest_collection_modifyitems(config, items):
    """Group the tests of each module that builds a module-scoped fixture."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:  # doctests
            continue
        for defs in info.name2fixturedefs.values():
            if any(d.scope in _SHARED_SCOPES for d in defs):
                item.add_marker(pytest.mark.xdist_group(item.path.stem))
                break
