"""Hostile card files for every command that reads one (downhole, fit-rods, fit): exit 2
naming the card (or the kinematics file, when that is at fault), no traceback, no hang."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

HEAD = "# units: time=s, position=in, load=lbf\n# spm: 6.4\nt,position,load\n"
DAMP = ["--damping", "viscous:c=0.1"]


def _rows(n: int = 64, *, load=lambda p: 8000 + 1000 * math.sin(p)) -> str:
    period = 60 / 6.4
    out = []
    for i in range(n):
        t = i * period / n
        p = 2 * math.pi * t / period
        out.append(f"{t:.6f},{50 - 50 * math.cos(p):.6f},{load(p)!r}")
    return "\n".join(out) + "\n"


def _json(**fields) -> str:
    base = {"position": [50 - 50 * math.cos(2 * math.pi * i / 40) for i in range(40)],
            "load": [8000 + 1000 * math.sin(2 * math.pi * i / 40) for i in range(40)],
            "spm": 6.4, "units": {"position": "in", "load": "lbf"}}
    base.update(fields)
    return json.dumps(base)


BAD_CARDS = {
    "empty.csv": ("", "no header and no data"),
    "binary.csv": (bytes(range(256)) * 8, "UTF-8"),
    "nan.csv": (HEAD + _rows(40).replace("8000.0", "nan", 1) + "0,nan,1\n", "not finite"),
    "inf.csv": (HEAD + "0,1,inf\n" + _rows(40), "not finite"),
    "field past the csv limit.csv": (HEAD + '"' + "1" * 200_000 + '",1,2\n' + _rows(40),
                                     "fields"),
    "deep.json": ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    "notes a number.json": (_json(notes=5), "notes"),
    "notes null.json": (_json(notes=None), "notes"),
    "integer beyond float.json": (_json(load=[10**400] * 40), "not a finite number"),
    "huge spm.json": (_json(spm=1e300), "spm"),
    "spm a huge integer.json": (_json(spm=10**400), "spm"),
    "wrong unit.csv": (HEAD.replace("load=lbf", "load=furlong") + _rows(40), "furlong"),
}


def _reader(kind: str, card: str, h) -> list[str]:
    return {"downhole": ["downhole", card, "--rods", h.RODS, *DAMP],
            "fit-rods": ["fit-rods", card, "--rods", h.RODS, "--model", "viscous"],
            "fit": ["fit", h.ROOT / "netlists" / "kelvin.net", "--card", card, "--fit", "k"],
            }[kind]


def test_downhole_refuses_a_bad_card(cli_batch, put, h):
    # every bad card in one child (the start-up paid once), each named in its refusal
    names = sorted(BAD_CARDS)
    cases = [_reader("downhole", put(name, BAD_CARDS[name][0]).name, h) for name in names]
    for name, done in zip(names, cli_batch(cases), strict=True):
        h.refused(done, name, BAD_CARDS[name][1])


@pytest.mark.parametrize("name", ["deep.json", "field past the csv limit.csv"])
@pytest.mark.parametrize("kind", ["fit-rods", "fit"])
def test_every_other_reader_refuses_a_bad_card(kind, name, cli, put, h):
    content, message = BAD_CARDS[name]
    card = put(name, content)
    h.refused(cli(*_reader(kind, card.name, h)), name, message)


def _mat(put, name: str, **variables) -> str:
    import io

    import scipy.io

    buffer = io.BytesIO()
    scipy.io.savemat(buffer, variables)
    return put(name, buffer.getvalue()).name


X = 50 - 50 * np.cos(np.linspace(0, 2 * np.pi, 40, endpoint=False))
F = 8000 + 1000 * np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))


@pytest.mark.parametrize(("case", "variables", "message"), [
    ("complex", {"X": X + 1j, "F": F, "spm": 6.4}, "complex"),
    ("spm a string", {"X": X, "F": F, "spm": "fast"}, "spm"),
    ("spm empty", {"X": X, "F": F, "spm": np.array([])}, "spm"),
    ("two spm", {"X": X, "F": F, "spm": np.array([6.4, 7.0])}, "spm"),
    ("x and X", {"X": X, "x": X[::-1], "F": F, "spm": 6.4}, "case"),
])
def test_a_mat_card_that_is_not_one_card_is_refused(case, variables, message, cli, put, h):
    card = _mat(put, "card.mat", **variables)
    done = cli("downhole", card, "--rods", h.RODS, *DAMP, "--position-unit", "in",
               "--load-unit", "lbf")
    h.refused(done, "card.mat", message)


def _by_position(put) -> str:
    """A card sampled by position (no time column): it needs the kinematics."""
    text = "# units: position=in, load=lbf\n# spm: 6.4\nposition,load\n" + "".join(
        f"{50 - 50 * math.cos(2 * math.pi * i / 64):.6f},"
        f"{8000 + 1000 * math.sin(2 * math.pi * i / 64):.3f}\n" for i in range(64))
    return put("bypos.csv", text).name


@pytest.mark.parametrize(("rows", "message"), [
    ([(i, 50 - 50 * math.cos(2 * math.pi * i / 32)) for i in range(32)][::-1],
     "time does not increase"),
    ([(i, 50 - 50 * math.cos(6 * math.pi * i / 32)) for i in range(32)], "turns"),
    ([(i, 7.0) for i in range(32)], "move"),
])
def test_a_bad_kinematics_file_is_named_not_the_card(rows, message, cli, put, h):
    card = _by_position(put)
    kin = put("kin.csv", "t,position\n" + "".join(f"{t},{x}\n" for t, x in rows))
    done = cli("downhole", card, "--rods", h.RODS, *DAMP, "--kinematics", kin.name)
    h.refused(done, "kin.csv", message)
    assert "bypos.csv: error" not in done.err


def test_loads_near_1e300_are_refused_or_finite(cli, put, h):
    card = put("c300.csv", HEAD + _rows(64, load=lambda p: 1e300 * (1 + 0.1 * math.sin(p))))
    for args in (_reader("downhole", card.name, h), _reader("fit-rods", card.name, h)):
        done = cli(*args)
        h.refused(done, "c300.csv")
        h.finite_output(done)


def test_harmonics_are_priced_before_the_transform(cli, put, h):
    card = put("long.csv", HEAD + _rows(20_000))
    done = cli("downhole", card.name, "--rods", h.RODS, *DAMP, "--harmonics", "9000")
    h.refused(done, "9,000", "budget", "--harmonics")
    done = cli("fit-rods", card.name, "--rods", h.RODS, "--harmonics", "9000")
    h.refused(done, "9,000", "budget", "--harmonics")


@pytest.mark.parametrize("args", [["--starts", "100000"], ["--seed", "-1"]])
def test_fit_options_past_their_budget_or_domain(args, cli, h):
    done = cli("fit", h.ROOT / "netlists" / "kelvin.net", "--card", h.CARD, "--fit", "k", *args)
    h.refused(done, args[0].lstrip("-") if args[0] == "--starts" else "--seed")


def test_fit_rods_starts_are_priced(cli, h):
    done = cli("fit-rods", h.CARD, "--rods", h.RODS, "--model", "viscous", "--starts", "100000")
    h.refused(done, "100,000", "--starts")


def test_one_file_for_two_outputs_is_refused(cli, h, tmp_path):
    done = cli("downhole", h.CARD, "--rods", h.RODS, *DAMP, "--csv", "x.png", "--plot",
               "x.png", "--force")
    h.refused(done, "x.png", "its own file")
    assert not (tmp_path / "x.png").exists()
