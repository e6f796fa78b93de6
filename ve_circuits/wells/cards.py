"""Dynamometer cards: polished-rod load and position over one pump stroke.

A card is read from a file as it comes from the field and converted to SI
(m, N, s).  The file holds one stroke.  Units are declared in the file, in the
column names or as options; when none is given the oilfield units ``in`` and
``lbf`` are assumed, and the card says so (``Card.assumptions``).

Formats
-------
Text (``.csv``, ``.txt``, ``.dat`` or anything else)::

    # ve_circuits dynamometer card
    # units: time=s, position=in, load=lbf
    # spm: 6.4
    t,position,load
    0.0000,0.21,8123.4
    0.0333,0.25,8140.9
    ...

* Fields separated by commas, semicolons (then a decimal comma is read too:
  ``0,21;8123,4``), tabs or spaces -- whichever the first data row uses.
* Comment lines start with ``#``.  ``# units: position=in, load=lbf`` and
  ``# spm: 6.4`` are read; other comments are kept as the card's notes.
* Column names (case-insensitive): time ``t``/``time``; sample index
  ``index``/``sample``/``i``/``n``; position ``position``/``pos``/``x``/
  ``displacement``; load ``load``/``force``/``f``.  A unit may follow the
  name in brackets or parentheses: ``position [in]``, ``load (lbf)``.
* Headerless files (the first row is numbers) need the column order:
  ``columns=("position", "load")`` (``--columns position,load`` on the
  command line), or ``load,position``, or ``t,position,load``.

JSON (``.json``)::

    {"position": [0.2, 0.3, ...], "load": [8123.4, 8140.9, ...],
     "time": [0.0, 0.033, ...],            (optional)
     "spm": 6.4,                           (optional)
     "units": {"position": "in", "load": "lbf", "time": "s"},
     "notes": ["well 12-A, 2026-11-03"]}  (optional)

MAT (``.mat``, MATLAB 5/7 via :func:`scipy.io.loadmat`): vectors ``X``
(position) and ``F`` (load), optionally ``t`` and a scalar ``spm``; units from
the options (or assumed and said).

Units: position ``m``, ``cm``, ``mm``, ``in``, ``ft``; load ``N``, ``daN``,
``kN``, ``lbf`` (also ``lb``/``lbs``: pound-force), ``klbf``/``kip``,
``kgf``, ``tf`` (tonne-force); time ``s``, ``ms``, ``min``.

Time
----
* A time column: ``T = 60 / spm`` with ``spm``; else one stroke of uniform
  sampling, ``T = t[-1] - t[0] + dt`` (``dt`` the median step), or
  ``T = t[-1] - t[0]`` if the file is *closed* (its last row repeats the
  first row's load and position exactly).
* A sample index: ``t = (index - index[0]) * T / N``, ``T = 60 / spm``.
* Neither (a card sampled by **position**, as many controllers store it):
  time from the polished-rod kinematics, ``kinematics=`` ``"harmonic"``
  (the default, ``x = S/2 (1 - cos 2 pi t / T)``), ``"crank:R,ratio"``
  (slider crank of radius ``R`` in the card's position unit and crank /
  connecting-rod ratio ``R/L``, at constant crank speed), or the name of a
  file of polished-rod position over one stroke (``t,position`` or one
  column of positions uniform in time), or any :class:`ve_circuits.motion.Motion`
  -- a pumping unit's linkage (:class:`ve_circuits.unit.LinkageMotion`) times the
  card exactly, inverting its position on the upstroke and downstroke branches.
  The card is rolled to start at the bottom of the stroke; the assumption is
  recorded.  Position jitter that turns back by less than 0.1 % of the stroke
  (:data:`JITTER`) and repeated positions are accepted and said.
* With no spm and no time the card is refused (the period is unknown: give
  ``spm=``, ``--spm`` on the command line); no period is assumed.

Refusals
--------
Errors name the file and the row (``CardError`` is a
:class:`~ve_circuits.errors.NetlistError`: exit status 2 on the command line):
too few samples, a position that does not move, a constant load, a card that
is two strokes, a time column that is a sample index (``T`` far from
``60/spm``), a loop that runs the wrong way (``closed integral F dx < 0``:
load and position swapped, or time reversed), a gap in the loop.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ve_circuits.comments import read_comments
from ve_circuits.errors import NetlistError
from ve_circuits.motion import (
    KinematicsError,
    Motion,
    kinematics_curve,
    motion_from_spec,
    phase_of_position,
)
from ve_circuits.numerics.stats import median
from ve_circuits.units import UNITS

__all__ = [
    "ASSUMED_LOAD_UNIT",
    "ASSUMED_POSITION_UNIT",
    "CARD_SUFFIXES",
    "LOAD_UNITS",
    "MAX_CARD_BYTES",
    "MAX_SAMPLES",
    "MIN_SAMPLES",
    "POSITION_UNITS",
    "TIME_UNITS",
    "Card",
    "CardError",
    "card_files",
    "kinematics_curve",
    "parse_card",
    "parse_json_card",
    "read_card",
    "write_card",
]

FloatArray = NDArray[np.float64]

#: Metres per unit of position.
POSITION_UNITS: Mapping[str, float] = {u: UNITS["length"][u]
                                       for u in ("m", "cm", "mm", "in", "ft")}
#: A card's names for units of the table (lb and lbs on a load are read as pound-force).
_LOAD_ALIASES = {"lb": "lbf", "lbs": "lbf", "klb": "klbf", "klbs": "klbf", "kips": "kip"}
#: Newtons per unit of load (lbf: the international avoirdupois pound-force).
LOAD_UNITS: Mapping[str, float] = {
    u: UNITS["force"][_LOAD_ALIASES.get(u, u)]
    for u in ("n", "dan", "kn", "lbf", "lb", "lbs", "klbf", "klb", "klbs", "kip", "kips",
              "kgf", "tf")}
#: Seconds per unit of time.
TIME_UNITS: Mapping[str, float] = {u: UNITS["time"][u] for u in ("s", "ms", "min")}
#: Fewest samples a card may have (one stroke needs a shape, not two points).
MIN_SAMPLES = 16
#: Largest card file read (bytes) and most samples in one stroke: bounded before
#: they are spent (a card is a few hundred samples; 100,000 is a 1 kHz recording
#: of a 100 s stroke).
MAX_CARD_BYTES = 64 * 2**20
#: Strokes per minute a card may declare: more is a unit slip (strokes per hour, Hz ...),
#: refused as the SPM's fault rather than failing later in the rod model.
MAX_SPM = 1000.0
#: Largest magnitude of a card's number (in the file's unit): its products in the rod model
#: (E A omega F ...) must stay inside floating point, or "pump nan lbf*in" would be printed.
MAX_MAGNITUDE = 1e100
MAX_SAMPLES = 100_000
#: Units assumed (and said) when a card declares none.
ASSUMED_POSITION_UNIT, ASSUMED_LOAD_UNIT = "in", "lbf"
#: Position jitter accepted on a card sampled by position, as a fraction of the stroke:
#: a digitiser's last count (0.0013 in on a 54 in stroke is 2.4e-5) turning back on a leg.
JITTER = 1e-3
#: File endings read by :func:`card_files` (text, JSON, MAT).
CARD_SUFFIXES = (".csv", ".txt", ".dat", ".json", ".mat")
#: A step of the loop longer than this (in position / stroke and load / load
#: range together) and than 10 median steps is a gap.
GAP_FRACTION = 0.25
#: Relative tolerance between a time column's span and 60/spm.
PERIOD_TOL = 0.2

_ALIASES = {
    "time": ("t", "time"),
    "index": ("index", "sample", "i", "n", "k"),
    "position": ("position", "pos", "x", "displacement", "u"),
    "load": ("load", "force", "f"),
}
_UNIT_TABLES = {"time": TIME_UNITS, "position": POSITION_UNITS, "load": LOAD_UNITS}
_DISPLAY = {"n": "N", "kn": "kN", "dan": "daN"}
_HEADER_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z_ ]*?)\s*(?:[\[(]\s*([A-Za-z]+)\s*[\])])?\s*$")


class CardError(NetlistError):
    """A file that is not a usable dynamometer card (names the file and the row)."""


@dataclass(frozen=True)
class Card:
    """One stroke of a dynamometer card, in SI units, closed over its period.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Time [s], from 0; ``t[-1] == period``.
    position : ndarray, shape (N + 1,)
        Polished-rod position [m]; ``position[-1] == position[0]``.
    load : ndarray, shape (N + 1,)
        Polished-rod load [N]; ``load[-1] == load[0]``.
    period : float
        Stroke period ``T`` [s].
    source : str
        The file the card was read from.
    position_unit, load_unit : str
        The units of the file (used again to report in them).
    closed_by_reader : bool
        True if the reader appended the closing sample.
    notes : tuple of str
        The file's other comment lines.
    assumptions : tuple of str
        What the reader assumed (units, kinematics, period), in words.
    spm_known : bool
        False when the period is not known (no longer happens: such a card is refused).

    Examples
    --------
    >>> text = "# units: position=in, load=lbf\\n# spm: 6\\nn,position,load\\n" + "".join(
    ...     f"{k},{50 - 50 * math.cos(2 * math.pi * k / 20):.6f},"
    ...     f"{9000 + 900 * math.sin(2 * math.pi * k / 20):.1f}\\n" for k in range(20))
    >>> card = parse_card(text, source="demo.csv")
    >>> card.period, card.n_samples, card.closed_by_reader
    (10.0, 20, True)
    >>> from ve_circuits.units import IN
    >>> round(card.stroke / IN, 6)
    100.0
    """

    t: FloatArray
    position: FloatArray
    load: FloatArray
    period: float
    source: str = "<card>"
    position_unit: str = "m"
    load_unit: str = "N"
    closed_by_reader: bool = False
    notes: tuple[str, ...] = field(default=())
    assumptions: tuple[str, ...] = field(default=())
    spm_known: bool = True
    #: What a field export says about its well (:class:`~ve_circuits.wells.fieldjson.
    #: FieldMetadata`), or None.
    metadata: object | None = None

    @property
    def n_samples(self) -> int:
        """Number of distinct samples (the closing sample not counted)."""
        return int(self.t.size - 1)

    @property
    def spm(self) -> float:
        """Strokes per minute."""
        return 60.0 / self.period

    @property
    def stroke(self) -> float:
        """Position range [m]."""
        return float(np.ptp(self.position))

    @property
    def position_factor(self) -> float:
        """Metres per unit of the file's position."""
        return POSITION_UNITS[self.position_unit.lower()]

    @property
    def load_factor(self) -> float:
        """Newtons per unit of the file's load."""
        return LOAD_UNITS[self.load_unit.lower()]

    @property
    def work(self) -> float:
        """Closed integral of load d(position) [J]: the work per stroke (> 0)."""
        return _loop_work(self.position, self.load)


