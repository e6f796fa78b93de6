"""Directional surveys: the minimum-curvature method, dogleg severity and soft-string side loads.

A survey is a list of stations: measured depth ``MD`` along the hole,
inclination ``I`` from vertical and azimuth ``A`` from north.  Between two
stations the minimum-curvature method takes the hole to be a circular arc.
It uses the dogleg angle

    beta = 2 asin(sqrt(sin^2((I2 - I1)/2) + sin I1 sin I2 sin^2((A2 - A1)/2)))

(the haversine form of ``cos beta = cos(I2 - I1) - sin I1 sin I2 (1 - cos(A2 - A1))``,
which keeps its accuracy at small angles) and the ratio factor
``RF = (2 / beta) tan(beta / 2)``.  The displacements over the arc are

    dN = dMD/2 (sin I1 cos A1 + sin I2 cos A2) RF
    dE = dMD/2 (sin I1 sin A1 + sin I2 sin A2) RF
    dTVD = dMD/2 (cos I1 + cos I2) RF

and the dogleg severity is ``beta / dMD``.  These positions are exact for a
circular arc.

Side load on a rod segment (the soft-string model, after Johancsik et al. 1984):
a string under tension ``T`` and of buoyed weight ``w`` per length, over a
length ``dL`` whose inclination changes by ``dI`` and azimuth by ``dA``, bears
on the wall with

    N = sqrt((T dA sin I_mean)^2 + (w dL sin I_mean - T dI)^2)

For the in-plane part: in a build (``dI > 0``) the tension pulls the string to
the high side and gravity pulls it to the low side.  The Coulomb drag is
``mu N``, against the rod's motion.

Units: SI inside (m, rad, N).  The survey file states its units in its header
(``MD [ft]``, ``Inc [deg]``, ``Azi [deg]``, or a line of units under the names); a file
without them is refused.  A TVD column, when the export has one, is checked against the
minimum curvature of the stations.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ve_circuits.errors import AnalysisError, InputFileError
from ve_circuits.safeio import decode_text, read_input
from ve_circuits.units import FT, UNITS

__all__ = ["Survey", "hole_label", "minimum_curvature", "read_survey", "side_loads", "survey_at",
           "tvd_at"]

_LENGTH = {"m": UNITS["length"]["m"], "ft": UNITS["length"]["ft"],
           "feet": UNITS["length"]["ft"]}
_ANGLE = {"deg": math.pi / 180, "degree": math.pi / 180, "degrees": math.pi / 180,
          "rad": 1.0}


@dataclass(frozen=True)
class Survey:
    """Survey stations (SI): ``md`` [m] increasing, ``inc`` [rad] in [0, pi],
    ``azi`` [rad]; ``source`` names the file.  The minimum-curvature results:
    ``dogleg`` [rad] of each interval, ``north``, ``east``, ``tvd`` [m] at each
    station (from the first), ``dls`` [rad/m] of each interval."""

    md: np.ndarray
    inc: np.ndarray
    azi: np.ndarray
    source: str = "<survey>"

    def __post_init__(self) -> None:
        md, inc, azi = (np.asarray(x, dtype=float) for x in (self.md, self.inc, self.azi))
        if md.ndim != 1 or md.size < 2 or inc.shape != md.shape or azi.shape != md.shape:
            raise AnalysisError("a survey needs at least 2 stations of (md, inc, azi)")
        if not (np.all(np.isfinite(md)) and np.all(np.isfinite(inc))
                and np.all(np.isfinite(azi))):
            raise AnalysisError(f"{self.source}: survey values must be finite")
        if np.any(np.diff(md) <= 0):
            raise AnalysisError(f"{self.source}: measured depth must increase station to "
                                "station")
        if np.any(inc < 0) or np.any(inc > math.pi):
            raise AnalysisError(f"{self.source}: inclination must be within 0..180 deg")

    @property
    def dogleg(self) -> np.ndarray:
        return minimum_curvature(self.md, self.inc, self.azi)[0]

    @property
    def dls(self) -> np.ndarray:
        return self.dogleg / np.diff(np.asarray(self.md, dtype=float))

    @property
    def positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(north, east, tvd)`` [m] at every station, from the first."""
        return minimum_curvature(self.md, self.inc, self.azi)[1:]


