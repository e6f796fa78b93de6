"""ngspice decks of electrical analogues, the ngspice runner, and the cross-check.

A deck is the analogue circuit of :mod:`ve_circuits.analog.analogy` with numbers for
every value, the sources' waveforms, a ``.tran`` card and a ``.control``
block that writes the circuit quantities a mechanical output is read from and
the mechanical outputs themselves (computed by ngspice with ``let``).
Everything but the ``.control`` block is plain SPICE (Multisim and other
simulators import it).

Starting from rest
------------------
ve_circuits applies a constant source as a step at ``t = 0`` from rest.  A
SPICE simulator would start a DC source at its operating point (the static
deflection), so a constant is written as ``PWL(0 0 TR W)`` with a rise ``TR``
far below the time step, and ``.tran ... uic`` with ``.ic v(node)=0`` starts
every capacitor voltage and inductor current at zero without an operating
point.  Waveform sources (SIN, PULSE, PWL and CSV series, written as PWL)
start at their ``t = 0`` value from rest, which is what ve_circuits does.  A netlist's
``.ic`` start is written as ``IC=`` on every inductor and capacitor
(:func:`start_values`).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_trapezoid

from ve_circuits.analog.analogy import (
    Analogue,
    Analogy,
    Reading,
    deck_rise,
    electrical_analogue,
    format_value,
    ic_note,
    jump_note,
    jump_ramp,
    source_text,
)
from ve_circuits.checks import check_call, check_netlist, output_names
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Role
from ve_circuits.netlist.outputs import parse_output
from ve_circuits.netlist.parser import FRAME, Element, Netlist

__all__ = [
    "CrossCheck",
    "SpiceDeck",
    "SpiceResult",
    "cross_check",
    "find_ngspice",
    "reference_response",
    "run_ngspice",
    "spice_deck",
    "start_offsets",
    "start_values",
]

#: ngspice accuracy options written into every deck (see :func:`spice_deck`).
SPICE_OPTIONS = "reltol=1e-6 abstol=1e-12 vntol=1e-9 chgtol=1e-15"
#: Default relative tolerance of the cross-check, as a fraction of each output's peak.
DEFAULT_TOLERANCE = 1e-4
#: What ``--tolerance`` may be (a fraction of each output's peak): below 1e-9 no two
#: solvers agree, above 0.5 nothing is checked.
TOLERANCE_RANGE = (1e-9, 0.5)


@dataclass(frozen=True)
class SpiceDeck:
    """An ngspice deck of a mechanical netlist's electrical analogue.

    Attributes
    ----------
    text : the deck.
    analogue : the analogue it was written from (numeric values).
    outputs : the mechanical outputs the deck's data file gives.
    readings : each output in circuit quantities.
    vectors : the ngspice vectors ``wrdata`` writes, in column order.
    data_file : the file name ``wrdata`` writes (relative to the folder ngspice runs in).
    t_end, dt : the ``.tran`` stop time and maximum step [s].
    rise : the rise time [s] of the ramp that stands for a constant source's step.
    offsets : what each output's running integrals held at t = 0 in the netlist's ``.ic``
        start (added to the output, in the deck's ``let`` and when read back); zeros from
        rest.
    """

    text: str
    analogue: Analogue
    outputs: tuple[str, ...]
    readings: tuple[Reading, ...]
    vectors: tuple[str, ...]
    data_file: str
    t_end: float
    dt: float
    rise: float
    offsets: tuple[float, ...] = ()


@dataclass(frozen=True)
class SpiceResult:
    """What ngspice computed, read back in mechanical terms.

    ``t`` has shape ``(N,)``; ``y`` has shape ``(N, len(outputs))``; ``log`` is
    ngspice's standard output and error.
    """

    t: np.ndarray
    y: np.ndarray
    outputs: tuple[str, ...]
    log: str


@dataclass(frozen=True)
class CrossCheck:
    """ngspice against ve_circuits' own simulation, output by output.

    The samples compared are ngspice's time points after the deck's rise time, except
    those at an input's jump (each written as a ramp of
    :func:`~ve_circuits.analog.analogy.jump_ramp`: ``skipped`` of them,
    :func:`at_jumps`); ``result`` holds just those.

    ``deviation[i]`` is ``max |y_ngspice - y_ve_circuits|`` of output ``i``,
    ``peak[i]`` is ``max |y_ve_circuits|``; an output agrees when its
    deviation is at most ``tolerance * peak`` (or ``tolerance`` when the peak
    is zero).  ``floor[i]`` is what ngspice's own absolute tolerances
    (:data:`SPICE_OPTIONS`) allow the output: below it ngspice cannot tell a
    value from zero (the far end of a long ladder the wave has not reached),
    so the peak is taken as at least ``floor / tolerance``.
    """

    deck: SpiceDeck
    result: SpiceResult
    reference: np.ndarray
    deviation: tuple[float, ...]
    peak: tuple[float, ...]
    tolerance: float
    floor: tuple[float, ...] = ()
    interpolated: bool = False
    skipped: int = 0  # samples at an input's jump, left out (:func:`at_jumps`)

    @property
    def relative(self) -> tuple[float, ...]:
        floor = self.floor or (0.0,) * len(self.peak)
        out = []
        for d, p, f in zip(self.deviation, self.peak, floor, strict=True):
            scale = max(p, f / self.tolerance)
            out.append(d / scale if scale > 0 else d)
        return tuple(out)

    @property
    def agrees(self) -> bool:
        return all(r <= self.tolerance for r in self.relative)

    def report(self) -> str:
        """A plain-text table and the verdict."""
        n = len(self.result.t)
        points = (f"compared at {n} uniform times (ngspice's output interpolated between its "
                  "own points)" if self.interpolated else f"{n} time points")
        if self.skipped:
            points += (f" ({self.skipped} more at the inputs' jumps left out: there the "
                       f"deck's {jump_ramp(self.deck.dt):.3g} s ramp stands for the jump)")
        lines = [f"ngspice ran the {self.deck.analogue.analogy.value} analogue: {points}, "
                 f"t = 0 .. {self.deck.t_end:g} s, max step {self.deck.dt:g} s",
                 f"{'output':<14} {'read from the circuit':<34} {'max |ngspice - ve_circuits|':>28}"
                 f" {'peak':>12} {'relative':>10}"]
        for out, reading, dev, peak, rel in zip(self.deck.outputs, self.deck.readings,
                                                self.deviation, self.peak, self.relative,
                                                strict=True):
            body = _short_reading(reading)
            lines.append(f"{out:<14} {body:<34} {dev:>28.3e} {peak:>12.4g} {rel:>10.2e}")
        worst = max(self.relative, default=0.0)
        verdict = "yes" if self.agrees else "NO"
        lines += [f"{out}: at most {p:.3g}, below what ngspice's absolute tolerances "
                  f"({SPICE_OPTIONS}) resolve ({f:.3g}): compared against that"
                  for out, p, f in zip(self.deck.outputs, self.peak, self.floor, strict=True)
                  if p < f / self.tolerance]
        lines.append(f"agreement: {verdict} (largest deviation {worst:.2e} of the peak; "
                     f"tolerance {self.tolerance:g})")
        if not self.agrees:  # most often ngspice's own step error, which falls as dt^2
            lines.append(f"  ngspice's trapezoidal rule errs by about t_end dt^2 w^3 / 12 of the "
                         f"amplitude (docs/analogies.md): rerun with --dt {self.deck.dt / 10:g}; "
                         "a deviation that does not shrink about 100 times is a real difference")
        return "\n".join(lines)


def _short_reading(reading: Reading, width: int = 34) -> str:
    """A reading for the report's table: a long sum by its first term and its length."""
    body = str(reading).split(" = ", 1)[1]
    if len(body) <= width or len(reading.terms) < 2:
        return body
    return f"{reading.terms[0]} + ... ({len(reading.terms)} terms)"


