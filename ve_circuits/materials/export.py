"""Prony series for finite-element programs: normalised terms written and read back.

A relaxation modulus ``E(t) = E_inf + sum E_i exp(-t/tau_i)`` goes to FE input as
the instantaneous modulus ``E0 = E_inf + sum E_i`` and normalised terms
``g_i = E_i / E0`` with their times ``tau_i`` (``sum g_i < 1`` for a solid, ``= 1``
for a fluid):

* ``abaqus`` -- ``*VISCOELASTIC, TIME=PRONY``, one data line ``g_i, k_i, tau_i`` per
  term (Abaqus Keywords Reference, *VISCOELASTIC: data lines for TIME=PRONY, the
  shear ratio, the bulk ratio, the time).  The fit is of one modulus, so the bulk
  ratio is written equal to the shear ratio (a constant Poisson's ratio: say
  otherwise in your model);
* ``ansys`` -- ``TB,PRONY,1,1,n,SHEAR`` then ``TBDATA`` with the pairs
  ``a_1, t_1, a_2, t_2, ...``, six constants a command (Mechanical APDL Material
  Reference, viscoelastic material constants: TB,PRONY);
* ``lsdyna`` -- ``*MAT_GENERAL_VISCOELASTIC`` (MAT_076) term cards ``GI, BETAI``:
  LS-DYNA takes the moduli themselves and decay constants ``BETAI = 1/tau_i`` (LS-DYNA
  Keyword User's Manual, Vol. II, *MAT_076); written with ``G_i = g_i E0``, i.e. the
  fitted moduli (tensile if the data were tensile: convert to shear with your
  Poisson's ratio);
* ``csv`` -- ``i, g_i, tau [s], E_i [Pa]`` with ``E0`` and ``E_inf`` in comments.

A temperature shift function (``*TRS``, ``TB,SHIFT``) is written only when one is
given (``shift=``: WLF ``(T_ref, C1, C2)``); a master curve without one is said to be
at its own reference temperature only.  Numbers are written with 17 significant
digits, so :func:`read_prony` gives the terms back to 1e-15.

Examples
--------
>>> text = write_prony("csv", 1.0, (2.0,), (0.5,))
>>> read_prony("csv", text)
(1.0, (2.0,), (0.5,))
"""

from __future__ import annotations

import math
import re

from ve_circuits.errors import AnalysisError

__all__ = ["FORMATS", "read_prony", "read_prony_shift", "write_prony"]

FORMATS = ("abaqus", "ansys", "lsdyna", "csv")


def _g(x: float) -> str:
    return f"{x:.17g}"


def _normalised(einf: float, moduli, times) -> tuple[float, list[float], list[float]]:
    if not moduli or len(moduli) != len(times):
        raise AnalysisError("a Prony series needs at least one term, a time for each")
    values = [einf, *moduli, *times]
    if not all(math.isfinite(v) for v in values) or einf < 0 or \
            any(v <= 0 for v in (*moduli, *times)):
        raise AnalysisError("Prony terms must be finite and positive (E_inf >= 0)")
    e0 = einf + math.fsum(moduli)
    return e0, [e / e0 for e in moduli], list(times)


def write_prony(fmt: str, einf: float, moduli, times, *,
                shift: tuple[float, float, float] | None = None, title: str = "") -> str:
    """The Prony series in ``fmt`` (one of :data:`FORMATS`) as text; ``shift`` = WLF
    ``(T_ref [C], C1, C2)`` or ``None``."""
    e0, g, tau = _normalised(einf, moduli, times)
    if shift is not None and (len(shift) != 3 or not all(math.isfinite(v) for v in shift)):
        raise AnalysisError("a WLF shift is (T_ref [C], C1, C2), three finite numbers")
    head = f"ve_circuits Prony series{': ' + title if title else ''}; E0 = {_g(e0)} Pa, " \
           f"E_inf = {_g(einf)} Pa, {len(g)} terms"
    no_shift = "no temperature shift function: valid at the master curve's own temperature"
    if fmt == "abaqus":
        lines = [f"** {head}", "** E0 is the instantaneous modulus for *ELASTIC (Pa)",
                 "*VISCOELASTIC, TIME=PRONY"]
        lines += [f"{_g(gi)}, {_g(gi)}, {_g(ti)}" for gi, ti in zip(g, tau, strict=True)]
        lines += (["** WLF: log10 a_T = -C1 (T - theta0)/(C2 + T - theta0); theta0 in C (the "
                   "model's temperatures in C too)",
                   "*TRS, DEFINITION=WLF", ", ".join(_g(v) for v in shift)] if shift
                  else [f"** {no_shift}"])
    elif fmt == "ansys":
        lines = [f"! {head}", "! E0 is the instantaneous modulus for MP,EX (Pa)",
                 f"TB,PRONY,1,1,{len(g)},SHEAR"]
        pairs = [v for gi, ti in zip(g, tau, strict=True) for v in (gi, ti)]
        for k in range(0, len(pairs), 6):
            lines.append(f"TBDATA,{k + 1}," + ",".join(_g(v) for v in pairs[k:k + 6]))
        lines += (["! WLF constants Tr [C], C1, C2 (ANSYS writes log10 A = C1 (T - Tr)/(C2 + T "
                   "- Tr) for A = 1/a_T: the same C1, C2)",
                   "TB,SHIFT,1,1,3,WLF", "TBDATA,1," + ",".join(_g(v) for v in shift)]
                  if shift else [f"! {no_shift}"])
    elif fmt == "lsdyna":
        lines = [f"$ {head}", "*MAT_GENERAL_VISCOELASTIC",
                 "$ GI [Pa] = g_i E0, BETAI [1/s] = 1/tau_i"]
        lines += [f"{_g(gi * e0)}, {_g(1 / ti)}" for gi, ti in zip(g, tau, strict=True)]
        lines.append(f"$ E0 = {_g(e0)}")
        lines += ([f"$ {no_shift}"] if not shift else [
            "$ WLF shift, log10 a_T = -C1 (T - T_ref)/(C2 + T - T_ref), T in C: put it in "
            "MAT_076's TREF, A, B in the form your LS-DYNA version documents",
            "$ WLF shift: T_ref, C1, C2 = " + ", ".join(_g(v) for v in shift)])
    elif fmt == "csv":
        lines = [f"# {head}", f"# E0 = {_g(e0)} Pa", f"# E_inf = {_g(einf)} Pa",
                 "i, g_i, tau [s], E_i [Pa]"]
        lines += [f"{i}, {_g(gi)}, {_g(ti)}, {_g(gi * e0)}"
                  for i, (gi, ti) in enumerate(zip(g, tau, strict=True), start=1)]
        if shift:
            lines.append("# WLF shift: T_ref [C], C1, C2 = " + ", ".join(_g(v) for v in shift))
    else:
        raise AnalysisError(f"unknown export format {fmt!r}: expected one of "
                            f"{', '.join(FORMATS)}")
    return "\n".join(lines) + "\n"


