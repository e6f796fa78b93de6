"""Every notebook runs top to bottom in a real Jupyter kernel, from another folder.

Each notebook is copied to a temporary folder and executed there with nbclient
and ipykernel (the [test] extra), with ``MPLBACKEND`` removed so that the kernel
uses the inline backend a student's Jupyter gives: a plot function that chose
a backend itself, or a figure returned bare, would show nothing, and the test
sees that.  Cells tagged ``figure`` must have a PNG output; every cell that
plots must carry the tag; cells tagged ``ngspice`` may skip their figure when
ngspice is not installed (and must not when ``REQUIRE_NGSPICE=1``).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
PLOTTING = re.compile(r"\bplt\.|\bdraw\(|\bplot_\w+\(|fit_figure\(")
EXPECTED = {"kelvin_maxwell.ipynb", "paper_figures.ipynb", "exercises.ipynb",
            "exercises_solutions.ipynb",
            "materials.ipynb", "pump_cards.ipynb"}


def _tags(cell) -> set[str]:
    return set(cell.get("metadata", {}).get("tags", []))


def _has_png(cell) -> bool:
    return any("image/png" in out.get("data", {}) for out in cell.get("outputs", []))


def test_the_notebooks_are_there():
    assert {p.name for p in NOTEBOOKS.glob("*.ipynb")} >= EXPECTED


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
@pytest.mark.slow
def test_notebook_runs_in_a_kernel_and_shows_its_figures(path, tmp_path, monkeypatch):
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own (inline) backend
    copy = tmp_path / path.name
    shutil.copy(path, copy)
    nb = nbformat.read(copy, as_version=4)
    for cell in nb.cells:  # a stale output must not pass for a fresh one
        if cell.cell_type == "code":
            cell.outputs = []
    client = NotebookClient(nb, timeout=240, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    have_ngspice = shutil.which("ngspice") is not None
    if os.environ.get("REQUIRE_NGSPICE") == "1":
        assert have_ngspice, "REQUIRE_NGSPICE=1 but ngspice is not installed"
    figures = 0
    for number, cell in enumerate(nb.cells, start=1):
        if cell.cell_type != "code":
            continue
        tags = _tags(cell)
        if PLOTTING.search(cell.source):
            assert "figure" in tags, f"{path.name} cell {number} plots but is not tagged figure"
        if "figure" not in tags:
            continue
        if "ngspice" in tags and not have_ngspice:
            continue
        assert _has_png(cell), f"{path.name} cell {number} shows no figure"
        figures += 1
    assert figures >= 1
    assert not list(tmp_path.glob("*.png"))  # nothing written next to the notebook unasked


def test_running_the_exercises_prints_no_solution():
    """The solutions live in their own notebook; the exercises only check answers."""
    nb = nbformat.read(NOTEBOOKS / "exercises.ipynb", as_version=4)
    assert not [c for c in nb.cells if "solution" in _tags(c)]
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert code.count("check(") == 3 and "sp.solve" not in code and "by_hand" not in code
    solutions = nbformat.read(NOTEBOOKS / "exercises_solutions.ipynb", as_version=4)
    assert len([c for c in solutions.cells if "solution" in _tags(c)]) == 3