def _absolute_floor(reading: Reading, t_end: float) -> float:
    """ngspice's absolute resolution of a reading: each term's tolerance (vntol for a
    voltage, abstol for a current, chgtol for a charge; times ``t_end`` when integrated)
    times its coefficient."""
    options = dict(item.split("=") for item in SPICE_OPTIONS.split())
    tol = {"v": float(options["vntol"]), "i": float(options["abstol"]),
           "q": float(options["chgtol"])}
    total = 0.0
    for term in reading.terms:
        each = tol.get(term.quantity[:1].lower(), 0.0)
        if term.quantity[:1].lower() == "q" and not term.quantity.lower().startswith("q(c"):
            each = tol["i"] * t_end  # the running integral of a current
        total += abs(float(term.coefficient)) * each * (t_end if term.integrated else 1.0)
    return total


def find_ngspice() -> str | None:
    """The ngspice executable on ``PATH`` (or ``$NGSPICE``), or ``None``."""
    explicit = os.environ.get("NGSPICE")
    if explicit:
        return shutil.which(explicit)
    return shutil.which("ngspice")


# ---------------------------------------------------------------------------
# Writing the deck
# ---------------------------------------------------------------------------


def _default_outputs(netlist: Netlist) -> list[str]:
    return [f"x({n})" for n in netlist.nodes if n != FRAME]


