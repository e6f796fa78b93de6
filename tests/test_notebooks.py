"""Every notebook's code cells run, in order, from the notebooks/ folder.

No Jupyter needed: the cells are plain Python read from the .ipynb JSON.  Lines
that are IPython-only (``%magic``, ``!shell``) would fail here on purpose.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib
import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"


@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebook_runs(path, monkeypatch):
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(NOTEBOOKS)
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    code = [c for c in cells if c["cell_type"] == "code"]
    assert code, f"{path.name} has no code cells"
    namespace: dict[str, object] = {"__name__": "__notebook__"}
    for number, cell in enumerate(code, start=1):
        source = "".join(cell["source"])
        exec(compile(source, f"{path.name}[cell {number}]", "exec"), namespace)
    plt.close("all")
    assert os.getcwd() == str(NOTEBOOKS)


def test_there_is_a_notebook():
    assert list(NOTEBOOKS.glob("*.ipynb"))
