"""Every notebook executes top to bottom (nbclient), on small parameters (EASDST_NB_QUICK=1)."""

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes_without_error(path, monkeypatch):
    monkeypatch.setenv("EASDST_NB_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors


def test_there_are_three_notebooks():
    names = {p.name for p in NOTEBOOKS}
    assert {
        "01-instance.ipynb",
        "02-heuristics-vs-exact.ipynb",
        "03-paper-reproduction.ipynb",
    } <= names
    assert os.path.exists(Path(__file__).parents[1] / "notebooks" / "build.py")
