"""notebooks/materials.ipynb runs in a real Jupyter kernel, from a temporary working folder.

Every cell tagged ``plot`` must show a figure (an ``image/png`` output), and every cell that
draws (calls a ``plots.`` function) must carry the tag, so a plot cannot silently vanish.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "materials.ipynb"


def test_materials_notebook_runs_in_a_kernel_and_shows_its_plots(tmp_path, monkeypatch):
    # The kernel inherits the environment: CI's MPLBACKEND=Agg would hide every figure.
    monkeypatch.delenv("MPLBACKEND", raising=False)
    monkeypatch.chdir(tmp_path)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    plot_cells = [c for c in code if "plot" in c.metadata.get("tags", [])]
    assert len(plot_cells) >= 5
    for number, cell in enumerate(code, start=1):
        errors = [o for o in cell.outputs if o.output_type == "error"]
        assert not errors, f"cell {number}: {errors}"
        draws = "plots." in cell.source
        assert draws == (cell in plot_cells), f"cell {number}: draws but is not tagged plot"
        if cell in plot_cells:
            images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
            assert images, f"plot cell {number} shows no image:\n{cell.source}"
    # its data files went to a temporary folder of its own, not the working folder
    assert not list(tmp_path.iterdir())
