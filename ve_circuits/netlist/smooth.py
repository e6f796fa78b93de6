"""The options of the smooth nonlinear element lines: springs, dashpots, orifices, gas chambers.

A spring, dashpot, hydraulic resistance or compliance line that gives ``key=value``
options instead of a value is the smooth nonlinear kind of the same letter
(docs/nonlinear.md, "Smooth kinds"):

* ``K1 A B poly=k1,k2,k3...`` -- ``f = k1 e + k2 e^2 + k3 e^3 + ...`` [N], ``e = x(A) - x(B)``
  [m]; it must increase with ``e`` everywhere (checked: ``k1 > 0`` and ``f'`` has no real
  root);
* ``K1 A B table=e1:f1,e2:f2,...`` or ``table=FILE.csv`` -- force against stretch, a
  monotone cubic (PCHIP) through the points, straight beyond the ends; both columns
  strictly increasing;
* ``D1 A B poly=c1,c2,...`` -- ``f = sign(w) (c1 |w| + c2 |w|^2 + ...)`` [N], ``w = v(A) - v(B)``
  [m/s]; every ``c_i >= 0``, one of them > 0;  ``D1 A B table=...`` as the spring's, the
  velocity column through 0 with force 0;
* ``R1 A B quad=k [lam=R]`` (hydraulic) -- ``dp = R Q + k Q |Q|`` [Pa], ``k`` [Pa s^2/m^6] > 0,
  ``R`` [Pa s/m^3] >= 0;
* ``C1 A V=V0 p0=P0 [n=N]`` (hydraulic, node A to the reservoir) -- a gas chamber: gas of
  volume ``V0`` [m^3] at gauge pressure ``P0`` [Pa] at ``t = 0``, ``p V^n = const``
  (absolute), ``1 <= n <= 1.67`` (1 isothermal, the default; 1.4 adiabatic air).

The law rides in the element's :class:`~ve_circuits.netlist.parser.SourceSpec`: tag
``POLY``, ``TABLE`` (points flattened ``e1, f1, e2, f2 ...``), ``ORIFICE`` (``lam``) or
``GAS`` (``p0, n``); the value is ``k1``/``c1``, the table's first force, ``k`` or ``V0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ve_circuits.units import STANDARD_ATMOSPHERE

__all__ = ["ATMOSPHERE", "MAX_TABLE_POINTS", "SMOOTH_KEYS", "describe", "read_table",
           "smooth_options"]

ATMOSPHERE = STANDARD_ATMOSPHERE  #: [Pa]: gauge + this = absolute (units.py)
MAX_TABLE_POINTS = 10_000  #: a table with more points is refused before it is read further

#: The options of each smooth kind, by its noun.
SMOOTH_KEYS = {
    "nonlinear spring": ("poly", "table"),
    "nonlinear dashpot": ("poly", "table"),
    "quadratic orifice": ("quad", "lam"),
    "gas chamber": ("v", "p0", "n"),
}


def _finite(value: float | None, what: str, loc: Any, usage: str, *, positive: bool,
            zero: bool = True) -> None:
    if value is None:
        raise loc.error(f"{what} needs a number (a parameter with a value)", expected=usage)
    negative = value <= 0 if not zero else value < 0
    if not math.isfinite(value) or (positive and negative):
        want = "> 0" if not zero else ">= 0"
        raise loc.error(f"{what} must be finite{' and ' + want if positive else ''}, got "
                        f"{value:.6g}", expected=usage)


def smooth_options(noun: str, name: str, raw: Mapping[str, str], loc: Any, usage: str,
                   number: Callable[[str, str], float | None], base: Path | None, *,
                   locate: Callable[[str, int, str], Any] | None = None):
    """The value, spec tag and spec arguments of a smooth kind's line from its options.

    ``raw`` maps each key to its text; ``number(text, what)`` evaluates one number at the
    line (parameters and suffixes as everywhere); ``locate(file, line, text)`` makes the
    location of a table file's line (the parser's ``Location``).

    Raises
    ------
    NetlistError
        At the line (or at the table file's line): an unknown or missing key, a value
        that is not finite or has the wrong sign, a polynomial spring that does not
        increase everywhere, a table that is not strictly increasing, ``n`` outside
        [1, 1.67].

    Examples
    --------
    >>> smooth_options("nonlinear spring", "K1", {"poly": "1e3,0,5e6"}, None, "",
    ...                lambda text, what: float(text), None)
    (1000.0, 'POLY', (1000.0, 0.0, 5000000.0))
    """
    keys = SMOOTH_KEYS[noun]
    unknown = sorted(set(raw) - set(keys))
    if unknown:
        raise loc.error(f"{noun} {name} has no option {unknown[0]!r} (its options: "
                        f"{', '.join(keys)})", expected=usage)
    if noun == "gas chamber":
        return _gas(name, raw, loc, usage, number)
    if noun == "quadratic orifice":
        return _orifice(name, raw, loc, usage, number)
    if len(raw) != 1:
        raise loc.error(f"{noun} {name} takes one of poly= or table=", expected=usage)
    if "poly" in raw:
        coeffs = [number(t, f"coefficient {i + 1} of {noun} {name}")
                  for i, t in enumerate(raw["poly"].split(","))]
        for i, c in enumerate(coeffs):
            _finite(c, f"coefficient {i + 1} of {noun} {name}", loc, usage, positive=False)
        _check_poly(noun, name, coeffs, loc, usage)
        return coeffs[0], "POLY", tuple(coeffs)
    points = _points(raw["table"], noun, name, loc, usage, number, base, locate)
    flat = tuple(v for point in points for v in point)
    return points[0][1], "TABLE", flat


def _check_poly(noun: str, name: str, coeffs: list, loc: Any, usage: str) -> None:
    import numpy as np

    if len(coeffs) > 12:
        raise loc.error(f"{noun} {name}: {len(coeffs)} coefficients (at most 12)",
                        expected=usage)
    if noun == "nonlinear dashpot":
        if any(c < 0 for c in coeffs) or not any(c > 0 for c in coeffs):
            raise loc.error(f"{noun} {name}: every coefficient must be >= 0 and one > 0 (the "
                            "force sign(w) sum c_i |w|^i resists the motion)", expected=usage)
        return
    if not coeffs[0] > 0:
        raise loc.error(f"{noun} {name}: the linear coefficient k1 must be > 0, got "
                        f"{coeffs[0]:.6g} (a spring's force rises with its stretch)",
                        expected=usage)
    derivative = [i * c for i, c in enumerate([0.0, *coeffs])][1:]
    roots = np.roots(derivative[::-1]) if len(derivative) > 1 and any(derivative[1:]) else []
    real = [float(r.real) for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r))]
    if real:
        raise loc.error(
            f"{noun} {name} is not monotone: its force stops rising at stretch "
            f"{min(real, key=abs):.6g} m (a softening spring turns back there); give its "
            "force over the range it is used as a table", expected="a force that rises with "
            "the stretch everywhere (k1 > 0 and no real root of f')")


def _points(text: str, noun: str, name: str, loc: Any, usage: str, number, base, locate):
    """The table's points, inline ``e:f,...`` or from a CSV file, strictly increasing."""
    if ":" in text:
        points = []
        for i, item in enumerate(text.split(",")):
            x, sep, y = item.partition(":")
            if not sep:
                raise loc.error(f"{noun} {name}: table point {i + 1} {item[:30]!r} is not "
                                "x:f", expected=usage)
            points.append((number(x, f"table point {i + 1} of {name}"),
                           number(y, f"table point {i + 1} of {name}")))
        where = [loc] * len(points)
    else:
        points, where = read_table(text, loc, base, what=f"the table of {noun} {name}",
                                   locate=locate)
    if len(points) < 2:
        raise loc.error(f"{noun} {name}: a table needs at least two points", expected=usage)
    if len(points) > MAX_TABLE_POINTS:
        raise loc.error(f"{noun} {name}: {len(points)} table points (at most "
                        f"{MAX_TABLE_POINTS:,})", expected=usage)
    for (x, y), at in zip(points, where, strict=True):
        _finite(x, f"table point of {name}", at, usage, positive=False)
        _finite(y, f"table point of {name}", at, usage, positive=False)
    for (x0, y0), (x1, y1), at in zip(points, points[1:], where[1:], strict=False):
        if not (x1 > x0 and y1 > y0):
            raise at.error(f"{noun} {name}: the table is not strictly increasing ({x0:.6g}, "
                           f"{y0:.6g}) -> ({x1:.6g}, {y1:.6g}): a force law must rise with "
                           "its stretch or velocity", expected="both columns strictly "
                           "increasing")
    if noun == "nonlinear dashpot":
        at0 = [y for x, y in points if x == 0]
        if not at0 or at0[0] != 0:
            raise loc.error(f"{noun} {name}: a dashpot's table must pass through velocity 0 "
                            "with force 0 (a dashpot at rest carries no force)",
                            expected="a point 0:0")
    return points


def read_table(path_text: str, loc: Any, base: Path | None, *, what: str,
               locate: Callable[[str, int, str], Any] | None):
    """Points ``(x, f)`` of a two-column CSV (``#`` comments, an optional header) and the
    location of each, for FILE:LINE errors.

    Raises
    ------
    NetlistError
        The file cannot be read (at the netlist line), or a row is not two numbers (at the
        file's line).
    """
    from ve_circuits.errors import InputFileError, NetlistError
    from ve_circuits.safeio import decode_text, read_input

    if locate is None:
        raise loc.error(f"{what}: a table file needs the parser's locations",
                        expected="an inline table")

    path = Path(path_text)
    if not path.is_absolute() and base is not None:
        path = base / path
    try:
        text = decode_text(read_input(path, what=what, limit=2_000_000))
    except (InputFileError, NetlistError) as err:
        raise loc.error(f"{what}: {path}: {getattr(err, 'message', err)}",
                        expected="a readable two-column CSV file") from None
    points, where = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        at = locate(str(path), number, line)
        cells = [c.strip() for c in body.replace(";", ",").split(",")]
        try:
            row = [float(c) for c in cells]
        except ValueError:
            if not points and not where:  # one header row
                where.append(None)
                continue
            raise at.error(f"{what}: a row that is not two numbers", expected="x, f") from None
        if len(row) != 2:
            raise at.error(f"{what}: {len(row)} columns", expected="two columns: x, f")
        points.append((row[0], row[1]))
        where.append(at)
        if len(points) > MAX_TABLE_POINTS:
            raise at.error(f"{what}: more than {MAX_TABLE_POINTS:,} points",
                           expected="a shorter table")
    return points, [w for w in where if w is not None]


def _orifice(name, raw, loc, usage, number):
    if "quad" not in raw:
        raise loc.error(f"quadratic orifice {name} has no coefficient quad=k "
                        "(dp = k Q|Q|)", expected=usage)
    k = number(raw["quad"], f"orifice coefficient of {name}")
    lam = number(raw.get("lam", "0"), f"laminar resistance of {name}")
    _finite(k, f"orifice coefficient quad of {name}", loc, usage, positive=True, zero=False)
    _finite(lam, f"laminar resistance lam of {name}", loc, usage, positive=True)
    return k, "ORIFICE", (lam,)


def _gas(name, raw, loc, usage, number):
    for key in ("v", "p0"):
        if key not in raw:
            raise loc.error(f"gas chamber {name} has no {key.upper() if key == 'v' else key}=",
                            expected=usage)
    volume = number(raw["v"], f"gas volume of {name}")
    p0 = number(raw["p0"], f"gas pressure of {name}")
    n = number(raw.get("n", "1"), f"polytropic exponent of {name}")
    _finite(volume, f"gas volume V of {name}", loc, usage, positive=True, zero=False)
    _finite(p0, f"gauge pressure p0 of {name}", loc, usage, positive=False)
    _finite(n, f"polytropic exponent n of {name}", loc, usage, positive=True)
    if not p0 > -ATMOSPHERE:
        raise loc.error(f"gas chamber {name}: p0 = {p0:.6g} Pa gauge is at or below vacuum",
                        expected="p0 > -101325 Pa (gauge)")
    if not 1.0 <= n <= 1.67:
        raise loc.error(f"gas chamber {name}: n = {n:.6g} is outside [1, 1.67] (1 isothermal, "
                        "1.4 adiabatic air, 1.67 monatomic)", expected="1 <= n <= 1.67")
    return volume, "GAS", (p0, n)


def describe(element: Any, *, lines: bool = False) -> str:
    """A smooth element's law in the line's own words, for drawings and reports
    (``lines``: a long one on two lines, as a drawing's label sits beside its symbol).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> describe(parse_netlist("M1 a 1\\nK1 a 0 poly=1e3,0,5e6").element("K1"))
    'poly=1000,0,5e+06 (N, m)'
    >>> gas = parse_netlist(".domain hydraulic\\nC1 a V=1e-4 p0=1e5 n=1.4").element("C1")
    >>> print(describe(gas, lines=True))
    V=0.0001 m^3
    p0=1e+05 Pa n=1.4
    """
    cut = "\n" if lines else " "
    tag = element.source.kind
    args = [float(a) for a in element.source.args]
    if tag == "POLY":
        unit = "(N, m)" if element.kind.noun == "nonlinear spring" else "(N, m/s)"
        return "poly=" + ",".join(f"{a:.4g}" for a in args) + f" {unit}"
    if tag == "TABLE":
        return f"table of {len(args) // 2} points, {args[0]:.4g}..{args[-2]:.4g}"
    if tag == "ORIFICE":
        lam = f" lam={args[0]:.4g}" if args[0] else ""
        return f"quad={float(element.value):.4g}{lam}{cut}(dp = lam Q + quad Q|Q|)"
    return f"V={float(element.value):.4g} m^3{cut}p0={args[0]:.4g} Pa n={args[1]:.4g}"