# ---------------------------------------------------------------------------
# what every reader produces
# ---------------------------------------------------------------------------


@dataclass
class _Raw:
    """The columns of a card as read (file units), with where each sample came from."""

    source: str
    columns: dict[str, FloatArray]
    declared: dict[str, tuple[str, int | None]]
    spm: tuple[float, int | None] | None = None
    notes: tuple[str, ...] = ()
    lines: list[int | None] | None = None  # file line of each sample (text files)
    texts: list[str] | None = None
    header_line: int | None = None
    header_text: str | None = None
    what: str = "sample"  # how a sample is named where there are no lines
    metadata: object | None = None  # a field export's FieldMetadata
    unused: tuple[str, ...] = ()  # options the file made moot, said with the assumptions

    def at(self, r: int) -> dict[str, object]:
        """``line`` and ``text`` for an error about sample ``r``."""
        if self.lines is not None:
            return {"line": self.lines[r], "text": self.texts[r] if self.texts else None}
        return {"line": None, "text": f"{self.what} {r + 1} of {len(self)}"}

    def __len__(self) -> int:
        return len(next(iter(self.columns.values())))


def _unit(kind: str, unit: str, where: str, *, source: str, line: int | None,
          text: str | None = None) -> str:
    table = _UNIT_TABLES[kind]
    if unit.lower() not in table:
        raise CardError(f"unknown {kind} unit {unit!r} {where}", source=source, line=line,
                        text=text, expected="one of " + ", ".join(_DISPLAY.get(u, u)
                                                                  for u in table))
    return unit