def _vectors_for(reading: Reading, circuit: Netlist) -> list[str]:
    out: list[str] = []
    for term in reading.terms:
        out += _quantity_vectors(term.quantity, circuit)
    return out


def _deck_vectors(readings: Sequence[Reading], circuit: Netlist) -> list[str]:
    """The circuit vectors the readings need, each once, in order (``time`` if none)."""
    vectors: list[str] = []
    for reading in readings:
        for v in _vectors_for(reading, circuit):
            if v not in vectors:
                vectors.append(v)
    return vectors or ["time"]  # outputs that are identically zero still need a column


def _node_vectors(a: str, b: str) -> list[str]:
    return [f"v({n})" for n in (a, b) if n != FRAME]


def _quantity_vectors(quantity: str, circuit: Netlist) -> list[str]:
    out = parse_output(quantity, circuit)
    if out.variable == "across":
        return _node_vectors(out.a, out.b)
    element = circuit.element(out.element)
    letter = element.kind.letter
    if out.order == -1 and letter == "C":
        return _node_vectors(element.a, element.b)
    if letter in ("L", "V"):
        return [f"i({element.name.lower()})"]  # branch currents
    if letter == "R":
        return _node_vectors(element.a, element.b)
    if letter == "C":
        return [f"@{element.name.lower()}[i]"]
    return [f"@{element.name.lower()}[current]"]


def spice_deck(netlist: Netlist, *, analogy: Analogy | str, t_end: float, dt: float,
               outputs: Sequence[str] | None = None, data_file: str = "ve_circuits.data",
               values: dict[str, object] | None = None) -> SpiceDeck:
    """An ngspice deck of the analogue of a mechanical netlist.

    Parameters
    ----------
    netlist : a mechanical netlist; every parameter needs a number.
    analogy : ``"force-voltage"`` or ``"force-current"``.
    t_end, dt : simulated time and the largest time step [s].
    outputs : mechanical outputs to write (default: ``x`` of every node).
    data_file : the file ``wrdata`` writes, relative to where ngspice runs.
    values : parameter values to use instead of the ``.param`` defaults.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist, ``values`` not a mapping, ``outputs`` not names.
    AnalysisError
        A bad ``t_end``/``dt``, too many time steps for a deck, no outputs, or an
        unknown analogy or output.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 2")
    >>> deck = spice_deck(net, analogy="force-voltage", t_end=1, dt=1e-3, outputs=["x(a)"])
    >>> deck.vectors, str(deck.readings[0])
    (('v(n2)',), 'x(a) = q(CK1)')
    >>> [line for line in deck.text.splitlines() if line.startswith(".tran")]
    ['.tran 0.001 1 0 0.001 uic']
    """
    outputs = check_call("spice_deck", netlist, outputs, values)
    if not (math.isfinite(t_end) and t_end > 0):
        raise AnalysisError(f"--t-end must be a positive time, got {t_end!r}")
    if not (math.isfinite(dt) and 0 < dt <= t_end):
        raise AnalysisError(f"--dt must be a positive time step no longer than t_end, got {dt!r}")
    if t_end / dt > 5e7:
        raise AnalysisError(f"t_end/dt = {t_end / dt:.3g} time steps is too many for a deck")
    numeric = netlist.numeric(values)
    analogue = electrical_analogue(numeric, analogy=analogy)
    circuit = analogue.electrical
    names = [parse_output(o, numeric).name for o in (outputs or _default_outputs(numeric))]
    if not names:
        raise AnalysisError("no outputs to write (the network has no moving node)")
    readings = tuple(analogue.electrical_reading(o) for o in names)
    vectors = _deck_vectors(readings, circuit)
    rise = deck_rise(t_end, dt)
    lines = [analogue.text.splitlines()[0].replace("electrical analogue", "ngspice deck of the "
                                                    "electrical analogue")]
    dropped = set(ic_note(numeric))  # the analogue's .ic note: the deck carries the .ic
    for line in analogue.text.splitlines()[1:]:
        if line.startswith("*") and "add an analysis card" not in line and \
                "'.tran" not in line and line not in dropped:
            lines.append(_cut(line))
    note = jump_note(circuit, jump_ramp(dt))
    start = start_values(numeric, analogue)
    lines += [
        f"* Constant sources are steps at t = 0 from rest: written PWL(0 0 {rise:.3g} W).",
        *(textwrap.wrap(f"{note[0].upper()}{note[1:]}.", 88, initial_indent="* ",
                        subsequent_indent="* ", break_on_hyphens=False) if note else []),
        *(_START_NOTE if start else _REST_NOTE),
        f".title {circuit.title}",
    ]
    for e in circuit.elements:
        line = _deck_line(e, rise, jump_ramp(dt))
        lines.append(line if e.name not in start else f"{line} IC={start[e.name]!r}")
    nodes = [n for n in circuit.nodes if n != FRAME]
    lines.append(f".options {SPICE_OPTIONS}")
    lines.append(f".tran {dt:.12g} {t_end:.12g} 0 {dt:.12g} uic")
    if nodes:
        lines.append(".ic " + " ".join(f"v({n})=0" for n in nodes))
    saves = [v for v in vectors if v.startswith("@")]
    mech = _mechanical_vector_names(names, vectors)
    lines += [f"* Columns of the data file: time, then {' '.join(vectors)} (circuit), then",
              f"* {' '.join(mech)} (the mechanical outputs:)"]
    lines += [f"*   {_shown(r)}" for r in readings]
    lines += [".control"]
    if saves:
        lines.append("save all " + " ".join(saves))
    lines += ["run"]
    # The mechanical outputs themselves, so the data file reads in mechanical terms (plus
    # what their running integrals held at t = 0 in the .ic start)
    offsets = start_offsets(numeric, analogue, readings) if start else (0.0,) * len(names)
    for name, reading, offset in zip(mech, readings, offsets, strict=True):
        lines += _let_lines(name, _ngspice_terms(reading, circuit) +
                            ([f"({offset!r})"] if offset else []))
    lines += ["set wr_singlescale", "set wr_vecnames",
              f"wrdata {data_file} " + " ".join([*vectors, *mech]),
              "quit 0",  # ngspice -b exits 1 after a .control run without 'quit'
              ".endc", ".end"]
    return SpiceDeck("\n".join(lines) + "\n", analogue, tuple(names), readings, tuple(vectors),
                     data_file, float(t_end), float(dt), rise, tuple(offsets))


