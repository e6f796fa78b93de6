"""Material test data (creep, relaxation, DMA sweeps) read from CSV with units, to SI.

File format
-----------
::

    # DMA sweep of a polymer bar, 30 C
    f [Hz], E' [MPa], E'' [MPa]
    0.01, 1.52, 0.11
    ...

* Comment lines start with ``#``; they are kept as notes.
* The first other line names the columns, each with its unit in brackets or
  parentheses.  Column names (case-insensitive):

  ==============  ======================================  =========================
  test            columns                                 units
  ==============  ======================================  =========================
  relaxation      ``t`` (``time``), ``G`` (``E(t)``)      time; stress
  creep           ``t`` (``time``), ``J`` (``D(t)``)      time; 1/stress
  either          ``t``, ``strain``, ``stress``:          time; strain; stress
                  creep if the stress is held,
                  relaxation if the strain is
  DMA sweep       ``f`` (``freq``) or ``omega`` (``w``),  frequency; stress, stress
                  ``E'`` (``storage``), ``E''`` (``loss``)
  ==============  ======================================  =========================

  A ``tan delta`` column may be present and is ignored (E'' / E' is it), and so may a
  ``temperature`` column (one sweep is one temperature: time-temperature superposition is
  not done).
* Units: time ``s``, ``ms``, ``min``, ``h``; frequency ``Hz``, ``kHz``,
  ``rad/s``; stress ``Pa``, ``kPa``, ``MPa``, ``GPa``, ``psi``, ``ksi``;
  compliance ``1/Pa``, ``1/kPa``, ``1/MPa``, ``1/GPa``, ``1/psi``; strain ``-``,
  ``mm/mm``, ``in/in``, ``%``, ``ue`` (microstrain).  A column
  without a unit is an error: nothing is guessed.
* Values must be finite and positive (E'' may be zero only where E' is not).

Errors name the file and the line (:class:`MaterialDataError` is a
:class:`~ve_circuits.errors.NetlistError`: the command line exits 2).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import NetlistError
from ve_circuits.numerics.stats import median
from ve_circuits.units import UNITS

__all__ = ["COMPLIANCE_UNITS", "FREQUENCY_UNITS", "STRESS_UNITS", "TIME_UNITS",
           "MaterialData", "MaterialDataError", "parse_material_data", "read_material_data",
           "write_material_data"]

FloatArray = NDArray[np.float64]

TIME_UNITS: Mapping[str, float] = {u: UNITS["time"][u] for u in ("s", "ms", "min", "h")}
#: rad/s per unit.
FREQUENCY_UNITS: Mapping[str, float] = {"rad/s": 1.0, "hz": 2 * math.pi, "khz": 2e3 * math.pi}
STRESS_UNITS: Mapping[str, float] = {u: UNITS["pressure"][u]
                                     for u in ("pa", "kpa", "mpa", "gpa", "psi", "ksi")}
COMPLIANCE_UNITS: Mapping[str, float] = {f"1/{k}": 1 / v for k, v in STRESS_UNITS.items()}
#: Strain per unit (``-`` or an empty-looking ratio is 1).
STRAIN_UNITS: Mapping[str, float] = {"-": 1.0, "1": 1.0, "m/m": 1.0, "mm/mm": 1.0,
                                     "in/in": 1.0, "%": 1e-2, "ue": 1e-6, "microstrain": 1e-6}
#: A column is "held" (the test's imposed quantity) when it varies by less than this
#: fraction of its median: creep holds the stress, relaxation the strain.
HELD_SPREAD = 0.02
MIN_POINTS = 4
MAX_POINTS = 1_000_000
MAX_BYTES = 64 * 1024 * 1024

_COLUMNS = {
    "time": ("t", "time"),
    "frequency": ("f", "freq", "frequency"),
    "omega": ("omega", "w", "angular frequency"),
    "G": ("g", "e(t)", "g(t)", "relaxation modulus", "modulus"),
    "J": ("j", "d(t)", "j(t)", "creep compliance", "compliance"),
    "E1": ("e'", "e1", "storage", "storage modulus"),
    "E2": ("e''", "e\"", "e2", "loss", "loss modulus"),
    "tan": ("tan delta", "tan_delta", "tandelta", "tan d", "tan"),
    "temperature": ("temperature", "temp"),
    "strain": ("strain", "eps", "epsilon", "ε"),
    "stress": ("stress", "sigma", "σ"),
}
_HEADER_RE = re.compile(r"^\s*(.*?)\s*(?:[\[(]\s*([^\])]*?)\s*[\])])?\s*$")


#: The physical range of a modulus [Pa] a data file may hold (compliances the inverse):
#: 1e15 Pa is a thousand times diamond's, 1e-6 Pa far below any gel.
MAX_MODULUS = 1e15
MIN_MODULUS = 1e-6
_LABELS = {"G": "G", "J": "J", "E1": "E'", "E2": "E''"}


class MaterialDataError(NetlistError):
    """A material data file that cannot be read (names file, line and what was expected)."""


@dataclass(frozen=True)
class MaterialData:
    """One material test in SI: ``x`` is time [s] or angular frequency [rad/s].

    ``kind`` is ``"relaxation"`` (``y`` = G [Pa]), ``"creep"`` (``y`` = J
    [1/Pa]) or ``"dma"`` (``y`` = E' [Pa], ``y2`` = E'' [Pa]); ``units`` are the
    file's units, ``notes`` its comments.
    """

    kind: str
    x: FloatArray = field(repr=False)
    y: FloatArray = field(repr=False)
    y2: FloatArray | None = field(default=None, repr=False)
    units: tuple[str, ...] = ()
    source: str = "<data>"
    notes: tuple[str, ...] = ()
    time_unit: str = "s"  # the file's units, for reports: a key of TIME_UNITS
    stress_unit: str = "Pa"  # a key of STRESS_UNITS (for J files, the inverse's)

    def in_file_units(self, value: float, unit: str) -> tuple[float, str]:
        """An SI ``value`` in ``unit`` (Pa, s, Pa*s, Pa*s^2) in the file's units."""
        stress = STRESS_UNITS[self.stress_unit.lower()]
        time = TIME_UNITS[self.time_unit]
        shown = {"pa": "Pa", "kpa": "kPa", "mpa": "MPa", "gpa": "GPa"}.get(
            self.stress_unit.lower(), self.stress_unit)
        table = {"Pa": (stress, shown), "s": (time, self.time_unit),
                 "Pa*s": (stress * time, f"{shown}*{self.time_unit}"),
                 "Pa*s^2": (stress * time**2, f"{shown}*{self.time_unit}^2")}
        factor, label = table.get(unit, (1.0, unit))
        return value / factor, label

    @property
    def decades(self) -> float:
        """The span of ``x`` in decades."""
        return float(math.log10(self.x.max() / self.x.min()))

    def __len__(self) -> int:
        return int(self.x.size)


def _unit_factor(kind: str, unit: str, table: Mapping[str, float], source: str, line: int,
                 text: str) -> float:
    key = unit.strip().lower().replace(" ", "")
    if not key:
        raise MaterialDataError(f"the {kind} column has no unit", source=source, line=line,
                                text=text, expected=f"a unit in brackets, one of "
                                f"{', '.join(table)}")
    if key not in table:
        raise MaterialDataError(f"unknown {kind} unit {unit!r}", source=source, line=line,
                                text=text, expected="one of " + ", ".join(table))
    return table[key]


def _column_kind(name: str) -> str | None:
    key = name.strip().lower()
    for kind, names in _COLUMNS.items():
        if key in names:
            return kind
    return None


def _header(fields: list[str], source: str, line: int, text: str
            ) -> tuple[str, list[tuple[str, float]], tuple[str, ...], dict[str, str]]:
    cols: list[tuple[str, float]] = []
    units: list[str] = []
    chosen: dict[str, str] = {}
    for raw in fields:
        m = _HEADER_RE.match(raw)
        name, unit = (m.group(1), m.group(2) or "") if m else (raw, "")
        kind = _column_kind(name)
        if kind is None:
            raise MaterialDataError(
                f"unknown column {name!r}", source=source, line=line, text=text,
                expected="t, G, J, f, omega, E', E'', tan delta or temperature, each with a "
                "[unit]")
        if kind in ("tan", "temperature"):  # read, checked as numbers, not used
            cols.append((kind, 1.0))
            continue
        table = {"time": TIME_UNITS, "frequency": FREQUENCY_UNITS, "omega": FREQUENCY_UNITS,
                 "J": COMPLIANCE_UNITS, "strain": STRAIN_UNITS}.get(kind, STRESS_UNITS)
        factor = _unit_factor(kind, unit, table, source, line, text)
        if kind == "frequency" and unit.strip().lower() == "rad/s":
            kind = "omega"
        if kind == "omega" and unit.strip().lower() in ("hz", "khz"):
            raise MaterialDataError(f"column {name!r} is an angular frequency but its unit is "
                                    f"{unit}", source=source, line=line, text=text,
                                    expected="omega [rad/s] or f [Hz]")
        cols.append((kind, factor))
        units.append(f"{name} [{unit}]")
        key = unit.strip().lower().replace(" ", "")
        if kind == "time":
            chosen["time"] = key
        elif kind in ("G", "E1", "E2", "stress"):
            chosen["stress"] = key
        elif kind == "J":
            chosen["stress"] = key.removeprefix("1/")
    kinds = [k for k, _ in cols if k not in ("tan", "temperature")]
    if len(set(kinds)) != len(kinds):
        raise MaterialDataError("a quantity appears in two columns", source=source, line=line,
                                text=text, expected="one column per quantity")
    found = set(kinds)
    for test, need in (("relaxation", {"time", "G"}), ("creep", {"time", "J"}),
                       ("strain-stress", {"time", "strain", "stress"}),
                       ("dma", {"frequency", "E1", "E2"}), ("dma", {"omega", "E1", "E2"})):
        if found == need:
            return test, cols, tuple(units), chosen
    raise MaterialDataError(
        f"columns {', '.join(sorted(found))} are not one test", source=source, line=line,
        text=text, expected="t,G (relaxation), t,J (creep), t,strain,stress (either, as an "
        "instrument writes it) or f|omega,E',E'' (DMA)")


def _held(data: dict[str, FloatArray], source: str) -> tuple[str, dict[str, FloatArray]]:
    """Strain and stress columns: a creep test (stress held, ``J = strain / stress``) or a
    relaxation test (strain held, ``G = stress / strain``), by which column is held."""
    spread = {k: float(np.ptp(data[k]) / median(data[k])) for k in ("stress", "strain")}
    stress_held, strain_held = (spread[k] < HELD_SPREAD for k in ("stress", "strain"))
    if stress_held == strain_held:
        what = "both are" if stress_held else "neither is"
        raise MaterialDataError(
            f"strain and stress columns: {what} held (the stress varies by "
            f"{spread['stress']:.3g}, the strain by {spread['strain']:.3g} of its median)",
            source=source, expected=f"creep (stress held within {HELD_SPREAD:g}) or relaxation "
            "(strain held), or a J or G column")
    if stress_held:
        return "creep", {**data, "J": data["strain"] / data["stress"]}
    return "relaxation", {**data, "G": data["stress"] / data["strain"]}


def _check_range(data: dict[str, FloatArray], source: str) -> None:
    """Refuse a modulus (compliance) beyond any material's, in SI."""
    for kind, limit in (("G", MAX_MODULUS), ("E1", MAX_MODULUS), ("E2", MAX_MODULUS),
                        ("J", 1 / MIN_MODULUS)):
        if kind in data and data[kind].max() > limit:
            row = int(np.argmax(data[kind]))
            label, unit = _LABELS[kind], "Pa" if kind != "J" else "1/Pa"
            raise MaterialDataError(
                f"{label} value {data[kind][row]:.3g} {unit} (in SI) is beyond any material: "
                f"moduli lie between {MIN_MODULUS:g} and {MAX_MODULUS:g} Pa "
                "(diamond 1.2e12 Pa); check the column's unit", source=source,
                expected="moduli and compliances of a real material")
    for kind, limit in (("G", MIN_MODULUS), ("E1", MIN_MODULUS), ("J", 1 / MAX_MODULUS)):
        if kind in data and data[kind].min() < limit:
            row = int(np.argmin(data[kind]))
            label, unit = _LABELS[kind], "Pa" if kind != "J" else "1/Pa"
            raise MaterialDataError(
                f"{label} value {data[kind][row]:.3g} {unit} (in SI, data row {row + 1}) is "
                f"below any material: moduli lie between {MIN_MODULUS:g} and "
                f"{MAX_MODULUS:g} Pa; check the column's unit", source=source,
                expected="moduli and compliances of a real material")


def parse_material_data(text: str, *, source: str = "<data>") -> MaterialData:
    """Parse material data text (see the module docstring for the format).

    Examples
    --------
    >>> d = parse_material_data("# a relaxation test\\nt [min], G [MPa]\\n1, 3\\n2, 2.5\\n"
    ...                         "4, 2.2\\n8, 2.1\\n")
    >>> d.kind, d.x[:2].tolist(), float(d.y[0]), d.units
    ('relaxation', [60.0, 120.0], 3000000.0, ('t [min]', 'G [MPa]'))
    """
    notes: list[str] = []
    header: tuple[str, list[tuple[str, float]], tuple[str, ...], dict[str, str]] | None = None
    rows: list[list[float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.strip()
        if not body:
            continue
        if body.startswith("#"):
            notes.append(body.lstrip("#").strip())
            continue
        if header is None:  # the header says the separator: tab, ';' (decimal commas) or ','
            sep = "\t" if "\t" in body else ";" if ";" in body else ","
        fields = [f.strip() for f in body.split(sep)]
        if sep == ";":
            fields = [f.replace(",", ".") for f in fields]
        if header is None:
            try:
                [float(f) for f in fields]
            except ValueError:
                header = _header(fields, source, number, line)
                continue
            raise MaterialDataError("the first row is numbers, not column names",
                                    source=source, line=number, text=line,
                                    expected="a header such as 't [s], G [MPa]'")
        if len(fields) != len(header[1]):
            raise MaterialDataError(f"{len(fields)} values, the header has {len(header[1])}",
                                    source=source, line=number, text=line,
                                    expected="one value per column")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise MaterialDataError("a value is not a number", source=source, line=number,
                                    text=line, expected="numbers") from None
        for (kind, _), v in zip(header[1], values, strict=True):
            ok = math.isfinite(v) and (v > 0 or (kind in ("E2", "tan") and v == 0)
                                       or kind == "temperature")
            if not ok:
                label = {"E1": "E'", "E2": "E''", "tan": "tan delta"}.get(kind, kind)
                raise MaterialDataError(f"{label} value {v:g} is not a positive number",
                                        source=source, line=number, text=line,
                                        expected="finite positive values")
        rows.append(values)
        if len(rows) > MAX_POINTS:
            raise MaterialDataError(f"more than {MAX_POINTS} rows", source=source, line=number,
                                    expected="a smaller file")
    if header is None:
        raise MaterialDataError("no header and no data", source=source, line=1,
                                expected="a header such as 't [s], G [MPa]' and rows")
    if len(rows) < MIN_POINTS:
        raise MaterialDataError(f"only {len(rows)} data rows", source=source,
                                expected=f"at least {MIN_POINTS}")
    test, cols, units, chosen = header
    table = np.array(rows)
    data = {kind: table[:, j] * factor for j, (kind, factor) in enumerate(cols)}
    _check_range(data, source)
    if "temperature" in data and np.ptp(data["temperature"]) > 1.0:
        raise MaterialDataError(
            f"the file holds several temperatures ({data['temperature'].min():g} to "
            f"{data['temperature'].max():g}): fit each on its own, or shift them onto a "
            "master curve",
            source=source,
            expected="one temperature per file (ve_circuits.materials.tts.read_sweeps reads "
            "several)")
    if test == "strain-stress":
        test, data = _held(data, source)
    x = data["time"] if test in ("relaxation", "creep") else data.get("omega", data.get(
        "frequency"))
    if np.unique(x).size != x.size:
        raise MaterialDataError("a time or frequency appears twice", source=source,
                                expected="distinct times or frequencies")
    order = np.argsort(x)
    y = {"relaxation": "G", "creep": "J", "dma": "E1"}[test]
    y2 = data["E2"][order] if test == "dma" else None
    return MaterialData(test, x[order], data[y][order], y2, units, source, tuple(notes),
                        chosen.get("time", "s"), chosen.get("stress", "pa"))


def read_material_data(path: str | Path) -> MaterialData:
    """Read a material data file (UTF-8 CSV with a header naming columns and units)."""
    from ve_circuits.safeio import decode_text, read_input

    path = Path(path)
    data = read_input(path, what="a material data file (CSV)", limit=MAX_BYTES,
                      error=MaterialDataError)
    try:
        text = decode_text(data)
    except UnicodeDecodeError:
        raise MaterialDataError("not UTF-8 text", source=str(path),
                                expected="a CSV text file") from None
    return parse_material_data(text, source=str(path))


def write_material_data(path: str | Path, header: str, columns: list[FloatArray], *,
                        notes: tuple[str, ...] = (), force: bool = False) -> Path:
    """Write columns under ``header`` (with units), atomically; never overwrite unless ``force``.

    Raises
    ------
    OutputFileError
        The file exists (without ``force``) or cannot be written.
    """
    from ve_circuits.safeio import write_atomic

    path = Path(path)
    lines = [f"# {n}" for n in notes] + [header]
    lines += [", ".join(f"{v:.9g}" for v in row) for row in zip(*columns, strict=True)]
    write_atomic(path, "\n".join(lines) + "\n", force=force)
    return path