def hole_label(source: str, tvd: float, friction: float, drag: float) -> str:
    """One line naming a deviated well's hole for a figure: the survey file, the pump's
    TVD ``tvd`` [m], the friction coefficient and the drag's work ``drag`` [J] a stroke
    (in J and in*lbf).

    >>> hole_label("/data/well 7.csv", 1000 * FT, 0.2, 1000.0)
    'deviated: well 7.csv, pump TVD 1,000 ft, mu 0.2, drag 1,000 J, 8,851 in*lbf a stroke'
    """
    from ve_circuits.units import IN, LBF

    return (f"deviated: {Path(source).name}, pump TVD {tvd / FT:,.0f} ft, mu {friction:g}, "
            f"drag {drag:,.0f} J, {drag / (IN * LBF):,.0f} in*lbf a stroke")


def minimum_curvature(md, inc, azi):
    """Dogleg angles and station positions by the minimum-curvature method.

    Returns ``(dogleg, north, east, tvd)``: ``dogleg`` (n-1,) [rad], the rest (n,) [m].

    Examples
    --------
    A quarter circle of radius 100 m from vertical to horizontal, due east:

    >>> md = np.array([0.0, 50 * np.pi])
    >>> beta, n, e, tvd = minimum_curvature(md, np.array([0.0, np.pi / 2]),
    ...                                     np.full(2, np.pi / 2))
    >>> round(float(beta[0]), 12), round(float(e[-1]), 9), round(float(tvd[-1]), 9)
    (1.570796326795, 100.0, 100.0)
    """
    md, inc, azi = (np.asarray(x, dtype=float) for x in (md, inc, azi))
    i1, i2, a1, a2 = inc[:-1], inc[1:], azi[:-1], azi[1:]
    h = np.sin((i2 - i1) / 2) ** 2 + np.sin(i1) * np.sin(i2) * np.sin((a2 - a1) / 2) ** 2
    beta = 2 * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))
    small = beta < 1e-4
    rf = np.where(small, 1 + beta ** 2 / 12 + beta ** 4 / 120,
                  2 / np.where(small, 1.0, beta) * np.tan(beta / 2))
    half = np.diff(md) / 2 * rf
    dn = half * (np.sin(i1) * np.cos(a1) + np.sin(i2) * np.cos(a2))
    de = half * (np.sin(i1) * np.sin(a1) + np.sin(i2) * np.sin(a2))
    dv = half * (np.cos(i1) + np.cos(i2))
    zero = np.zeros(1)
    return (beta, np.concatenate([zero, np.cumsum(dn)]), np.concatenate([zero, np.cumsum(de)]),
            np.concatenate([zero, np.cumsum(dv)]))


