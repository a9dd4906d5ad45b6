"""Every notebook in notebooks/ runs top to bottom at its small settings.

Each ``notebooks/NN_*.py`` (percent format, notebooks/README.md) is converted
with jupytext and executed cell by cell in a fresh ``python3`` kernel by
nbclient, with ``GEARSPALL_NOTEBOOK_SIZE=small`` and the working directory
notebooks/; an error in any cell fails the test, naming the cell. The notebooks
write their files into a temporary directory, never into the repository.
"""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def test_the_five_notebooks_are_there():
    assert [p.stem[:2] for p in PATHS] == ["01", "02", "03", "04", "05"]


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.stem)
def test_notebook_runs_without_error(path, monkeypatch, tmp_path):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("GEARSPALL_NOTEBOOK_SIZE", "small")
    monkeypatch.setenv("GEARSPALL_NOTEBOOK_OUT", str(tmp_path))
    nb = jupytext.read(path)
    client = nbclient.NotebookClient(
        nb,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    client.execute()  # raises CellExecutionError (cell source and traceback)
    errors = [
        o
        for cell in nb.cells
        if cell.cell_type == "code"
        for o in cell.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