def _fmt_number(value: float) -> str:
    return f"{value:.10g}"


# ---------------------------------------------------------------------------
# text files
# ---------------------------------------------------------------------------


def _splitter(line: str):
    """The field splitter of a file, from its first data row; and decimal comma."""
    if "\t" in line:  # a spreadsheet's tab export: names may hold spaces, commas are decimal
        return (lambda s: [f.strip().replace(",", ".")
                           for f in re.split(r"\t+", s.strip())]), "tab"
    if ";" in line:
        return (lambda s: [f.strip().replace(",", ".") for f in s.split(";")]), "semicolon"
    if "," in line:
        return _comma_fields, "comma"
    return (lambda s: s.split()), "whitespace"


def _comma_fields(line: str) -> list[str]:
    """CSV fields; a line the csv module refuses (a field past its 128 KiB limit) is one
    field, which the caller refuses with its line number (it is no number)."""
    try:
        return next(csv.reader(io.StringIO(line)))
    except csv.Error:
        return [line]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _header(names: list[str], line: int, text: str, source: str, declared: dict
            ) -> list[str]:
    """The kind of each named column (units in the names go to ``declared``)."""
    kinds: list[str] = []
    for name in names:
        match = _HEADER_RE.match(name)
        kind = None
        if match:  # 'Polished Rod Position [in]': the one word that names a column kind
            found = {k for word in match.group(1).lower().split()
                     for k, words in _ALIASES.items() if word in words}
            kind = found.pop() if len(found) == 1 else None
        if kind is None:
            raise CardError(f"unknown column {name.strip()!r}", source=source, line=line,
                            text=text, expected="columns time (t) or sample index, position, "
                            "load; lines above the header start with '#' ('# spm: 6.4')")
        if kind in kinds:
            raise CardError(f"two {kind} columns", source=source, line=line, text=text)
        kinds.append(kind)
        if match.group(2) and kind != "index":
            unit = _unit(kind, match.group(2), f"in column {name.strip()!r}", source=source,
                         line=line, text=text)
            if kind in declared and declared[kind][0].lower() != unit.lower():
                raise CardError(f"column {name.strip()!r} says {kind} is in {unit}, the header "
                                f"says {declared[kind][0]}", source=source, line=line,
                                text=text)
            declared[kind] = (unit, line)
    return kinds


def _column_option(columns: Sequence[str] | str, source: str) -> list[str]:
    names = columns.split(",") if isinstance(columns, str) else list(columns)
    kinds = []
    for name in names:
        word = name.strip().lower()
        kind = next((k for k, words in _ALIASES.items() if word in words), None)
        if kind is None or kind in kinds:
            raise CardError(f"columns {','.join(names)!r}: cannot read {name.strip()!r}",
                            source=source, expected="e.g. position,load or load,position or "
                            "t,position,load")
        kinds.append(kind)
    return kinds


def _text_rows(text: str, source: str) -> tuple[list[tuple[int, str]], dict, tuple | None,
                                                list[str]]:
    """The data rows (line, text) and what the comments declare (the one reader,
    :func:`ve_circuits.comments.read_comments`, strict: units, one spm, notes)."""
    lines = text.splitlines()
    found = read_comments(lines, source=source, strict=True, names=_UNIT_TABLES,
                          error=CardError)
    declared: dict[str, tuple[str, int | None]] = {
        name: (_unit(name, unit, "in the header", source=source, line=number,
                     text=lines[number - 1]), number)
        for name, (unit, number) in found.units.items()}
    rows = [(number, raw) for number, raw in enumerate(lines, start=1)
            if raw.strip() and not raw.strip().startswith("#")]
    if not rows:
        raise CardError("no header and no data: not a card", source=source,
                        expected="a header such as 't,position,load' and one row per sample")
    return rows, declared, found.spm, list(found.notes)


def _read_text(text: str, source: str, columns: Sequence[str] | str | None) -> _Raw:
    rows, declared, spm, notes = _text_rows(text, source)
    unused: list[str] = []
    data_at = 1 if len(rows) > 1 else 0
    split, _ = _splitter(rows[data_at][1])
    first = split(rows[0][1])
    headerless = all(_is_number(f) for f in first if f.strip())
    if headerless:
        if columns is None:
            raise CardError("the first row is numbers, not column names", source=source,
                            line=rows[0][0], text=rows[0][1],
                            expected="a header such as 't,position,load', or the column order "
                            "of a headerless file (--columns position,load)")
        kinds, body, names = _column_option(columns, source), rows, None
        header_line, header_text = None, None
    else:
        kinds = _header(first, rows[0][0], rows[0][1], source, declared)
        body, names = rows[1:], [f.strip() for f in first]
        if columns is not None:  # checked all the same (a typo is a typo), and said unused
            _column_option(columns, source)
            given = columns if isinstance(columns, str) else ",".join(columns)
            unused.append(f"columns {given!r} not used: the file's header names its columns")
        header_line, header_text = rows[0]
        for need in ("position", "load"):
            if need not in kinds:
                raise CardError(f"no {need} column", source=source, line=header_line,
                                text=header_text, expected="columns time (t) or sample "
                                "index, position, load")
    data = _numbers(body, split, kinds, names, source)
    return _Raw(source=source, columns={k: data[:, c] for c, k in enumerate(kinds)},
                declared=declared, spm=spm, notes=tuple(notes),
                lines=[n for n, _ in body], texts=[t for _, t in body],
                header_line=header_line, header_text=header_text, unused=tuple(unused))