def survey_at(survey: Survey, md: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inclination and azimuth [rad] at measured depths ``md`` on the minimum-curvature arcs.

    On each arc the direction turns uniformly through the dogleg (a spherical
    interpolation of the unit tangents); beyond the last station the hole is straight.

    >>> s = Survey(np.array([0.0, 100.0]), np.array([0.0, 0.5]), np.zeros(2))
    >>> inc, _ = survey_at(s, np.array([50.0]))
    >>> round(float(inc[0]), 12)
    0.25
    """
    md = np.clip(np.asarray(md, dtype=float), survey.md[0], survey.md[-1])
    k = np.clip(np.searchsorted(survey.md, md, side="right") - 1, 0, survey.md.size - 2)
    frac = (md - survey.md[k]) / (survey.md[k + 1] - survey.md[k])

    def tangent(i):
        return np.stack([np.sin(survey.inc[i]) * np.cos(survey.azi[i]),
                         np.sin(survey.inc[i]) * np.sin(survey.azi[i]), np.cos(survey.inc[i])])

    t1, t2 = tangent(k), tangent(k + 1)
    beta = survey.dogleg[k]
    s = np.sin(beta)
    w1 = np.where(beta > 1e-12, np.sin((1 - frac) * beta) / np.where(s == 0, 1, s), 1 - frac)
    w2 = np.where(beta > 1e-12, np.sin(frac * beta) / np.where(s == 0, 1, s), frac)
    t = w1 * t1 + w2 * t2
    t = t / np.linalg.norm(t, axis=0)
    inc = np.arccos(np.clip(t[2], -1.0, 1.0))
    azi = np.where(np.hypot(t[0], t[1]) > 1e-15, np.arctan2(t[1], t[0]) % (2 * math.pi),
                   survey.azi[k])
    return inc, azi


def tvd_at(survey: Survey, md: float) -> float:
    """True vertical depth [m] at measured depth ``md`` (minimum curvature to that point).

    >>> s = Survey(np.array([0.0, 100.0, 300.0]), np.array([0.0, 0.0, np.pi / 3]),
    ...            np.zeros(3))
    >>> # 100 m, then a 60 deg arc of 200 m (radius 600 / pi): 100 + 300 sqrt(3) / pi
    >>> tvd_at(s, 100.0), round(tvd_at(s, 300.0), 9)
    (100.0, 265.398668627)
    """
    inside = survey.md < md
    inc, azi = survey_at(survey, np.array([md]))
    _, _, _, tvd = minimum_curvature(np.append(survey.md[inside], md),
                                     np.append(survey.inc[inside], inc),
                                     np.append(survey.azi[inside], azi))
    return float(tvd[-1])


def side_loads(survey: Survey, ends: np.ndarray, *, tension: np.ndarray,
               weight: np.ndarray | float) -> np.ndarray:
    """Soft-string side load [N] on each rod segment between measured depths ``ends``.

    Parameters
    ----------
    survey : the hole.
    ends : (n+1,) measured depths [m] of the segment ends, increasing.
    tension : (n,) axial tension [N] in each segment (positive in tension).
    weight : buoyed weight per length [N/m], one value or one per segment.

    Examples
    --------
    A weightless string at 1000 N over a 0.1 rad build bears 100 N:

    >>> s = Survey(np.array([0.0, 100.0]), np.array([0.2, 0.3]), np.zeros(2))
    >>> round(float(side_loads(s, np.array([0.0, 100.0]), tension=np.array([1000.0]),
    ...                        weight=0.0)[0]), 9)
    100.0
    """
    ends = np.asarray(ends, dtype=float)
    if ends.ndim != 1 or ends.size < 2 or np.any(np.diff(ends) <= 0):
        raise AnalysisError("segment ends must be an increasing list of measured depths")
    tension = np.asarray(tension, dtype=float)
    if tension.shape != (ends.size - 1,):
        raise AnalysisError(f"tension needs one value per segment ({ends.size - 1})")
    inc, azi = survey_at(survey, ends)
    d_inc = np.diff(inc)
    d_azi = (np.diff(azi) + math.pi) % (2 * math.pi) - math.pi
    mean = (inc[:-1] + inc[1:]) / 2
    w = np.broadcast_to(np.asarray(weight, dtype=float), tension.shape)
    lateral = tension * d_azi * np.sin(mean)
    in_plane = w * np.diff(ends) * np.sin(mean) - tension * d_inc
    return np.hypot(lateral, in_plane)


#: Column names a survey export uses, as read (lower case, ``_ . -`` as spaces): the
#: three a survey needs, and a TVD column checked against them when it has a unit.
_COLUMNS = {"md": ("md", "measured depth", "meas depth", "mdepth"),
            "inc": ("inc", "incl", "inclination"),
            "azi": ("az", "azi", "azim", "azimuth", "azm"),
            "tvd": ("tvd", "true vertical depth")}
_SHOWN = {"md": "MD", "inc": "Inc", "azi": "Azi", "tvd": "TVD"}
_EXPECTED = ("a header naming MD, Inc and Azi with units, e.g. 'MD [ft], Inc [deg], Azi "
             "[deg]' ('MD (ft)', 'MD_ft', 'Measured Depth (m)', 'Inc (°)' too, or the "
             "units on a line of their own under the names; units ft or m, deg or rad; "
             "other columns such as TVD, N/S, E/W, DLS may follow; columns separated by "
             "commas, semicolons, tabs or spaces)")


def _name_unit(cell: str) -> tuple[str, str | None]:
    """A header cell as ``(name, unit)``: ``MD [ft]``, ``MD (ft)``, ``MD_ft``, ``MD ft``.

    >>> _name_unit("Measured Depth (ft)"), _name_unit("Inc_deg"), _name_unit("Azi")
    (('measured depth', 'ft'), ('inc', 'deg'), ('azi', None))
    """
    text = cell.strip().lower().replace("\u00b0", " deg")
    m = re.fullmatch(r"(.*?)\s*[\[(]\s*([a-z]+)\s*[\])]", text)
    name, unit = (m.group(1), m.group(2)) if m else (text, None)
    if m is None:
        m = re.fullmatch(r"(.*?)[\s_]+([a-z]+)", text)
        if m and (m.group(2) in _LENGTH or m.group(2) in _ANGLE):
            name, unit = m.group(1), m.group(2)
    return " ".join(re.sub(r"[_.\-]", " ", name).split()), unit


def _columns(cells: list[str], where: dict) -> tuple[dict[str, int], list[str | None]]:
    """The index of the MD, Inc, Azi (and TVD) columns, and every column's unit."""
    found: dict[str, int] = {}
    units: list[str | None] = []
    for i, cell in enumerate(cells):
        name, unit = _name_unit(cell)
        units.append(unit)
        for key, names in _COLUMNS.items():
            if name in names:
                if key in found:
                    raise InputFileError(f"two {_SHOWN[key]} columns ({cells[found[key]]!r} "
                                         f"and {cell.strip()!r})", expected=_EXPECTED,
                                         **where)
                found[key] = i
    missing = [_SHOWN[k] for k in ("md", "inc", "azi") if k not in found]
    if missing:
        shown = ", ".join(repr(c.strip()[:40]) for c in cells[:8])
        more = f", ... {len(cells)} columns in all" if len(cells) > 8 else ""
        raise InputFileError(f"no {' or '.join(missing)} column in the header ({shown}{more})",
                             expected=_EXPECTED, **where)
    return found, units


def _factors(found: dict[str, int], units: list[str | None], cells: list[str],
             where: dict) -> dict[str, float]:
    """The SI factor of each found column from its unit (TVD left out when it has none)."""
    factors = {}
    for key, i in found.items():
        table = _ANGLE if key in ("inc", "azi") else _LENGTH
        unit = units[i]
        if unit is None and key == "tvd":
            continue
        if unit is None or unit not in table:
            raise _unit_needed(cells[i], unit, table, where)
        factors[key] = table[unit]
    return factors


def _unit_needed(cell: str, unit: str | None, table: dict, where: dict) -> InputFileError:
    """The refusal of a column without a unit, or with ``unit`` not in ``table``."""
    return InputFileError(f"survey column {cell.strip()!r}: name and unit needed"
                          + (f" (unit {unit!r} is not one of {', '.join(table)})"
                             if unit else ""), expected=_EXPECTED, **where)


#: The deepest a station may be [m]: deeper than any well drilled (12.3 km).
MAX_MD = 15_000.0
#: The sharpest bend a survey may hold: 100 deg per 100 ft (a short-radius lateral builds
#: 1-3 deg/ft only over a few feet; rods run in holes under ~15 deg/100 ft).  Sharper is
#: a misread station (a duplicated depth, an inclination in the azimuth's column).
MAX_DLS = math.radians(100.0) / (100 * FT)


def _delimiter(header: str) -> str | None:
    """The column separator of a field export: comma, semicolon (decimal commas then
    read as points), tab, or None: runs of spaces (a text report's aligned columns)."""
    for sep in (",", ";", "\t"):
        if sep in header:
            return sep
    return None


def _cells(body: str, sep: str | None, *, header: bool = False) -> list[str]:
    """The cells of a line.  Aligned columns (``sep`` None): a header splits at runs of
    two or more spaces when that gives three cells or more, else at every space with a
    bracketed unit joined to the name before it (``MD (ft) Inc (deg)``); a data line at
    every run of spaces.

    >>> _cells("Measured Depth (ft)   Inc (deg)   Azi (deg)", None, header=True)
    ['Measured Depth (ft)', 'Inc (deg)', 'Azi (deg)']
    >>> _cells("MD (ft) Inc (deg) Azi (deg) TVD", None, header=True)
    ['MD (ft)', 'Inc (deg)', 'Azi (deg)', 'TVD']
    """
    if sep is not None:
        return body.split(sep)
    if not header:
        return body.split()
    wide = re.split(r"\s{2,}", body.strip())
    if len(wide) >= 3:
        return wide
    cells: list[str] = []
    for word in body.split():
        if cells and re.fullmatch(r"[\[(][^\])]*[\])]", word):
            cells[-1] += " " + word
        else:
            cells.append(word)
    return cells


def _station(cells: list[str], sep: str, header: tuple[dict[str, int], dict[str, float]],
             where: dict) -> tuple:
    """``(md, inc, azi, tvd or nan)`` in SI from one station line."""
    found, factors = header
    keys = [k for k in ("md", "inc", "azi", "tvd") if k in factors]
    if "tvd" in keys and (len(cells) <= found["tvd"] or not cells[found["tvd"]].strip()):
        keys.remove("tvd")  # a station the export gave no TVD (a tie-in line): not checked
    try:
        values = [float(cells[found[k]].replace(",", ".") if sep != "," else cells[found[k]])
                  for k in keys]
    except (ValueError, IndexError):
        values = []
    if len(values) != len(keys) or not all(math.isfinite(v) for v in values):
        raise InputFileError(f"a survey station needs finite numbers under "
                             f"{', '.join(_SHOWN[k] for k in keys)}",
                             expected="e.g. 1200,3.5,47", **where)
    md, inc, azi, *tvd = (v * factors[k] for v, k in zip(values, keys, strict=True))
    if not 0 <= md <= MAX_MD:
        raise InputFileError(f"measured depth {md / FT:,.6g} ft ({md:.6g} m) outside "
                             f"0..{MAX_MD / FT:,.0f} ft ({MAX_MD:,.0f} m; no well is deeper "
                             "than 12.3 km)", expected="a station's MD", **where)
    if not 0 <= inc <= math.pi:
        raise InputFileError("inclination outside 0..180 deg",
                             expected="an inclination from vertical in 0..180 deg", **where)
    if tvd and not abs(tvd[0]) <= MAX_MD:
        raise InputFileError(f"TVD {tvd[0] / FT:,.6g} ft ({tvd[0]:.6g} m) beyond "
                             f"{MAX_MD / FT:,.0f} ft ({MAX_MD:,.0f} m)",
                             expected="a station's TVD, or none", **where)
    return md, inc, azi, tvd[0] if tvd else math.nan


def _is_unit_row(cells: list[str], found: dict[str, int]) -> bool:
    """A line of units under a header of names (``ft, deg, deg``): no number under MD,
    Inc and Azi, and a word under one of them at least."""
    def kind(i: int) -> str:
        cell = cells[i].strip() if i < len(cells) else ""
        try:
            float(cell.replace(",", "."))
        except ValueError:
            return "word" if cell else "blank"
        return "number"

    kinds = [kind(i) for k, i in found.items() if k != "tvd"]
    return "number" not in kinds and "word" in kinds


#: How far a survey's own TVD column may stray from the minimum-curvature TVD of its MD,
#: Inc and Azi (both from the first station): 1 ft and 0.2 % of the MD below it.  Rounded
#: exports stay well inside (Inc to 0.01 deg over 10,000 ft: under 1.3 ft); a column in
#: other units, swapped columns or another hole do not.
TVD_SLACK = (1.0 * FT, 2e-3)


def _stations(text: str, name: str) -> tuple[list[tuple], list[tuple[int, str]]]:
    """The station rows ``(md, inc, azi, tvd)`` [SI] of a survey text, with their lines."""
    header, sep, pending, rows, lines, spans = None, ",", None, [], [], []
    for line_no, line in enumerate(text.splitlines(), start=1):
        body = line.strip()
        if not body or body.startswith("#"):
            continue
        where = {"source": name, "line": line_no, "text": line}
        if header is None and pending is None:
            sep = _delimiter(body)
            cells = _cells(body, sep, header=True)
            spans = _spans(line, cells) if sep is None else []
            found, units = _columns(cells, where)
            if all(units[i] is None for k, i in found.items() if k != "tvd"):
                pending = (found, cells, where)  # the units may be on the next line
                continue
            header = (found, _factors(found, units, cells, where))
            continue
        if pending is not None:
            found, cells, first = pending
            pending = None
            if not _is_unit_row(_aligned(line, sep, spans, where), found):
                i = next(i for k, i in found.items() if k != "tvd")  # numbers: no units
                raise _unit_needed(cells[i], None, _LENGTH, first)
            units = [u.strip().lower().replace("\u00b0", "deg").strip("[]() ") or None
                     for u in _aligned(line, sep, spans, where)]
            header = (found, _factors(found, units + [None] * len(cells), cells, where))
            continue
        row = _station(_aligned(line, sep, spans, where), sep, header, where)
        if rows and row[0] <= rows[-1][0]:
            raise InputFileError("measured depth does not increase",
                                 expected="an MD beyond the station before", **where)
        rows.append(row)
        lines.append((line_no, line))
    return rows, lines


def _spans(line: str, cells: list[str]) -> list[tuple[int, int]]:
    """Where each of a header's ``cells`` stands in its ``line`` (first to last)."""
    spans, at = [], 0
    for cell in cells:
        start = line.index(cell.strip(), at)
        at = start + len(cell.strip())
        spans.append((start, at))
    return spans


def _aligned(line: str, sep: str | None, spans: list[tuple[int, int]],
             where: dict) -> list[str]:
    """A line's cells.  In aligned columns (``sep`` None) a line with as many values as
    the header has names takes them in order; one with fewer (a blank cell: a tie-in
    station without a TVD) puts each value under the header name it stands under, and
    refuses a value under none or two under one: a value is never read under another
    column's name."""
    if sep is not None:
        return line.strip().split(sep)
    words = [(m.start(), m.end(), m.group()) for m in re.finditer(r"\S+", line)]
    if len(words) == len(spans):
        return [w[2] for w in words]
    cells = [""] * len(spans)
    for start, end, word in words:
        overlap = [min(end, b) - max(start, a) for a, b in spans]
        k = int(np.argmax(overlap))
        if overlap[k] <= 0 or cells[k]:
            raise InputFileError(
                f"{len(words)} values on a line under a header of {len(spans)} columns "
                f"(columns separated by spaces), and {word!r} stands under "
                + ("no column's name" if overlap[k] <= 0 else "a name that has a value"),
                expected="each value under its column's name, or commas or tabs between "
                "the columns", **where)
        cells[k] = word
    return cells


def _check_tvd(survey: Survey, tvd: np.ndarray, lines: list[tuple[int, str]]) -> None:
    """Refuse a TVD column that the stations' own minimum curvature contradicts."""
    if np.all(np.isnan(tvd)):
        return
    own = survey.positions[2]
    slack = TVD_SLACK[0] + TVD_SLACK[1] * (survey.md - survey.md[0])
    off = np.abs((tvd - tvd[0]) - (own - own[0]))
    bad = np.flatnonzero(off > slack)
    if bad.size:
        k = int(bad[0])
        raise InputFileError(
            f"the survey's TVD column says {(tvd[k] - tvd[0]) / FT:,.1f} ft below the first "
            f"station at MD {survey.md[k] / FT:,.1f} ft; minimum curvature of its MD, Inc "
            f"and Azi gives {(own[k] - own[0]) / FT:,.1f} ft (more than "
            f"{slack[k] / FT:,.1f} ft apart: a column in other units, swapped columns or "
            "another hole?)", source=survey.source, line=lines[k][0], text=lines[k][1],
            expected="a TVD column that agrees with the stations, or none")


def read_survey(path: str | Path) -> Survey:
    """A survey CSV as the field exports it: a header with units, then one station a line.

    The header names the MD, inclination and azimuth columns with their units
    (``MD [ft]``, ``MD (ft)``, ``MD_ft``, ``Measured Depth (m)``, ``Inc (°)``, or names
    with the units on the next line); other columns may follow and are skipped, but a
    TVD column with a unit is checked against the minimum curvature of the stations
    (:data:`TVD_SLACK`).  Columns are separated by commas, semicolons (a decimal comma
    is then read as a point), tabs or spaces (a text report's aligned columns: every
    line then has as many values as the header has names); lines starting with ``#``
    and blank lines are skipped.

    Raises
    ------
    InputFileError
        At its line: a header without units, a row without numbers under MD, Inc, Azi,
        a measured depth that does not increase or lies beyond :data:`MAX_MD`, an
        inclination outside 0..180 deg, a bend sharper than :data:`MAX_DLS`, a hole
        that rises above the surface, a TVD column that the stations contradict; a file
        that is not text.
    """
    name = str(path)
    try:
        text = decode_text(read_input(path, what="a survey CSV file"))
    except UnicodeDecodeError as err:  # binary, or another encoding: not a survey
        raise InputFileError(f"not text (UTF-8 or UTF-16): {err.reason} at byte {err.start}",
                             source=name, expected="a survey CSV file (text)") from None
    rows, lines = _stations(text, name)
    if len(rows) < 2:
        raise InputFileError("a survey needs at least two stations", source=name,
                             expected="a header and two or more station lines")
    md, inc, azi, tvd = (np.array(col) for col in zip(*rows, strict=True))
    survey = Survey(md, inc, azi, source=name)
    dls = survey.dls
    if np.any(dls > MAX_DLS):
        k = int(np.argmax(dls > MAX_DLS))
        raise InputFileError(
            f"a bend of {math.degrees(dls[k]) * 100 * FT:,.4g} deg/100 ft between MD "
            f"{md[k] / FT:,.1f} and {md[k + 1] / FT:,.1f} ft: sharper than "
            f"{math.degrees(MAX_DLS) * 100 * FT:.0f} deg/100 ft, not a drilled hole "
            "(a duplicated depth, or a value in the wrong column?)", source=name,
            line=lines[k + 1][0], text=lines[k + 1][1], expected="a station the hole can reach")
    _check_rise(survey, lines)
    _check_tvd(survey, tvd, lines)
    return survey


def _check_rise(survey: Survey, lines: list[tuple[int, str]]) -> None:
    """Refuse a hole that climbs out of the ground: a station higher than the first by
    more than the first's MD (the most a tie-in station can lie below the surface)."""
    up = survey.positions[2]
    above = (up[0] - up) - survey.md[0]
    bad = np.flatnonzero(above > 1e-9 * max(float(survey.md[-1]), 1.0))
    if bad.size:
        k = int(bad[0])
        raise InputFileError(
            f"the hole rises {above[k] / FT:,.1f} ft above the surface at MD "
            f"{survey.md[k] / FT:,.1f} ft (by minimum curvature of its MD, Inc and Azi): no "
            "hole climbs out of the ground (an inclination over 90 deg held too long, or "
            "a value in the wrong column?)", source=survey.source, line=lines[k][0],
            text=lines[k][1], expected="stations below the surface")