def _mechanical_vector_names(outputs: Sequence[str], taken: Sequence[str]) -> list[str]:
    """ngspice vector names for the outputs: ``x(top)`` -> ``x_top``, unique."""
    used = {v.lower() for v in taken}
    out = []
    for output in outputs:
        base = re.sub(r"[^a-z0-9]+", "_", output.lower()).strip("_")
        name = base
        n = 1
        while name in used:
            n += 1
            name = f"{base}_{n}"
        used.add(name)
        out.append(name)
    return out


def _node_expression(a: str, b: str) -> str:
    if b == FRAME:
        return f"v({a})" if a != FRAME else "0"
    return f"(v({a})-v({b}))" if a != FRAME else f"(-v({b}))"


# ngspice's 'let' refuses long expressions ("let: too many args", then no data
# file at all; 700 terms fail, 300 pass): longer sums are built from partial sums.
_LET_TERMS = 50
# A reading in the deck's comment header is cut here, so the header grows as N, not N^2.
_SHOWN_READING = 160


def _cut(comment: str) -> str:
    """A comment line of the analogue (a reading with N terms) cut for the deck header."""
    if len(comment) <= 2 * _SHOWN_READING:
        return comment
    return f"{comment[:_SHOWN_READING]} ... (cut; the let lines below hold the full sums)"


def _shown(reading: Reading) -> str:
    text = str(reading)
    if len(text) <= _SHOWN_READING:
        return text
    return f"{text[:_SHOWN_READING]} ... ({len(reading.terms)} terms; see the let lines)"


def _let_lines(name: str, parts: Sequence[str]) -> list[str]:
    """``let name = a + b + ...``, through partial sums of at most ``_LET_TERMS`` terms.

    >>> _let_lines("x", ["a", "b", "c"])
    ['let x = a + b + c']
    >>> len(_let_lines("x", [f"v{i}" for i in range(120)]))
    4
    """
    if len(parts) <= _LET_TERMS:
        return [f"let {name} = {' + '.join(parts) if parts else '0*time'}"]
    lines: list[str] = []
    partial: list[str] = []
    for k, start in enumerate(range(0, len(parts), _LET_TERMS), start=1):
        partial_name = f"{name}__p{k}"
        lines.append(f"let {partial_name} = {' + '.join(parts[start:start + _LET_TERMS])}")
        partial.append(partial_name)
    return lines + _let_lines(f"{name}__s" if len(partial) > _LET_TERMS else name, partial) \
        + ([f"let {name} = {name}__s"] if len(partial) > _LET_TERMS else [])


def _ngspice_expression(reading: Reading, circuit: Netlist) -> str:
    """A reading as an ngspice vector expression (``integ`` for running integrals)."""
    return " + ".join(_ngspice_terms(reading, circuit)) or "0*time"