def _numbers(body: list[tuple[int, str]], split, kinds: list[str], names: list[str] | None,
             source: str) -> FloatArray:
    width = len(kinds)
    data = np.empty((len(body), width))
    for r, (number, raw) in enumerate(body):
        fields = split(raw)
        if len(fields) != width:
            what = "the header has" if names is not None else "the columns option names"
            raise CardError(f"{len(fields)} fields, {what} {width}", source=source,
                            line=number, text=raw)
        for c, item in enumerate(fields):
            label = names[c] if names is not None else kinds[c]
            try:
                value = float(item)
            except ValueError:
                raise CardError(f"{label!r} value {item.strip()!r} is not a number",
                                source=source, line=number, text=raw) from None
            if not math.isfinite(value):
                raise CardError(f"{label!r} value {item.strip()!r} is not finite (NaN or inf)",
                                source=source, line=number, text=raw)
            data[r, c] = value
    return data


# ---------------------------------------------------------------------------
# JSON and MAT files
# ---------------------------------------------------------------------------


def _vector(obj: object, key: str, source: str) -> FloatArray:
    if not isinstance(obj, list):
        raise CardError(f"{key!r} must be a list of numbers", source=source)
    out = np.empty(len(obj))
    for i, v in enumerate(obj):
        try:  # an integer beyond float range overflows float()
            ok = not isinstance(v, bool) and isinstance(v, (int, float)) \
                and math.isfinite(float(v))
        except OverflowError:
            ok = False
        if not ok:
            shown = repr(v) if len(repr(v)) <= 40 else repr(v)[:37] + "..."
            raise CardError(f"{key}[{i}] = {shown} is not a finite number", source=source)
        out[i] = v
    return out


def _json_columns(block: Mapping[str, object], where: str, source: str
                  ) -> dict[str, FloatArray]:
    from ve_circuits.wells.fieldjson import key

    names = {key(k): k for k in block}
    columns = {}
    for kind, keys in (("time", ("time", "t")), ("position", ("position", "pos", "x")),
                       ("load", ("load", "force", "f"))):
        found = next((names[k] for k in keys if k in names), None)
        if found is not None:
            columns[kind] = _vector(block[found], f"{where}{found}", source)
        elif kind != "time":
            raise CardError(f"no {kind!r} list{' in ' + where.rstrip('.') if where else ''}",
                            source=source, expected='"position": [...] and "load": [...], at '
                            'the top level or in a "SurfaceCard" block')
    sizes = {k: v.size for k, v in columns.items()}
    if len(set(sizes.values())) > 1:
        raise CardError(f"lists of different lengths: {sizes}", source=source)
    return columns


def _json_units(obj: Mapping[str, object], block: Mapping[str, object], source: str
                ) -> dict[str, tuple[str, int | None]]:
    from ve_circuits.wells.fieldjson import key

    units = next((v for src in (block, obj) for k, v in src.items()
                  if key(k) == "units" and isinstance(v, dict | str)), {})
    if isinstance(units, str):  # "Units": "SI" (or "oilfield") for the whole export
        systems = {"si": {"position": "m", "load": "N", "time": "s"},
                   "oilfield": {"position": "in", "load": "lbf", "time": "s"}}
        if units.strip().lower() not in systems:
            raise CardError(f"units {units!r}: not a system of units", source=source,
                            expected='"SI", "oilfield", or {"position": "in", "load": "lbf"}')
        units = systems[units.strip().lower()]
    declared = {}
    for kind, unit in units.items():
        kind = key(kind)
        if kind not in _UNIT_TABLES:  # a unit of something else (pressure ...): not the card's
            continue
        if not isinstance(unit, str):
            raise CardError(f"units: cannot read {kind!r}: {unit!r}", source=source,
                            expected='{"position": "in", "load": "lbf", "time": "s"}')
        declared[kind] = (_unit(kind, unit, "in 'units'", source=source, line=None), None)
    return declared


def parse_json_card(text: str, *, source: str = "<card>") -> _Raw:
    """Read a JSON card (see the module), plain or a field export
    (:mod:`ve_circuits.wells.fieldjson`), into columns; :func:`read_card` builds the card.

    Keys it does not read are ignored and listed in a note, never refused.
    """
    import json

    from ve_circuits.wells.fieldjson import card_arrays, field_metadata

    try:
        obj = json.loads(text)
    except json.JSONDecodeError as err:
        raise CardError(f"not JSON: {err.msg}", source=source, line=err.lineno) from None
    except RecursionError:  # arrays nested thousands deep
        raise CardError("not a card: JSON nested too deeply", source=source,
                        expected='{"position": [...], "load": [...]}') from None
    if not isinstance(obj, dict):
        raise CardError("a JSON card is an object", source=source,
                        expected='{"position": [...], "load": [...], "spm": ..., "units": {}}')
    block, name = card_arrays(obj)
    columns = _json_columns(block, f"{name}." if name else "", source)
    declared = _json_units(obj, block, source)
    if "spm" in obj:  # before the metadata reader converts it (an integer past float range)
        value = obj["spm"]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or (isinstance(value, int) and abs(value) > 1e300):
            raise CardError(f"spm {str(value)[:40]!r} is not a number", source=source)
    meta = field_metadata(obj)
    _check_metadata(meta, source)
    spm = None
    if "spm" in meta.values:
        spm = (meta.values["spm"], None)
    notes = obj.get("notes", [])
    if isinstance(notes, str):
        notes = [notes]
    if not isinstance(notes, list) or not all(isinstance(n, str) for n in notes):
        raise CardError("'notes' must be a string or a list of strings", source=source,
                        expected='"notes": ["well 12-A"]')
    notes = list(notes)
    ignored = [k for k in meta.ignored if k not in ("position", "load", "time", "t")]
    if ignored:
        notes.append("keys not read (ignored): " + ", ".join(ignored))
    return _Raw(source=source, columns=columns, declared=declared, spm=spm,
                notes=tuple(notes), what="element", metadata=meta)