_NUM = r"[-+0-9.eE]+"


def _e0(text: str) -> float:
    m = re.search(rf"E0 = ({_NUM})", text)
    if not m:
        raise AnalysisError("no 'E0 = ...' line: not a block written by ve_circuits")
    return float(m.group(1))


def read_prony(fmt: str, text: str) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """``(E_inf, moduli, times)`` back from a block :func:`write_prony` wrote."""
    e0 = _e0(text)
    body = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if fmt == "abaqus":
        start = body.index("*VISCOELASTIC, TIME=PRONY") + 1
        rows = []
        for ln in body[start:]:
            if ln.startswith("*"):
                break
            rows.append([float(v) for v in ln.split(",")])
        g, tau = [r[0] for r in rows], [r[2] for r in rows]
    elif fmt == "ansys":
        values = [float(v) for ln in body if ln.upper().startswith("TBDATA")
                  and not _after_shift(body, ln) for v in ln.split(",")[2:]]
        g, tau = values[0::2], values[1::2]
    elif fmt == "lsdyna":
        rows = [[float(v) for v in ln.split(",")] for ln in body
                if not ln.startswith(("$", "*"))]
        g, tau = [r[0] / e0 for r in rows], [1 / r[1] for r in rows]
    elif fmt == "csv":
        rows = [[float(v) for v in ln.split(",")] for ln in body
                if not ln.startswith("#") and not ln.startswith("i,")]
        g, tau = [r[1] for r in rows], [r[2] for r in rows]
    else:
        raise AnalysisError(f"unknown export format {fmt!r}")
    moduli = tuple(gi * e0 for gi in g)
    return e0 - math.fsum(moduli), moduli, tuple(tau)


def read_prony_shift(fmt: str, text: str) -> tuple[float, float, float] | None:
    """The WLF shift ``(T_ref [C], C1, C2)`` of a block :func:`write_prony` wrote, or None.

    >>> read_prony_shift("abaqus", write_prony("abaqus", 1.0, (1.0,), (1.0,),
    ...                                        shift=(20.0, 8.86, 101.6)))
    (20.0, 8.86, 101.6)
    """
    body = [ln.strip() for ln in text.splitlines() if ln.strip()]
    found: str | None = None
    if fmt == "abaqus" and "*TRS, DEFINITION=WLF" in body:
        at = body.index("*TRS, DEFINITION=WLF") + 1
        found = body[at] if at < len(body) else ""
    elif fmt == "ansys" and "TB,SHIFT,1,1,3,WLF" in body:
        at = body.index("TB,SHIFT,1,1,3,WLF") + 1
        found = ",".join(body[at].split(",")[2:]) if at < len(body) else ""
    elif fmt in ("lsdyna", "csv"):
        mark = "$ WLF shift: T_ref, C1, C2 =" if fmt == "lsdyna" else \
            "# WLF shift: T_ref [C], C1, C2 ="
        found = next((ln.removeprefix(mark) for ln in body if ln.startswith(mark)), None)
    elif fmt not in FORMATS:
        raise AnalysisError(f"unknown export format {fmt!r}")
    if found is None:
        return None
    try:
        t_ref, c1, c2 = (float(v) for v in found.split(","))
    except ValueError:
        raise AnalysisError(f"a WLF shift line that does not read as T_ref, C1, C2: {found!r}"
                            ) from None
    return t_ref, c1, c2


def _after_shift(body: list[str], line: str) -> bool:
    """Whether this TBDATA line belongs to a TB,SHIFT table."""
    idx = body.index(line)
    tables = [ln for ln in body[:idx] if ln.upper().startswith("TB,")]
    return bool(tables) and tables[-1].upper().startswith("TB,SHIFT")
