"""Hostile options of ``predict`` and ``leakage`` (issue 19): NaN, inf, 1e+-300, a wrong
unit, sizes past their budget and values no pump has are exit 2 naming the option, and no
NaN or inf is ever printed as a result."""

from __future__ import annotations

import pytest

LEAK = ["leakage", "--plunger", "1.75in", "--clearance", "0.003in", "--length", "48in",
        "--dp", "2500psi", "--viscosity", "1cP"]


def _with(args: list[str], option: str, value: str) -> list[str]:
    out = list(args)
    out[out.index(option) + 1] = value
    return out


LEAK_CASES = [
    ("--clearance", "1e-250in", "clearance"),
    ("--clearance", "1e300in", "clearance"),
    ("--viscosity", "1e-300cP", "viscosity"),
    ("--viscosity", "1e300cP", "viscosity"),
    ("--plunger", "nan", "--plunger"),
    ("--dp", "infpsi", "--dp"),
    ("--viscosity", "1kg", "viscosity"),  # a wrong unit
]


def test_leakage_refuses_values_no_pump_has(cli_batch, h):
    # every case in one capped child (the start-up paid once)
    runs = cli_batch([[*_with(LEAK, option, value), "--spm", "6", "--stroke", "100in"]
                      for option, value, _ in LEAK_CASES])
    for (option, value, says), done in zip(LEAK_CASES, runs, strict=True):
        assert done.status == 2, (option, value, done.err)
        h.refused(done, says)


@pytest.mark.parametrize("density", ["0kg/m3", "-5kg/m3", "1e300kg/m3"])
def test_leakage_refuses_a_density_no_fluid_has(density, cli, h):
    h.refused(cli(*LEAK, f"--density={density}"), "density")


def test_leakage_prints_finite_numbers_at_its_edges(cli):
    done = cli(*_with(LEAK, "--clearance", "1e-5in"), "--spm", "6", "--stroke", "100in")
    assert done.status == 0, done.err
    for stream in (done.out, done.err):
        assert "nan" not in stream.lower() and " inf" not in stream.lower(), stream


PREDICT_CASES = [
    (["--steps", "2000000"], ["2,000,000", "budget", "--steps"]),
    (["--segments", "3000"], ["3,000", "budget", "--segments"]),
    (["--intake=-1000psi"], ["intake", "vacuum"]),
    (["--stroke", "nan"], ["--stroke"]),
    (["--spm", "1e-300"], ["spm"]),
    (["--spm", "1e300"], ["spm"]),
    (["--stroke", "100furlong"], ["--stroke"]),
]


def test_predict_refuses_before_the_work(cli_batch, h):
    # every case in one capped child (the start-up paid once): each is refused before the
    # work, so the batch stays well inside the child's CPU cap
    runs = cli_batch([["predict", *args] for args, _ in PREDICT_CASES])
    for (args, says), done in zip(PREDICT_CASES, runs, strict=True):
        assert done.status == 2, (args, done.err)
        h.refused(done, *says)


def test_predict_honours_its_time_limit(cli, h):
    # stopped at the limit, or, if the start-up ate most of the 0.5 s, priced from its first
    # steps (it would take about ...) and refused before it runs on
    done = cli("predict", "--steps", "200000", "--time-limit", "0.5")
    h.refused(done, "--time-limit")
    assert "within 0.5 s" in done.err or "would take about" in done.err, done.err