def _check_metadata(meta, source: str) -> None:
    """A field export's pump depth, plunger, tubing pressure and fluid gravity within the
    bounds a command's options have (:func:`~ve_circuits.wells.wellinputs.check_well_inputs`):
    a plunger of 1e300 in was an OverflowError, a pump depth of 1e300 ft a 300-digit bound."""
    from ve_circuits.errors import AnalysisError
    from ve_circuits.wells.wellinputs import check_well_inputs

    for name in ("pump_depth", "plunger_diameter", "tubing_pressure", "fluid_sg"):
        if name in meta.values:
            try:
                check_well_inputs(**{name: meta.values[name]})
            except AnalysisError as err:
                raise CardError(f"{meta.origin[name]}: {err}", source=source) from None


def _read_mat(data: bytes, source: str) -> _Raw:
    import io

    import scipy.io

    try:
        mat = scipy.io.loadmat(io.BytesIO(data), squeeze_me=True)
    except (ValueError, OSError, NotImplementedError, TypeError) as err:
        raise CardError(f"cannot read the MAT file: {err}", source=source) from None
    names = {k.lower(): k for k in mat if not k.startswith("__")}
    if len(names) < len([k for k in mat if not k.startswith("__")]):
        raise CardError("two variables differ only in case (e.g. x and X): which one is the "
                        "card's is not clear", source=source)
    columns = {}
    for kind, keys in (("position", ("x", "position")), ("load", ("f", "load")),
                       ("time", ("t", "time"))):
        key = next((names[k] for k in keys if k in names), None)
        if key is None:
            if kind == "time":
                continue
            raise CardError(f"no {kind} vector ({' or '.join(k.upper() for k in keys[:1])} / "
                            f"{keys[1]}) in the MAT file (variables: "
                            f"{', '.join(sorted(names.values())) or 'none'})", source=source)
        arr = np.asarray(mat[key])
        if np.iscomplexobj(arr):
            raise CardError(f"{key} is complex: a card's samples are real", source=source)
        if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.number):
            raise CardError(f"{key} must be a numeric vector, got shape {arr.shape}",
                            source=source)
        arr = arr.astype(float)
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise CardError(f"{key}({bad[0] + 1}) is not finite", source=source)
        columns[kind] = arr
    if len({v.size for v in columns.values()}) > 1:
        raise CardError("the vectors have different lengths: "
                        + ", ".join(f"{k} {v.size}" for k, v in columns.items()), source=source)
    spm = None
    if "spm" in names:
        value = np.asarray(mat[names["spm"]])
        if value.size != 1 or np.iscomplexobj(value) \
                or not np.issubdtype(value.dtype, np.number):
            raise CardError(f"spm must be one real number, got {value.size} value(s) of type "
                            f"{value.dtype}", source=source)
        spm = (float(value.ravel()[0]), None)
    return _Raw(source=source, columns=columns, declared={}, spm=spm, what="element")


# ---------------------------------------------------------------------------
# kinematics: time for a card sampled by position
# ---------------------------------------------------------------------------


def _phase_from_position(q: FloatArray, motion: Motion, raw: _Raw,
                         order: NDArray[np.int_]) -> FloatArray:
    """Phase of each sample (rolled to start at the bottom) on the kinematics' branches,
    and how many samples were jitter (turning back by less than :data:`JITTER` of the
    stroke) or repeats, which are spread evenly in time between their neighbours."""
    k_top = int(np.argmax(q))
    rising = np.maximum.accumulate(q[:k_top + 1])
    falling = np.minimum.accumulate(q[k_top:])[1:]
    clean = np.concatenate([rising, falling])
    back = np.abs(clean - q) > JITTER
    if not np.any(back):
        q = clean
    out = phase_of_position(motion, q, rising=np.arange(q.size) <= k_top)
    smoothed = 0
    if not np.any(back):
        rise = np.flatnonzero(np.diff(out, prepend=-np.inf) > 0)
        smoothed = out.size - rise.size
        out = np.interp(np.arange(out.size), np.append(rise, out.size),
                        np.append(out[rise], 1.0 + out[0]))
    steps = np.diff(out)
    if np.any(steps <= 0):
        r = int(np.flatnonzero(steps <= 0)[0]) + 1
        leg = "rising to the top" if r <= k_top else "falling to the bottom"
        raise CardError(f"a card sampled by position must move one way on each leg; the "
                        f"position turns back while {leg} here", source=raw.source,
                        **raw.at(int(order[r])), expected="one stroke sampled in order "
                        f"(turning back by less than {JITTER:.1%} of the stroke), or a time "
                        "column")
    return out, smoothed


# ---------------------------------------------------------------------------
# building the card: units, period, time, refusals, closing
# ---------------------------------------------------------------------------


def _resolve_units(raw: _Raw, options: Mapping[str, str | None]) -> tuple[dict[str, str],
                                                                          list[str]]:
    units: dict[str, str] = {}
    assumed: list[str] = []
    for kind, option in options.items():
        if option is not None:
            _unit(kind, option, "(option)", source=raw.source, line=None)
        if kind in raw.declared:
            unit, line = raw.declared[kind]
            if option is not None and option.lower() != unit.lower():
                raise CardError(f"the file declares {kind} in {unit} but {option} was given",
                                source=raw.source, line=line)
            units[kind] = unit
        elif option is not None:
            units[kind] = option
        elif kind == "time":
            units[kind] = "s"
        else:
            units[kind] = ASSUMED_POSITION_UNIT if kind == "position" else ASSUMED_LOAD_UNIT
            assumed.append(f"no {kind} unit given: assumed {units[kind]}")
    return units, assumed


