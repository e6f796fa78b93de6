"""The bounds of a well's inputs (ve_circuits.wells.wellinputs): each at its edge is taken,
just past it refused naming the quantity; a field export's values are held to the same."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ve_circuits.errors import AnalysisError, VeCircuitsError
from ve_circuits.wells.wellinputs import check_plunger, check_well_inputs

FT, IN, PSI = 0.3048, 0.0254, 4.4482216152605 / 0.0254**2  # by definition
BBL_PER_DAY = 42 * 231 * IN**3 / 86400
FIELD = Path(__file__).resolve().parents[2] / "netlists" / "data" / "cards" / "field"

# (quantity, its lower and upper edges in SI, the name the refusal gives)
EDGES = [
    ("pump_depth", 10 * FT, 15_000.0, "pump depth"),  # the survey's deepest station, 15 km
    ("fluid_sg", 0.3, 2.5, "fluid specific gravity"),
    ("tubing_pressure", -101_325.0, 10_000 * PSI, "tubing pressure"),  # vacuum, gauge
    ("production", 0.1 * BBL_PER_DAY, 10_000 * BBL_PER_DAY, "production"),
    ("plunger_diameter", 0.1 * IN, 8 * IN, "plunger diameter"),
]


@pytest.mark.parametrize(("name", "low", "high", "says"), EDGES)
def test_each_bound_takes_its_edges_and_refuses_past_them(name, low, high, says):
    check_well_inputs(**{name: low})
    check_well_inputs(**{name: high})
    for bad in (low - abs(low) * 1e-6, high * (1 + 1e-6), 1e300, -1e300, float("nan")):
        with pytest.raises(AnalysisError, match=says):
            check_well_inputs(**{name: bad})


def test_the_plunger_in_metres_is_named_in_inches_and_millimetres():
    # 1.75 m read as a diameter: 1.75 / 0.0254 = 68.9 in, 1,750 mm
    with pytest.raises(AnalysisError, match=r"68\.9 in \(1,750 mm\)"):
        check_plunger(1.75)


@pytest.mark.parametrize(("key", "value", "says"), [
    (("Pump", "PlungerDiameter"), 1e300, "plunger diameter"),
    (("Pump", "PumpDepth"), 1e300, "pump depth"),
    (("TubingPressure",), 1e300, "tubing pressure"),
])
def test_a_field_export_past_a_bound_is_refused_naming_its_key(tmp_path, key, value, says):
    from ve_circuits.wells.cards import read_card

    data = json.loads((FIELD / "well_12a.json").read_text())
    (data[key[0]] if len(key) == 2 else data)[key[-1]] = value
    path = tmp_path / "card.json"
    path.write_text(json.dumps(data))
    with pytest.raises(VeCircuitsError, match=says) as err:
        read_card(path)
    assert ".".join(key) in str(err.value)


@pytest.mark.parametrize(("line", "bad", "says"), [
    ('plunger = "1.75in"', 'plunger = "1e300in"', r"\[pump\] plunger: plunger diameter"),
    ('tubing = "100psi"', 'tubing = "1e300psi"', r"\[pressures\] tubing: tubing pressure"),
    ('casing = "40psi"', 'casing = "-20psi"', r"\[pressures\] casing: casing pressure"),
    ('measured = "220bbl/d"', 'measured = "1e-300bbl/d"', r"\[production\] measured"),
])
def test_a_well_file_past_a_bound_is_refused_naming_its_key(tmp_path, line, bad, says):
    from ve_circuits.wells.wellfile import read_well

    wells = FIELD.parents[1] / "wells"
    text = (wells / "example.toml").read_text()
    assert line in text
    text = text.replace(line, bad).replace("../rods/", f"{(wells.parent / 'rods').as_posix()}/")
    path = tmp_path / "well.toml"
    path.write_text(text)
    with pytest.raises(VeCircuitsError, match=says):
        read_well(path)
