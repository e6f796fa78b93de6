"""Reading dynamometer cards: formats, units, the closing convention, bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.errors import NetlistError
from ve_circuits.wells.cards import (
    Card,
    CardError,
    card_files,
    parse_card,
    read_card,
    write_card,
)

CARDS = Path(__file__).resolve().parents[2] / "netlists" / "data" / "cards"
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
        (card_text(rows(), meta="# units: position=furlong, load=lbf\n"), 1, "unknown position"),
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


def test_units_and_spm_not_given_are_assumed_and_said():
    card = parse_card(card_text(rows(), meta=""))
    assert card.position_unit == "in" and card.load_unit == "lbf"
    assert card.stroke == pytest.approx(100 * IN)
    assert card.assumptions == ("no position unit given: assumed in",
                                "no load unit given: assumed lbf")
    assert card.spm_known  # the time column gives the period
    # no time and no spm: the period is unknown, refused (no silent 10 SPM)
    with pytest.raises(CardError, match="no strokes per minute") as err:
        parse_card(card_text(rows(time=False), header="index,position,load"))
    assert "--spm" in str(err.value)
    index = parse_card(card_text(rows(time=False), header="index,position,load"), spm=10.0)
    assert index.spm_known and index.period == pytest.approx(6.0)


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


# ---------------------------------------------------------------------------
# cards as they come from the field
# ---------------------------------------------------------------------------

FORMATS = CARDS / "formats"
KGF, DAN = 9.80665, 10.0


def test_every_format_holds_the_same_card():
    """The simulated crank card exported by make_formats.py reads back the same in
    CSV, semicolon/decimal-comma, whitespace, JSON and MAT (to the rounding written)."""
    ref = read_card(CARDS / "rodstring_20seg.csv")
    for name in ("crank_card.csv", "crank_card_semicolon.csv", "crank_card_whitespace.txt",
                 "crank_card.json", "crank_card.mat"):
        card = read_card(FORMATS / name)
        assert card.n_samples == 282, name
        np.testing.assert_allclose(card.position[:-1], ref.position[:-1], atol=1e-6, rtol=0)
        np.testing.assert_allclose(card.load[:-1], ref.load[:-1], atol=0.05, rtol=0)
        np.testing.assert_allclose(card.t[:-1], ref.t[:-1], atol=1e-6)
    assert read_card(FORMATS / "crank_card_semicolon.csv").load_unit == "kgf"
    assert read_card(FORMATS / "crank_card_whitespace.txt").load_unit == "daN"
    mat = read_card(FORMATS / "crank_card.mat")
    assert mat.assumptions == ("no position unit given: assumed in",
                               "no load unit given: assumed lbf")
    assert read_card(FORMATS / "crank_card.mat", position_unit="in",
                     load_unit="lbf").assumptions == ()


def crank_x(phase: np.ndarray, radius: float = 50.0, ratio: float = 0.3) -> np.ndarray:
    """Slider crank written out by hand: R (1 - cos th) + L (1 - sqrt(1 - (R/L sin th)^2))."""
    th = 2 * np.pi * phase
    rod = radius / ratio
    return radius * (1 - np.cos(th)) + rod * (1 - np.sqrt(1 - (ratio * np.sin(th)) ** 2))


def test_a_card_sampled_by_position_gets_time_from_the_stated_kinematics(tmp_path):
    ref = read_card(CARDS / "rodstring_20seg.csv")
    errors = {}
    for kin in ("crank:50,0.3", None):
        card = read_card(FORMATS / "crank_by_position.csv", kinematics=kin)
        assert card.n_samples == 200 and card.period == pytest.approx(60 / 6.4)
        true_x = np.interp(card.t, ref.t, ref.position)  # the simulation's position then
        errors[kin] = float(np.max(np.abs(true_x - card.position))) / IN
    assert errors["crank:50,0.3"] < 0.02  # the true motion: times right to interpolation
    assert errors[None] > 1.0  # harmonic is only an approximation of a crank
    default = read_card(FORMATS / "crank_by_position.csv")
    assert any("harmonic kinematics" in a and "(the default)" in a for a in default.assumptions)
    # the same crank motion given as a file of polished-rod position over one stroke
    ph = np.arange(400) / 400
    (tmp_path / "motion.csv").write_text("t,position\n" + "\n".join(
        f"{p * 9.375:.6f},{x:.8f}" for p, x in zip(ph, crank_x(ph), strict=True)) + "\n")
    by_file = read_card(FORMATS / "crank_by_position.csv", kinematics=str(tmp_path / "motion.csv"))
    crank = read_card(FORMATS / "crank_by_position.csv", kinematics="crank:50,0.3")
    np.testing.assert_allclose(by_file.t, crank.t, atol=2e-3)
    timed = read_card(FORMATS / "crank_card.csv", kinematics="harmonic")
    assert timed.assumptions == ("kinematics 'harmonic' not used: the card has a time column",)
    with pytest.raises(CardError, match="crank:R,ratio"):
        read_card(FORMATS / "crank_by_position.csv", kinematics="crank:50")


def test_headerless_files_need_the_column_order():
    with pytest.raises(CardError, match=r"--columns position,load") as info:
        read_card(FORMATS / "crank_headerless.txt")
    assert info.value.line == 3
    card = read_card(FORMATS / "crank_headerless.txt", columns="load,position")
    by_pos = read_card(FORMATS / "crank_by_position.csv")
    np.testing.assert_allclose(card.position, by_pos.position, atol=1e-8)
    np.testing.assert_allclose(card.load, by_pos.load, atol=1e-3)
    assert "no load unit given: assumed lbf" in card.assumptions


@pytest.mark.parametrize(("unit", "newtons"), [("kgf", KGF), ("lb", LBF), ("lbs", LBF),
                                                ("daN", DAN), ("tf", 1000 * KGF),
                                                ("klbf", 1000 * LBF), ("kN", 1000.0)])
def test_load_units(unit, newtons):
    card = parse_card(card_text(rows(), meta=f"# units: position=in, load={unit}\n"))
    assert card.load.max() == pytest.approx(10000 * newtons, rel=1e-3)
    assert card.assumptions == ()


def one_stroke(n: int = 40, *, strokes: int = 1, reverse: bool = False) -> list[str]:
    out = []
    for k in range(n):
        th = 2 * math.pi * strokes * k / n
        x, f = 50 - 50 * math.cos(th), 9000 + 1000 * math.sin(th)
        out.append((k, x, f))
    if reverse:
        out = [(k, x, f) for k, (_, x, f) in enumerate(out[::-1])]
    return [f"{k * 0.25:g},{x:.9f},{f:.6f}" for k, x, f in out]


def test_two_strokes_in_one_card_are_refused_at_the_second_stroke():
    text = card_text(one_stroke(40, strokes=2))
    with pytest.raises(CardError, match="the card is 2 strokes") as info:
        parse_card(text, source="two.csv")
    # rows start at line 3; the second rise through 75 % is sample 20 + 7 (1 - cos > 1.5)
    k = next(k for k in range(21, 40) if 0.5 - 0.5 * math.cos(4 * math.pi * k / 40) > 0.75)
    assert info.value.line == 3 + k
    assert parse_card(card_text(one_stroke(40))).n_samples == 40


def test_a_time_column_that_is_a_sample_index_is_refused():
    body = [f"{k},{row.split(',', 1)[1]}" for k, row in enumerate(one_stroke(40))]
    with pytest.raises(CardError, match="a sample index, not time"):
        parse_card(card_text(body, meta="# units: position=in, load=lbf\n# spm: 6\n"))
    with pytest.raises(CardError, match="a sample index, not seconds"):
        parse_card(card_text([f"{k},{row.split(',', 1)[1]}" for k, row in
                              enumerate(one_stroke(100))]))
    # the same samples in seconds (0.25 s apart, 10 s = 60/6) are fine
    ok = parse_card(card_text(one_stroke(40), meta="# units: position=in, load=lbf\n# spm: 6\n"))
    assert ok.period == 10.0


def test_a_loop_running_the_wrong_way_is_refused():
    with pytest.raises(CardError, match=r"load and position reversed or time reversed\?"):
        parse_card(card_text(one_stroke(40, reverse=True)))
    # F dx integrated by hand for x = 50 (1 - cos), F = 9000 + 1000 sin: 50 000 pi in lbf
    card = parse_card(card_text(one_stroke(400)))
    assert card.work == pytest.approx(50000 * math.pi * IN * LBF, rel=1e-3)


def test_a_gap_in_the_loop_is_refused():
    body = one_stroke(40)
    with pytest.raises(CardError, match="a gap in the loop") as info:
        parse_card(card_text(body[:10] + body[16:]))
    assert info.value.line == 3 + 9  # the last sample before the gap
    by_pos = (FORMATS / "crank_by_position.csv").read_text().splitlines()
    head = [ln for ln in by_pos if ln.startswith("#")] + ["position,load"]
    data = by_pos[len(head):]
    with pytest.raises(CardError, match="a gap in the loop"):
        parse_card("\n".join(head + data[:40] + data[80:]))
    assert parse_card("\n".join(head + data)).n_samples == 200


def test_json_and_mat_errors_name_what_is_wrong(tmp_path):
    import json

    import scipy.io

    good = {"position": [50 - 50 * math.cos(2 * math.pi * k / 20) for k in range(20)],
            "load": [9000 + 1000 * math.sin(2 * math.pi * k / 20) for k in range(20)],
            "spm": 6, "units": {"position": "in", "load": "lbf"}}
    (tmp_path / "ok.json").write_text(json.dumps(good))
    assert read_card(tmp_path / "ok.json").period == 10.0
    for change, message in ((("load", None), "no 'load' list"),
                            (("position", [1.0, "x"]), r"position\[1\] = 'x'"),
                            (("units", {"load": "stone"}), "unknown load unit")):
        bad = dict(good)
        key, value = change
        if value is None:
            del bad[key]
        else:
            bad[key] = value
        (tmp_path / "bad.json").write_text(json.dumps(bad))
        with pytest.raises(CardError, match=message):
            read_card(tmp_path / "bad.json")
    # an unknown key is ignored and said, never refused (field exports carry many)
    (tmp_path / "extra.json").write_text(json.dumps({**good, "colour": 1}))
    assert "keys not read (ignored): colour" in read_card(tmp_path / "extra.json").notes
    scipy.io.savemat(tmp_path / "bad.mat", {"X": np.arange(20.0)})
    with pytest.raises(CardError, match="no load vector"):
        read_card(tmp_path / "bad.mat")


def test_card_files_of_a_mixed_folder():
    names = [p.name for p in card_files(FORMATS)]
    assert names == sorted(["crank_by_position.csv", "crank_card.csv", "crank_card.json",
                            "crank_card.mat", "crank_card_semicolon.csv",
                            "crank_card_whitespace.txt", "crank_headerless.txt"])


def test_sizes_are_bounded_before_they_are_spent(tmp_path, monkeypatch):
    import ve_circuits.wells.cards as cards

    monkeypatch.setattr(cards, "MAX_CARD_BYTES", 1000)
    (tmp_path / "big.csv").write_text(card_text(one_stroke(100)))
    with pytest.raises(CardError, match="larger than a card can be"):
        read_card(tmp_path / "big.csv")
    monkeypatch.setattr(cards, "MAX_SAMPLES", 50)
    with pytest.raises(CardError, match="100 samples; one stroke is at most 50") as info:
        parse_card(card_text(one_stroke(100)))
    assert info.value.line == 3 + 50
    assert parse_card(card_text(one_stroke(40))).n_samples == 40


def test_a_card_sampled_unevenly_in_position_gets_the_same_times():
    """Keep a random two thirds of the 200 samples (uneven in position): with the crank
    kinematics each kept sample gets the time it had in the even card."""
    lines = (FORMATS / "crank_by_position.csv").read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")] + ["position,load"]
    data = lines[len(head):]
    rng = np.random.default_rng(8)
    keep = sorted({0, 100, *rng.choice(len(data), size=130, replace=False).tolist()})
    even = parse_card("\n".join(head + data), kinematics="crank:50,0.3")
    uneven = parse_card("\n".join(head + [data[i] for i in keep]), kinematics="crank:50,0.3")
    assert uneven.n_samples == len(keep)
    # the even card starts at its bottom sample (row 0): kept rows keep their times
    np.testing.assert_allclose(uneven.t[:-1], even.t[:-1][keep], atol=1e-9)


def test_a_columns_option_on_a_file_with_a_header_is_checked_and_said_unused():
    # the header decides; a typo in the option is still refused, and a sound one is said
    # unused rather than silently dropped (before: --columns nan ran with exit 0)
    card_path = FORMATS.parent / "rodstring_20seg.csv"
    plain = read_card(card_path)
    with pytest.raises(CardError, match="cannot read 'nan'"):
        read_card(card_path, columns="nan")
    swapped = read_card(card_path, columns="load,position")  # the header's order wins
    assert swapped.load.tolist() == plain.load.tolist()
    assert swapped.position.tolist() == plain.position.tolist()
    assert any("columns 'load,position' not used: the file's header names its columns" in a
               for a in swapped.assumptions)
    assert not any("not used" in a for a in plain.assumptions)


def test_a_kinematics_option_on_a_timed_card_is_checked_and_said_unused():
    # the time column decides; a kinematics that is not one is refused all the same
    # (before: --kinematics nan was said 'not used' and the run went on)
    card_path = FORMATS.parent / "rodstring_20seg.csv"
    with pytest.raises(CardError):
        read_card(card_path, kinematics="nan")
    card = read_card(card_path, kinematics="harmonic")
    assert any("kinematics 'harmonic' not used: the card has a time column" in a
               for a in card.assumptions)