def _resolve_spm(raw: _Raw, spm: float | None) -> float | None:
    if raw.spm is not None:
        value, line = raw.spm
        if spm is not None and not math.isclose(spm, value, rel_tol=1e-12):
            raise CardError(f"the file declares spm {value:g} but {spm:g} was given",
                            source=raw.source, line=line)
        spm = value
    if spm is not None and not (math.isfinite(spm) and 0 < spm <= MAX_SPM):
        raise CardError(f"spm must be a pumping speed, more than 0 and at most {MAX_SPM:g} "
                        f"strokes per minute, got {spm!r}", source=raw.source,
                        line=raw.spm[1] if raw.spm else None)
    return spm


def _check_columns(raw: _Raw) -> None:
    head = {"line": raw.header_line, "text": raw.header_text}
    for need in ("position", "load"):
        if need not in raw.columns:
            raise CardError(f"no {need} column", source=raw.source, **head,
                            expected="columns time (t) or sample index, position, load")
    if "time" in raw.columns and "index" in raw.columns:
        raise CardError("both a time and a sample-index column; give one", source=raw.source,
                        **head)
    n = len(raw)
    if n > MAX_SAMPLES:
        raise CardError(f"{n} samples; one stroke is at most {MAX_SAMPLES} (decimate the "
                        "recording)", source=raw.source, **raw.at(MAX_SAMPLES))
    if n < MIN_SAMPLES:
        raise CardError(f"{n} samples; a card needs at least {MIN_SAMPLES}", source=raw.source,
                        **(raw.at(n - 1) if n else head))
    for kind, values in raw.columns.items():
        big = np.flatnonzero(np.abs(values) > MAX_MAGNITUDE)
        if big.size:
            raise CardError(f"{kind} {values[big[0]]:.4g} is beyond {MAX_MAGNITUDE:g}: the rod "
                            "model's products of it would overflow floating point (a unit "
                            "slip?)", source=raw.source, **raw.at(int(big[0])))


def _increasing(values: FloatArray, raw: _Raw, what: str) -> None:
    steps = np.diff(values)
    if np.any(steps <= 0):
        r = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise CardError(f"{what} {values[r]:g} does not increase (the row before has "
                        f"{values[r - 1]:g})", source=raw.source, **raw.at(r),
                        expected=f"strictly increasing {what}")


def _time_column(raw: _Raw, t_file: FloatArray, factor: float, spm: float | None,
                 closed: bool) -> tuple[FloatArray, float, bool]:
    _increasing(t_file, raw, "time")
    t = (t_file - t_file[0]) * factor
    span = float(t[-1])
    steps = np.diff(t)
    dt = median(steps)
    integer = bool(np.all(t_file == np.round(t_file)) and np.all(np.diff(t_file) == 1))
    if spm is None:
        if integer and span + dt > 60.0:
            raise CardError(f"the time column counts 0, 1, 2, ... {int(t_file[-1])}: a sample "
                            f"index, not seconds (one stroke would take {span + dt:g} s, "
                            f"{60 / (span + dt):.2g} SPM)", source=raw.source, **raw.at(0),
                            expected="time in seconds, or name the column 'index' and give "
                            "the spm")
        return t, span if closed else span + dt, closed
    period = 60.0 / spm
    if closed and not math.isclose(span, period, rel_tol=1e-6):
        closed = False
    full = span if closed else span + dt
    if integer and abs(full - period) > PERIOD_TOL * period:
        raise CardError(f"the time column counts 0, 1, 2, ...: a sample index, not time "
                        f"(T = {full:g} s from it, far from 60/spm = {period:.4g} s)",
                        source=raw.source, **raw.at(0), expected="time in seconds, or name "
                        "the column 'index'")
    if span > period * (1 + 1e-9):
        r = int(np.flatnonzero(t > period * (1 + 1e-9))[0])
        raise CardError(f"the card spans {span:.6g} s, longer than one stroke "
                        f"(60/spm = {period:.6g} s); this row is past the stroke",
                        source=raw.source, **raw.at(r), expected="one stroke")
    if full < (1 - PERIOD_TOL) * period:
        raise CardError(f"the card spans {full:.4g} s of a {period:.4g} s stroke (60/spm): a "
                        "gap at the end of the loop, or time in the wrong unit",
                        source=raw.source, **raw.at(t.size - 1), expected="one whole stroke")
    return t, period, closed


def _time_index(raw: _Raw, index: FloatArray, period: float, closed: bool) -> FloatArray:
    _increasing(index, raw, "sample index")
    intervals = (index[-1] - index[0]) if closed else (index[-1] - index[0] + 1)
    return (index - index[0]) * period / intervals


def _motion(raw: _Raw, spec: str) -> Motion:
    """The motion of a ``kinematics`` spec, its refusal a :class:`CardError`."""
    try:
        return motion_from_spec(spec, source=raw.source)
    except KinematicsError as err:
        raise CardError(err.message, source=err.source, line=err.line,
                        expected=err.expected) from None


def _time_kinematics(raw: _Raw, position: FloatArray, period: float,
                     kinematics: str | Motion
                     ) -> tuple[FloatArray, NDArray[np.int_], str]:
    """Time of a card sampled by position; returns ``(t, order of samples, text)``."""
    motion = kinematics if isinstance(kinematics, Motion) else _motion(raw, kinematics)
    k0 = int(np.argmin(position))
    order = np.roll(np.arange(position.size), -k0)
    q = (position[order] - position.min()) / np.ptp(position)
    ph, smoothed = _phase_from_position(q, motion, raw, order)
    text = motion.description
    if smoothed:
        text += (f"; {smoothed} sample(s) of position jitter (below {JITTER:.1%} of the "
                 "stroke) or repeated positions taken as the leg's running extreme and "
                 "spread evenly in time")
    return (ph - ph[0]) * period, order, text