def _ngspice_terms(reading: Reading, circuit: Netlist) -> list[str]:
    """The terms of :func:`_ngspice_expression`, one per term of the reading."""
    parts = []
    for term in reading.terms:
        out = parse_output(term.quantity, circuit)
        if out.variable == "across":
            expr = _node_expression(out.a, out.b)
        else:
            e = circuit.element(out.element)
            letter = e.kind.letter
            value = format_value(e.value, numeric=True)
            if out.order == -1 and letter == "C":
                expr = f"{value}*{_node_expression(e.a, e.b)}"
            else:
                if letter in ("L", "V"):
                    current = f"i({e.name.lower()})"
                elif letter == "R":
                    current = f"{_node_expression(e.a, e.b)}/{value}"
                elif letter == "C":
                    current = f"@{e.name.lower()}[i]"
                else:
                    current = f"@{e.name.lower()}[current]"
                expr = f"integ({current})" if out.order == -1 else current
        if term.integrated:
            expr = f"integ({expr})"
        parts.append(f"({format_value(term.coefficient, numeric=True)})*{expr}")
    return parts


_REST_NOTE = (
    "* '.tran ... uic' with '.ic v(node)=0' starts all capacitor voltages and inductor",
    "* currents at zero (no DC operating point, which would start at the static",
    "* deflection).  The .control block (ngspice) writes the columns listed below.")
_START_NOTE = (
    "* The netlist's .ic start: IC= on every inductor and capacitor (each one's current",
    "* or voltage at t = 0 in the start ve_circuits simulates), with '.tran ... uic' (no DC",
    "* operating point; a device's IC= wins over the .ic node voltages of 0).  The .control",
    "* block (ngspice) writes the columns listed below.")


def start_values(numeric: Netlist, analogue: Analogue) -> dict[str, float]:
    """The netlist's ``.ic`` start in its analogue: each inductor's current and each
    capacitor's voltage at t = 0 (a deck's ``IC=``), by element name; empty without
    ``.ic`` lines (the deck starts from rest).  The start is the linear engine's
    (:func:`~ve_circuits.timedomain.initial.initial_state`: a spring's stretch, a mass's
    velocity ...), read through the analogue's maps (:meth:`Analogue.mechanical_reading`
    of the element's own current or voltage).  Until the sixteenth session decks
    started from rest whatever the ``.ic`` lines said, and the cross-check then failed
    by the whole initial motion.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> from ve_circuits.analog.analogy import electrical_analogue
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 100\\n.ic x(K1)=0.01 v(a)=0.5")
    >>> start_values(net, electrical_analogue(net, analogy="force-current"))
    {'CM1': 0.5, 'LK1': 1.0}
    """
    if not numeric.initial:
        return {}
    from ve_circuits.timedomain.engines import start_outputs

    readings = {e.name: analogue.mechanical_reading(f"i({e.name})" if e.kind.letter == "L"
                                                    else f"v({e.a},{e.b})")
                for e in analogue.electrical.elements if e.kind.letter in ("L", "C")}
    terms = [t for r in readings.values() for t in r.terms]
    if any(t.integrated for t in terms):  # (a store read as an integral: never seen)
        raise AnalysisError("the .ic start cannot be written into this deck (a store of the "
                            "analogue reads an integral of the network's quantities)")
    value = start_outputs(numeric, sorted({t.quantity for t in terms}))
    return {name: float(sum(float(t.coefficient) * value[t.quantity] for t in r.terms))
            for name, r in readings.items()}


