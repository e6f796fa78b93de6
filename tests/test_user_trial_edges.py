"""Round-10 user trial: the edges a user hits, each found by running the product.

Each test reproduces what a user did (command line as a user types it, or the
file a field export or an instrument writes) and checks the outcome against a
value worked out here by hand, never one taken from the code under test.
"""

from __future__ import annotations

import errno
import tempfile
from pathlib import Path

import pytest

from ve_circuits.cli.app import main

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = ROOT / "netlists"
CARD = NETLISTS / "data" / "cards" / "rodstring_20seg.csv"
RODS = NETLISTS / "data" / "rods" / "rodstring_20seg.toml"


# ---- an output folder that cannot take the file (full disk) ------------------------------

def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("argv", [
    ["predict", "--segments", "4", "--steps", "200", "--plot", "{out}/p.png"],
    ["draw", str(NETLISTS / "kelvin.net"), "-o", "{out}/k.png"],
    ["fit-material", str(NETLISTS / "materials" / "dma_sls.csv"), "--model", "zener",
     "--plot", "{out}/d.png"],
    ["downhole", str(CARD), "--rods", str(RODS), "--damping", "viscous:c=0.4",
     "--harmonics", "5", "--plot", "{out}/dh.png"],
], ids=["predict", "draw", "fit-material", "downhole"])
def test_a_full_disk_is_cannot_write_exit_2_and_leaves_no_file(argv, tmp_path, monkeypatch,
                                                              capsys):
    # before: predict, draw, fit-material and downhole made their temporary file
    # outside their try, so the OSError was an 'internal error' (exit 1)
    monkeypatch.setattr(tempfile, "mkstemp", _full_disk)
    status = main([a.format(out=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert "cannot write" in err and "No space left on device" in err
    assert "internal error" not in err
    assert list(tmp_path.iterdir()) == []


def test_the_demo_figures_folder_that_cannot_be_made_is_named(tmp_path):
    from ve_circuits.errors import AnalysisError
    from ve_circuits.figures import prepare_folder

    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    with pytest.raises(AnalysisError, match=r"cannot make the folder .*afile/demo"):
        prepare_folder(blocker / "demo")