def _strokes(q: FloatArray) -> list[int]:
    """Indices where the position rises through 75 % of the stroke after being below 25 %."""
    k0 = int(np.argmin(q))
    seq = np.roll(q, -k0)
    state, rises = "low", []
    for i, v in enumerate(seq):
        if state == "low" and v > 0.75:
            state = "high"
            rises.append((i + k0) % q.size)
        elif state == "high" and v < 0.25:
            state = "low"
    return rises


def _check_strokes(raw: _Raw, position: FloatArray) -> None:
    """Refuse a card that is two (or more) strokes."""
    q = (position - position.min()) / float(np.ptp(position))
    rises = _strokes(q)
    if len(rises) > 1:
        raise CardError(f"the card is {len(rises)} strokes: the position rises to the top "
                        f"again here", source=raw.source, **raw.at(rises[1]),
                        expected="one stroke per card (split the file)")


def _check_loop(raw: _Raw, t: FloatArray | None, position: FloatArray, load: FloatArray,
                order: NDArray[np.int_]) -> None:
    """Refuse a gap in the loop and a loop that runs the wrong way.

    A gap: a position step (the closing one included) longer than
    :data:`GAP_FRACTION` of the stroke and 10 median steps, or a time step
    longer than 5 median steps (``t`` on the closed grid; ``None`` when the
    time comes from the kinematics).  Load jumps alone are not gaps (valves).
    """
    stroke, span = float(np.ptp(position)), float(np.ptp(load))
    q = (position - position.min()) / stroke
    step = np.abs(np.diff(np.append(q, q[0])))
    limit = max(GAP_FRACTION, 10 * median(step))
    bad = step > limit
    if t is not None:
        dt = np.diff(t)
        bad |= dt > 5 * median(dt)
    if np.any(bad):
        r = int(np.flatnonzero(bad)[0])
        nxt = (r + 1) % position.size
        jump = (f"{100 * step[r]:.0f} % of the stroke" if step[r] > limit else
                f"{dt[r]:.4g} s, {dt[r] / median(dt):.0f} sample steps")
        raise CardError(f"a gap in the loop between this sample and the "
                        f"{'first' if nxt == 0 else 'next'} one (a jump of {jump})",
                        source=raw.source, **raw.at(int(order[r])),
                        expected="a closed loop sampled all the way round")
    work = _loop_work(np.append(position, position[0]), np.append(load, load[0]))
    if work < -1e-3 * stroke * span:
        raise CardError(f"the loop runs the wrong way (closed integral of F dx = {work:.4g} "
                        "J < 0): load and position reversed or time reversed?",
                        source=raw.source, **raw.at(int(order[0])), expected="a card "
                        "traversed with the upstroke at the higher load (positive work)")


def _loop_work(position: FloatArray, load: FloatArray) -> float:
    return float(np.sum(0.5 * (load[1:] + load[:-1]) * np.diff(position)))


def _build(raw: _Raw, *, position_unit: str | None, load_unit: str | None,
           time_unit: str | None, spm: float | None,
           kinematics: str | Motion | None) -> Card:
    _check_columns(raw)
    units, assumptions = _resolve_units(raw, {"position": position_unit, "load": load_unit,
                                              "time": time_unit})
    spm = _resolve_spm(raw, spm)
    assumptions.extend(raw.unused)
    position = raw.columns["position"] * POSITION_UNITS[units["position"].lower()]
    load = raw.columns["load"] * LOAD_UNITS[units["load"].lower()]
    if np.ptp(position) <= 1e-9 * max(1.0, float(np.max(np.abs(position)))):
        raise CardError("the position does not move: no stroke", source=raw.source,
                        **raw.at(0), expected="one pump stroke")
    if np.ptp(load) <= 1e-12 * max(1.0, float(np.max(np.abs(load)))):
        raise CardError("the load is constant: nothing drives the model", source=raw.source,
                        **raw.at(0))
    closed = bool(position[-1] == position[0] and load[-1] == load[0])
    spm_known = spm is not None or "time" in raw.columns
    if spm is None and "time" not in raw.columns:
        # no silent default: every downhole load, mass and damping depends on the period
        raise CardError("the card has no time column and no strokes per minute: its period "
                        "is unknown", source=raw.source, **raw.at(0),
                        expected="--spm N (or a '# spm: N' line, a time column, or 'spm' in "
                        "a JSON or MAT card)")
    if kinematics is not None and ("time" in raw.columns or "index" in raw.columns):
        if isinstance(kinematics, str):  # checked all the same (a typo is a typo)
            _motion(raw, kinematics)
        used = kinematics if isinstance(kinematics, str) else kinematics.description
        assumptions.append(f"kinematics {used!r} not used: the card has "
                           f"{'a time column' if 'time' in raw.columns else 'a sample index'}")
    for kind, what in (("time", "time"), ("index", "sample index")):
        if kind in raw.columns:
            _increasing(raw.columns[kind], raw, what)
    _check_strokes(raw, position)
    order = np.arange(position.size)
    if "time" in raw.columns:
        t, period, closed = _time_column(raw, raw.columns["time"],
                                         TIME_UNITS[units["time"].lower()], spm, closed)
    elif "index" in raw.columns:
        period = 60.0 / spm
        t = _time_index(raw, raw.columns["index"], period, closed)
    else:
        if closed:
            position, load, closed = position[:-1], load[:-1], False
        period = 60.0 / spm
        t, order, text = _time_kinematics(raw, position, period, kinematics or "harmonic")
        position, load = position[order], load[order]
        assumptions.append(f"no time in the card (sampled by position): time from {text}"
                           f"{'' if kinematics else ' (the default)'}; the card starts at "
                           "the bottom of the stroke")
    n = position.size - (1 if closed else 0)
    timed = "time" in raw.columns or "index" in raw.columns
    grid = (t if closed else np.append(t, period)) if timed else None
    _check_loop(raw, grid, position[:n], load[:n], order)
    return _close(raw, t, position, load, period, closed, units, assumptions, spm_known)