def start_offsets(numeric: Netlist, analogue: Analogue,
                  readings: Sequence[Reading]) -> tuple[float, ...]:
    """What each reading's running integrals held at t = 0 in the netlist's ``.ic`` start:
    the output's value there (the linear engine's start) less the rest of its terms' (the
    deck's stores start at :func:`start_values`, a running integral at 0).  A mass's
    displacement read as its inductor's charge (the integral of its current) in a deck
    that starts it displaced starts there this way, not at 0.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> from ve_circuits.analog.analogy import electrical_analogue
    >>> net = parse_netlist("M1 a 1\\nK1 a b 100\\nM2 b 1\\nD1 b 0 1\\n"
    ...                     ".ic x(b)=0.03")  # no spring to the frame: displacements
    >>> an = electrical_analogue(net, analogy="force-voltage")
    >>> readings = [an.electrical_reading(o) for o in ("x(a)", "x(b)")]
    >>> [str(r) for r in readings], [round(v, 12) for v in start_offsets(net, an, readings)]
    (['x(a) = q(LM1)', 'x(b) = q(LM2)'], [0.0, 0.03])
    """
    from ve_circuits.timedomain.engines import start_outputs

    circuit = analogue.electrical
    behind: dict[str, Reading] = {}  # each circuit quantity read at t = 0, in mechanical terms
    for reading in readings:
        for term in reading.terms:
            if not _running_integral(term, circuit) and term.quantity not in behind:
                behind[term.quantity] = analogue.mechanical_reading(term.quantity)
    if any(t.integrated for r in behind.values() for t in r.terms):
        raise AnalysisError("the .ic start cannot be written into this deck (a circuit "
                            "quantity reads an integral of the network's)")
    value = start_outputs(numeric, list(dict.fromkeys(
        [r.output for r in readings] + [t.quantity for r in behind.values() for t in r.terms])))
    at_start = {q: sum(float(t.coefficient) * value[t.quantity] for t in r.terms)
                for q, r in behind.items()}
    return tuple(value[r.output] - sum(float(t.coefficient) * at_start[t.quantity]
                                       for t in r.terms if t.quantity in at_start and
                                       not _running_integral(t, circuit))
                 for r in readings)


def _running_integral(term, circuit: Netlist) -> bool:
    """Whether a reading's term is a running integral in the deck (from 0 at t = 0): an
    integrated term, or the charge of anything but a capacitor."""
    if term.integrated:
        return True
    q = parse_output(term.quantity, circuit)
    return q.order == -1 and (q.variable == "across" or
                              circuit.element(q.element).kind.letter != "C")


def _deck_line(e: Element, rise: float, jump: float) -> str:
    nodes = " ".join(e.nodes) if len(e.nodes) == 2 else f"{e.a} {FRAME}"
    if e.kind.is_source:
        if e.source is None or e.source.kind == "DC":
            w = format_value(e.value, numeric=True)
            value = f"PWL(0 0 {rise:.6g} {w})"
        else:
            value = source_text(e, numeric=True, jumps_as=jump)
    else:
        value = format_value(e.value, numeric=True)
    return f"{e.name} {nodes} {value}"


# ---------------------------------------------------------------------------
# Running ngspice and reading the result
# ---------------------------------------------------------------------------


