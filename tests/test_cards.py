"""Reading dynamometer cards: formats, units, the closing convention, bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.errors import NetlistError
from ve_circuits.wells.cards import Card, CardError, parse_card, read_card, write_card

CARDS = Path(__file__).resolve().parent.parent / "netlists" / "data" / "cards"
IN, LBF = 0.0254, 4.4482216152605


def rows(n: int = 20, *, time: bool = True, dt: float = 0.5) -> list[str]:
    out = []
    for k in range(n):
        x = 50 - 50 * math.cos(2 * math.pi * k / n)
        f = 9000 + 1000 * math.sin(2 * math.pi * k / n)
        out.append(f"{k * dt:g},{x:.9f},{f:.6f}" if time else f"{k},{x:.9f},{f:.6f}")
    return out


def card_text(body: list[str], header: str = "t,position,load",
              meta: str = "# units: position=in, load=lbf\n") -> str:
    return meta + header + "\n" + "\n".join(body) + "\n"


def test_time_column_in_inches_and_pounds():
    card = parse_card(card_text(rows()), source="a.csv")
    assert isinstance(card, Card)
    assert card.n_samples == 20 and card.closed_by_reader
    assert card.period == pytest.approx(10.0)  # 19 steps of 0.5 s + one more step
    assert card.t[-1] == card.period and card.load[-1] == card.load[0]
    assert card.stroke == pytest.approx(100 * IN)
    assert card.load.max() == pytest.approx(10000 * LBF, rel=1e-3)
    assert card.position_unit == "in" and card.load_unit == "lbf"


def test_spm_sets_the_period_and_a_closed_file_is_kept():
    body = rows()
    body.append(f"10,{body[0].split(',', 1)[1]}")  # the file closes itself at t0 + T
    card = parse_card(card_text(body, meta="# units: position=in, load=lbf\n# spm: 6\n"))
    assert not card.closed_by_reader and card.n_samples == 20 and card.period == 10.0


def test_sample_index_with_spm_option_and_units_in_column_names():
    text = "i,pos [mm],force (kN)\n" + "\n".join(rows(time=False)) + "\n"
    card = parse_card(text, spm=3.0)
    assert card.period == 20.0 and card.t[1] == pytest.approx(1.0)
    assert card.stroke == pytest.approx(0.1)
    assert card.load.max() == pytest.approx(1e7, rel=1e-3)


def test_options_supply_units_but_may_not_contradict_the_file():
    card = parse_card(card_text(rows(), meta=""), position_unit="m", load_unit="N")
    assert card.stroke == pytest.approx(100.0)
    with pytest.raises(CardError, match="declares position in in but m was given"):
        parse_card(card_text(rows()), position_unit="m")


def test_write_then_read_round_trip(tmp_path):
    t = np.arange(30) / 3.0
    x = 1.27 * (1 - np.cos(2 * np.pi * t / 10.0))
    f = 40000 + 5000 * np.sin(2 * np.pi * t / 10.0)
    write_card(tmp_path / "c.csv", t, x, f, spm=6.0, notes=("made in a test",))
    card = read_card(tmp_path / "c.csv")
    assert card.notes == ("made in a test",)
    np.testing.assert_allclose(card.position[:-1], x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(card.load[:-1], f, rtol=1e-9)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        (card_text([*rows()[:5], "2.5,1,2,3", *rows()[6:]]), 8, "4 fields, the header has 3"),
        (card_text([*rows()[:3], "0.5,1,9000", *rows()[4:]]), 6, "does not increase"),
        (card_text([*rows()[:4], "2,nan,9000", *rows()[5:]]), 7, "not finite"),
        (card_text([*rows()[:4], "2,abc,9000", *rows()[5:]]), 7, "is not a number"),
        (card_text(rows(8)), 10, "8 samples; a card needs at least 16"),
        (card_text([f"{k / 2},3.0,{9000 + k}" for k in range(20)]), 3, "no stroke"),
        (card_text(rows(), header="t,position,torque"), 2, "unknown column 'torque'"),
        (card_text(rows(), header="t,position"), 2, "4 fields|no load column"),
        (card_text(rows(), meta=""), 1, "position unit is not declared"),
        (card_text(rows(), meta="# units: position=furlong, load=lbf\n"), 1, "unknown position"),
        (card_text(rows(time=False), header="index,position,load"), 2, "needs the strokes"),
        (card_text(rows(), meta="# units: position=in, load=lbf\n# spm: 60\n"), 7,
         "longer than one stroke"),
        (card_text(rows()).replace("t,position,load\n", ""), 2, "numbers, not column names"),
    ],
)
def test_bad_cards_name_the_row(text, line, message):
    with pytest.raises(CardError, match=message) as info:
        parse_card(text, source="bad.csv")
    err = info.value
    assert isinstance(err, NetlistError) and isinstance(err, ValueError)
    assert err.source == "bad.csv"
    if err.line is not None:
        assert err.line == line, str(err)
    assert str(err).startswith("bad.csv")


def test_not_a_card_at_all(tmp_path):
    (tmp_path / "empty.csv").write_text("# nothing here\n")
    with pytest.raises(CardError, match="not a card"):
        read_card(tmp_path / "empty.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(CardError, match="not UTF-8"):
        read_card(tmp_path / "bin.csv")
    with pytest.raises(CardError, match="cannot read"):
        read_card(tmp_path / "missing.csv")


def test_shipped_cards_read():
    for name in ("rodstring_20seg.csv", "kelvin_known.csv"):
        card = read_card(CARDS / name)
        assert card.spm == pytest.approx(6.4) and card.n_samples == 282
        assert card.closed_by_reader  # 282 samples at 30/s, T = 9.375 s: closed at t0 + T
        assert 95 * IN < card.stroke < 105 * IN
        assert card.load.min() > 5000 * LBF and card.load.max() < 13500 * LBF