def _close(raw: _Raw, t: FloatArray, position: FloatArray, load: FloatArray, period: float,
           closed: bool, units: dict[str, str], assumptions: list[str],
           spm_known: bool) -> Card:
    if closed:
        t, position, load = t.copy(), position.copy(), load.copy()
        t[-1] = period
        position[-1], load[-1] = position[0], load[0]
    else:
        t = np.append(t, period)
        position = np.append(position, position[0])
        load = np.append(load, load[0])
    return Card(t=t, position=position, load=load, period=float(period), source=raw.source,
                position_unit=units["position"], load_unit=units["load"],
                closed_by_reader=not closed, notes=raw.notes,
                assumptions=tuple(assumptions), spm_known=spm_known, metadata=raw.metadata)


# ---------------------------------------------------------------------------
# public readers
# ---------------------------------------------------------------------------


def parse_card(
    text: str,
    *,
    source: str = "<card>",
    position_unit: str | None = None,
    load_unit: str | None = None,
    time_unit: str | None = None,
    spm: float | None = None,
    columns: Sequence[str] | str | None = None,
    kinematics: str | Motion | None = None,
) -> Card:
    """Parse the text of a card (see the module for the formats).

    Parameters
    ----------
    text : str
        Text (comma, semicolon, tab or space separated).
    source : str, keyword-only
        Name used in error messages.
    position_unit, load_unit, time_unit : str, optional, keyword-only
        Units when the file does not declare them; a file that declares a
        different unit is an error.  Default time unit: seconds; position and
        load: assumed ``in`` and ``lbf``, said in ``Card.assumptions``.
    spm : float, optional, keyword-only
        Strokes per minute, when the file does not declare them.
    columns : sequence of str or "a,b", optional, keyword-only
        Column order of a headerless file, e.g. ``"position,load"`` (a file
        with a header keeps its own, so that one option serves a folder).
    kinematics : str, optional, keyword-only
        For a card sampled by position: ``"harmonic"`` (default),
        ``"crank:R,ratio"``, a file (see the module) or a
        :class:`~ve_circuits.motion.Motion` (a pumping unit's linkage).  A card with a time
        column or sample index does not use it (and says so).

    Raises
    ------
    CardError
        Naming the file and line (see the module's refusals).
    """
    raw = _read_text(text, source, columns)
    return _build(raw, position_unit=position_unit, load_unit=load_unit,
                  time_unit=time_unit, spm=spm, kinematics=kinematics)


def read_card(
    path: str | Path,
    *,
    position_unit: str | None = None,
    load_unit: str | None = None,
    time_unit: str | None = None,
    spm: float | None = None,
    columns: Sequence[str] | str | None = None,
    kinematics: str | Motion | None = None,
) -> Card:
    """Read a card file: ``.json`` and ``.mat`` by their format, anything else as text.

    Options as for :func:`parse_card` (``columns`` applies to text only).

    Raises
    ------
    wells.cards.CardError
        The file is missing, too large, not UTF-8, or not a card (its
        columns, units or rows), naming the file and the line (a NetlistError).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as err:
        raise CardError(f"cannot read the card: {err.strerror}", source=str(path)) from None
    if size > MAX_CARD_BYTES:
        raise CardError(f"{size / 2**20:.0f} MiB: larger than a card can be "
                        f"({MAX_CARD_BYTES // 2**20} MiB)", source=str(path))
    opts = {"position_unit": position_unit, "load_unit": load_unit, "time_unit": time_unit,
            "spm": spm, "kinematics": kinematics}
    from ve_circuits.safeio import decode_text, read_input

    def refused(message: str, **where: str) -> CardError:
        return CardError(f"cannot read the card: {message}", **where)

    # one reader for every format: regular files only (no FIFO, device or symlink loop)
    data = read_input(path, what="a dynamometer card", limit=MAX_CARD_BYTES, error=refused)
    suffix = path.suffix.lower()
    if suffix == ".mat":
        return _build(_read_mat(data, str(path)), **opts)
    try:
        text = decode_text(data)
    except UnicodeDecodeError as err:
        raise CardError(f"not UTF-8 text (byte {err.start}): not a text card",
                        source=str(path)) from None
    if suffix == ".json":
        return _build(parse_json_card(text, source=str(path)), **opts)
    return parse_card(text, source=str(path), columns=columns, **opts)


def card_files(folder: str | Path) -> list[Path]:
    """The card files of a folder (:data:`CARD_SUFFIXES`), sorted by name."""
    return sorted(p for p in Path(folder).iterdir()
                  if p.is_file() and p.suffix.lower() in CARD_SUFFIXES)


def write_card(
    path: str | Path,
    t: FloatArray,
    position: FloatArray,
    load: FloatArray,
    *,
    position_unit: str = "in",
    load_unit: str = "lbf",
    spm: float | None = None,
    notes: tuple[str, ...] = (),
) -> None:
    """Write one stroke (SI arrays, without the closing sample) as a card file.

    ``t`` [s], ``position`` [m] and ``load`` [N] are converted to the units
    given; ``notes`` become comment lines.  Written atomically
    (:func:`ve_circuits.safeio.write_atomic`); an existing file is replaced.
    """
    pf = POSITION_UNITS[position_unit.lower()]
    lf = LOAD_UNITS[load_unit.lower()]
    out = [f"# {note}" for note in notes]
    out.append(f"# units: time=s, position={position_unit}, load={load_unit}")
    if spm is not None:
        out.append(f"# spm: {spm:.10g}")
    out.append("t,position,load")
    for ti, xi, fi in zip(t, position, load, strict=True):
        out.append(f"{ti:.6f},{_fmt_number(xi / pf)},{_fmt_number(fi / lf)}")
    from ve_circuits.safeio import write_atomic

    write_atomic(path, "\n".join(out) + "\n", force=True)  # an API call replaces