def run_ngspice(deck: SpiceDeck, *, ngspice: str | None = None,
                timeout: float = 600.0) -> SpiceResult:
    """Run ``ngspice -b`` on the deck in a temporary folder and read the outputs back.

    Raises
    ------
    AnalysisError
        ngspice is not installed or fails, complains (``too many args``, ``no
        such vector``, ``Error: ...``), or writes missing or short data.
    """
    exe = ngspice or find_ngspice()
    if exe is None:
        raise AnalysisError("ngspice is not installed (no 'ngspice' on PATH; set NGSPICE to its "
                            "path, or install it, e.g. 'apt-get install ngspice'); the deck can "
                            "still be written with -o and run elsewhere")
    with tempfile.TemporaryDirectory(prefix="ve_circuits_spice_") as folder:
        deck_path = Path(folder) / "deck.cir"
        deck_path.write_text(deck.text, encoding="utf-8")
        try:
            done = subprocess.run([exe, "-b", deck_path.name], cwd=folder, capture_output=True,
                                  text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            raise AnalysisError(f"ngspice did not finish within {timeout:g} s") from None
        except OSError as err:
            raise AnalysisError(f"cannot run ngspice ({exe}): {err.strerror}") from None
        log = done.stdout + done.stderr
        data_path = Path(folder) / deck.data_file
        errors = [line for line in log.splitlines()
                  if line.lower().startswith("error") or _NGSPICE_COMPLAINT.search(line)]
        if done.returncode != 0 or errors or not data_path.is_file():
            tail = "\n".join((errors or log.splitlines())[-8:])
            missing = "" if data_path.is_file() else " and wrote no data file"
            raise AnalysisError(f"ngspice failed (exit status {done.returncode}){missing}:"
                                f"\n{tail}")
        table = _read_table(data_path, deck)
    return _mechanical(deck, table, log)


# Lines ngspice prints for a command it did not carry out, while still exiting 0.
_NGSPICE_COMPLAINT = re.compile(r"too many args|no such vector|^\s*\w+: syntax error",
                                re.IGNORECASE)


def _read_table(path: Path, deck: SpiceDeck) -> np.ndarray:
    """The data file, checked: one column per vector written and at least two rows."""
    expected = 1 + len(deck.vectors) + len(deck.outputs)
    try:
        table = np.loadtxt(path, skiprows=1, ndmin=2)
    except ValueError as err:
        raise AnalysisError(f"ngspice's data file {path.name} cannot be read: {err}") from None
    if table.shape[0] < 2 or table.shape[1] != expected:
        raise AnalysisError(
            f"ngspice's data file {path.name} holds {table.shape[0]} rows of {table.shape[1]} "
            f"columns; expected time and {expected - 1} vectors over the run (missing data)")
    if not np.all(np.isfinite(table)):
        raise AnalysisError(f"ngspice's data file {path.name} holds NaN or inf values")
    return table


def _mechanical(deck: SpiceDeck, table: np.ndarray, log: str) -> SpiceResult:
    # ngspice writes a breakpoint's time twice; keep one row per time.
    keep = np.concatenate((np.diff(table[:, 0]) > 0, [True]))
    table = table[keep]
    t = table[:, 0]
    columns = {v: table[:, 1 + i] for i, v in enumerate(deck.vectors)}
    circuit = deck.analogue.electrical
    y = np.zeros((t.size, len(deck.outputs)))
    for j, reading in enumerate(deck.readings):
        for term in reading.terms:
            series = _quantity(term.quantity, circuit, columns, t)
            if term.integrated:
                series = _integral(series, t)
            y[:, j] += float(term.coefficient) * series
    if deck.offsets:
        y += np.asarray(deck.offsets)
    return SpiceResult(t, y, deck.outputs, log)


def _integral(series: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Running integral from t = 0 (the first sample is just after 0, from rest)."""
    tt = np.concatenate(([0.0], t))
    return cumulative_trapezoid(np.concatenate(([0.0], series)), tt)


def _across(columns: dict[str, np.ndarray], a: str, b: str, t: np.ndarray) -> np.ndarray:
    va = columns[f"v({a})"] if a != FRAME else np.zeros_like(t)
    vb = columns[f"v({b})"] if b != FRAME else np.zeros_like(t)
    return va - vb


def _quantity(quantity: str, circuit: Netlist, columns: dict[str, np.ndarray],
              t: np.ndarray) -> np.ndarray:
    out = parse_output(quantity, circuit)
    if out.variable == "across":
        return _across(columns, out.a, out.b, t)
    element = circuit.element(out.element)
    letter = element.kind.letter
    value = float(element.value)
    if out.order == -1 and letter == "C":
        return value * _across(columns, element.a, element.b, t)
    if letter in ("L", "V"):
        current = columns[f"i({element.name.lower()})"]
    elif letter == "R":
        current = _across(columns, element.a, element.b, t) / value
    elif letter == "C":
        current = columns[f"@{element.name.lower()}[i]"]
    else:
        current = columns[f"@{element.name.lower()}[current]"]
    # q of anything but a capacitor is the running integral of its current.
    return _integral(current, t) if out.order == -1 else current


# ---------------------------------------------------------------------------
# ve_circuits' own response and the comparison
# ---------------------------------------------------------------------------


def _waveform(element: Element, t_end: float, dt: float):
    # One definition of what a source applies, shared with simulate (units included).
    from ve_circuits.timedomain.timeresponse import source_waveform

    return source_waveform(element, t_end=t_end, dt=dt)


def reference_response(netlist: Netlist, *, outputs: Sequence[str], t: np.ndarray,
                       t_end: float | None = None, dt: float | None = None) -> np.ndarray:
    """ve_circuits' own response of the mechanical outputs at the times ``t`` (from rest).

    The exact run of :func:`ve_circuits.timedomain.timeresponse.simulate` (jumps,
    breakpoints and smooth sources generated, whatever the sample times).
    ``t_end`` and ``dt`` resolve ngspice's PULSE defaults.  Returns shape
    ``(len(t), len(outputs))``.

    Raises
    ------
    AnalysisError
        As :func:`~ve_circuits.timedomain.timeresponse.simulate`: a bad grid or output.
    ResourceError
        Too many time points (steps plus input breakpoints).
    NumericalError
        Matrices beyond floating point or a result with NaN or inf.
    """
    import warnings

    from ve_circuits.errors import DroppedImpulseWarning
    from ve_circuits.timedomain.timeresponse import simulate

    t = np.asarray(t, dtype=float)
    stop = t_end if t_end is not None else float(t[-1])
    step = dt if dt is not None else stop / 1000
    numeric = netlist.numeric()
    waves = {e.name: _waveform(e, stop, step) for e in numeric.sources}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedImpulseWarning)  # ngspice shows no impulse
        return simulate(numeric, outputs=list(outputs), t=t, inputs=waves).y


def cross_check(netlist: Netlist, *, analogy: Analogy | str, t_end: float, dt: float,
                outputs: Sequence[str] | None = None, tolerance: float = DEFAULT_TOLERANCE,
                ngspice: str | None = None) -> CrossCheck:
    """Run the analogue in ngspice and compare with ve_circuits' own simulation.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist, ``outputs`` not names.
    AnalysisError
        As :func:`spice_deck`, or ngspice is missing, fails, or writes missing data
        (:func:`run_ngspice`).
    NumericalError
        The reference simulation is not finite (as :func:`simulate`).
    """
    check_netlist(netlist, "cross_check")
    outputs = output_names(outputs, "cross_check")
    from ve_circuits.timedomain.sources import input_jumps

    deck = spice_deck(netlist, analogy=analogy, t_end=t_end, dt=dt, outputs=outputs)
    # (counts the inputs' breakpoints first: a grid the reference would refuse is refused
    # before ngspice runs)
    jumps = input_jumps(netlist, t_end=t_end, dt=dt)
    result = run_ngspice(deck, ngspice=ngspice)
    # Samples inside the deck's rise time (constant sources are written as a ramp of
    # deck.rise seconds) show the ramp, not the ideal step: compare after it.
    keep = result.t >= deck.rise
    t = result.t[keep]
    y = result.y[keep]
    stores = sum(e.role in (Role.A_STORE, Role.T_STORE) for e in netlist.elements)
    large = stores > UNIFORM_REFERENCE_STATES and t.size > 2
    if large:
        t, y = _on_uniform_times(t, y, t_end=t_end, dt=dt)
    # ... and so do the samples at an input's jump, written as a ramp
    outside = ~at_jumps(t, jumps, jump_ramp(dt))
    skipped = int(t.size - np.count_nonzero(outside))
    t, y = t[outside], y[outside]
    ref = reference_response(netlist, outputs=deck.outputs, t=t, t_end=t_end, dt=dt)
    deviation = tuple(float(np.max(np.abs(y[:, j] - ref[:, j])))
                      for j in range(len(deck.outputs)))
    peak = tuple(float(np.max(np.abs(ref[:, j]))) for j in range(len(deck.outputs)))
    result = SpiceResult(t, y, result.outputs, result.log)
    floor = tuple(_absolute_floor(r, t_end) for r in deck.readings)
    return CrossCheck(deck, result, ref, deviation, peak, tolerance, floor, large, skipped)


def at_jumps(t: np.ndarray, jumps: Sequence[float], rise: float, *,
             after: float | None = None) -> np.ndarray:
    """Which samples ``t`` lie in ``[t_j - rise, t_j + after]`` of a jump ``t_j``
    (``after`` by default ``2 rise``: its ramp in a deck, with ``rise`` to spare either
    side for rounding): there the exact response has jumped and ngspice's is on the ramp,
    or has not yet begun it.

    >>> at_jumps(np.array([0.1, 0.1 + 1e-9, 0.1005]), [0.1], 1e-9).tolist()
    [True, True, False]
    >>> at_jumps(np.array([0.1 + 1.5e-9]), [0.1], 1e-9, after=1e-9).tolist()
    [False]
    """
    after = 2 * rise if after is None else after
    t = np.asarray(t, dtype=float)
    if not len(jumps):
        return np.zeros(t.shape, dtype=bool)
    j = np.asarray(jumps, dtype=float)
    k = np.clip(np.searchsorted(j, t), 1, j.size) - 1  # the jump at or before, and after
    near = (t >= j[k] - rise) & (t <= j[k] + after)
    k2 = np.minimum(k + 1, j.size - 1)
    return near | ((t >= j[k2] - rise) & (t <= j[k2] + after))


#: Above this many energy stores the cross-check compares at uniform times (4 per
#: ``dt``), with ngspice's output interpolated there (PCHIP, local and third order
#: between ngspice's own points, which are far closer than ``dt``): the exact reference
#: at ngspice's irregular times costs a matrix function per distinct step (gigabytes
#: and tens of minutes at 2,000 states), on a uniform grid one.
UNIFORM_REFERENCE_STATES = 400


def _on_uniform_times(t: np.ndarray, y: np.ndarray, *, t_end: float, dt: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """ngspice's samples ``(t, y)`` at the uniform times ``k dt / 4`` inside ``t``'s span."""
    from scipy.interpolate import PchipInterpolator

    step = dt / 4
    grid = step * np.arange(math.ceil(t[0] / step), math.floor(min(t[-1], t_end) / step) + 1)
    grid = grid[(grid >= t[0]) & (grid <= t[-1])]
    return grid, PchipInterpolator(t, y, axis=0)(grid)
