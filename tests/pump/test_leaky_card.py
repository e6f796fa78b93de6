"""The shipped ``netlists/data/cards/leaky.csv`` and its rods are what their generator
(``make_leaky_card.py``, the predict well of tests/pump/test_ejdamping.py) writes, and the
production and lift docs/wells.md's ``downhole --damping ej`` example takes are the ones it
prints (the example itself is run by tests/teaching/test_doc_consoles.py)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CARDS = ROOT / "netlists" / "data" / "cards"


def _generator():
    spec = importlib.util.spec_from_file_location("make_leaky_card", CARDS / "make_leaky_card.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _numbers(text: str) -> np.ndarray:
    rows = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    assert rows[0] == "t,position,load"
    return np.array([[float(c) for c in ln.split(",")] for ln in rows[1:]])


def test_the_shipped_leaky_card_is_what_its_generator_writes():
    card, rods, production, lift = _generator().make()
    shipped = _numbers((CARDS / "leaky.csv").read_text(encoding="utf-8"))
    made = _numbers(card)
    assert shipped.shape == made.shape == (1000, 3)
    scale = np.abs(made).max(axis=0)
    assert np.all(np.abs(shipped - made) <= 1e-7 * scale)  # 9 digits written, rounding apart
    assert (ROOT / "netlists" / "data" / "rods" / "leaky.toml").read_text(encoding="utf-8") == rods
    # the example's --production and --pump-depth are these, rounded
    text = " ".join((ROOT / "docs" / "wells.md").read_text(encoding="utf-8").split())
    found = re.search(r"downhole netlists/data/cards/leaky\.csv .*?--production (\d+) "
                      r"--pump-depth (\d+)", text)
    assert found, "docs/wells.md: the leaky.csv example is gone or changed: update this test"
    assert int(found.group(1)) == round(production)
    assert abs(int(found.group(2)) - lift) < 2  # ft: the lift rounded to the nearest 10 ft
    assert re.search(rf"prints the production, {round(production)} bbl/d, and the net lift, "
                     rf"{int(found.group(2)):,} ft", text)
