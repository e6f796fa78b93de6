"""The waveforms of sources: a source element's netlist waveform, and ``--input`` text.

:func:`source_waveform` turns a source's ``SIN(...)``, ``PULSE(...)``, ``PWL(...)``,
``CSV(...)`` ... into a :mod:`~ve_circuits.timedomain.waveforms` object;
:func:`parse_waveform` reads the same syntax given on the command line.  Moved out of
:mod:`ve_circuits.timedomain.timeresponse`, which re-exports both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from ve_circuits._lazy import lazy_module
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import Element, Netlist, parse_netlist
from ve_circuits.netlist.plain import is_plain
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.series import load_series

__all__ = ["input_jumps", "parse_waveform", "refuse_unrepeating", "source_waveform",
           "source_waves"]

sp = lazy_module("sympy")  # values of a parse_plain netlist are plain numbers


def _floats(spec_args: Sequence[sp.Expr], element: Element) -> list[float]:
    out = []
    for arg in spec_args:
        if is_plain(arg):  # a number of parse_plain: no sympy
            out.append(float(arg))
            continue
        value = sp.sympify(arg)
        if value.free_symbols:
            names = ", ".join(sorted(str(s) for s in value.free_symbols))
            raise element.location.error(f"waveform of {element.name} uses {names}, which has "
                                         "no value", expected="numbers for every parameter")
        out.append(float(value))
    return out


def source_waveform(element: Element, *, t_end: float | None = None, dt: float | None = None,
                    periodic: bool = False) -> wf.Waveform:
    """The waveform of a source element of a numeric netlist.

    A constant (``DC``) is a :class:`~ve_circuits.timedomain.waveforms.Step` at ``t = 0``;
    ``PULSE`` defaults are resolved with ``dt`` and ``t_end`` as in ngspice;
    ``CSV`` files are read with :func:`load_series` (``periodic`` repeats them).

    Raises
    ------
    AnalysisError
        ``element`` is not a source.
    NetlistError
        The waveform uses a parameter with no number or has bad arguments (at
        the element's line); a CSV file that cannot be read (file and line).

    Examples
    --------
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 SIN(0 2 0.5)")
    >>> source_waveform(net.element("F1"))
    Sine(offset=0.0, amplitude=2.0, freq=0.5, delay=0.0, damping=0.0, phase_deg=0.0)
    """
    spec = element.source
    if not element.kind.is_source:
        raise AnalysisError(f"{element.name} is not a source")
    try:
        if spec is None or spec.kind == "DC":
            return wf.Step(_floats([element.value], element)[0])
        if spec.kind == "CSV":
            assert spec.path is not None
            return load_series(spec.path, periodic=periodic, unit=element.kind.unit)
        args = _floats(spec.args, element)
        if spec.kind == "SIN":
            return wf.Sine(*args)
        if spec.kind == "PULSE":
            pulse = wf.Pulse(*args)
            if None in (pulse.rise, pulse.fall, pulse.width, pulse.period):
                stop = t_end if t_end is not None else 1.0
                pulse = pulse.with_defaults(dt if dt is not None else stop / 1000, stop)
            return pulse
        if spec.kind == "PWL":
            return wf.Pwl(tuple(args[0::2]), tuple(args[1::2]))
        if spec.kind == "EXP":
            return wf.Exp(*args)
        if spec.kind == "SFFM":
            return wf.Sffm(*args)
    except (TypeError, ValueError) as err:
        if isinstance(err, NetlistError):
            raise
        raise element.location.error(f"waveform of {element.name}: {err}") from None
    raise AnalysisError(f"unknown waveform kind {spec.kind!r}")  # pragma: no cover


def source_waves(numeric: Netlist, names: Sequence[str], inputs: Mapping[str, object] | None,
                 *, t_end: float | None, dt: float | None, periodic: bool = False
                 ) -> dict[str, object]:
    """The waveform driving each source in ``names`` (in that order): ``inputs[name]``
    where the caller gives one (``--input``, ``--input-csv``; a name in any case, passed
    on as it is), else the source's own (:func:`source_waveform`; ``periodic``: a
    ``CSV(...)`` source read repeated, as a periodic steady state reads it).  Every engine
    takes its inputs through here.

    Raises
    ------
    AnalysisError
        An input given for a source not in ``names``.

    Examples
    --------
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 2")
    >>> source_waves(net, ["F1"], {"f1": wf.Sine(0.0, 1.0, 1.0)}, t_end=1.0, dt=0.1)
    {'F1': Sine(offset=0.0, amplitude=1.0, freq=1.0, delay=0.0, damping=0.0, phase_deg=0.0)}
    >>> source_waves(net, ["F1"], {"F9": wf.Step(1.0)}, t_end=1.0, dt=0.1)
    Traceback (most recent call last):
    ...
    ve_circuits.errors.AnalysisError: inputs for unknown source(s) F9 (sources: F1)
    """
    given = {str(k).upper(): v for k, v in (inputs or {}).items()}
    unknown = set(given) - {n.upper() for n in names}
    if unknown:
        raise AnalysisError(f"inputs for unknown source(s) {', '.join(sorted(unknown))} "
                            f"(sources: {', '.join(names) or 'none'})")
    out: dict[str, object] = {}
    for name in names:
        value = given.get(name.upper())
        out[name] = value if value is not None else source_waveform(
            numeric.element(name), t_end=t_end, dt=dt, periodic=periodic)
    return out


def input_jumps(netlist: Netlist, *, t_end: float, dt: float) -> tuple[float, ...]:
    """The instants in ``(0, t_end)`` where a source of ``netlist`` jumps (a PULSE with TR
    or TF 0, a PWL's repeated time, a periodic series' seam), sorted; ``dt`` resolves
    PULSE defaults as :func:`source_waveform` does.

    Raises
    ------
    ResourceError
        The sources' breakpoints with the steps of ``dt`` are more than a simulation's
        grid may hold (:func:`~ve_circuits.timedomain.gridsize.check_grid`).

    Examples
    --------
    >>> text = "M1 a 1\\nF1 a 0 PWL(0 0 0.1 0 0.1 2)\\nV1 b 0 PULSE(0 1 0.3 0 0 0.1 1)"
    >>> net = parse_netlist(text)
    >>> input_jumps(net, t_end=1.0, dt=0.01)
    (0.1, 0.3, 0.4)
    """
    from ve_circuits.timedomain.gridsize import check_grid

    numeric = netlist.numeric()
    waves = [source_waveform(e, t_end=t_end, dt=dt) for e in numeric.sources]
    check_grid(t_end, dt, waves)  # a picosecond pulse train: refused before it is listed
    times = [wf.jumps(w, 0.0, t_end) for w in waves]
    return tuple(sorted({float(x) for part in times for x in part}))


def refuse_unrepeating(waves: Sequence[tuple[str, wf.Waveform]], period: float,
                       grid: Sequence[float]) -> None:
    """Refuse a source whose waveform does not repeat with ``period`` (read as right
    limits on ``grid`` and one period on: :func:`~ve_circuits.timedomain.waveforms.repeats`),
    naming it: a periodic steady state needs every input periodic.

    ``waves``: ``(source name, waveform)`` pairs.

    >>> import numpy as np
    >>> refuse_unrepeating([("F1", wf.Sine(0.0, 1.0, 2.0))], 1.0, np.linspace(0, 1, 9))
    >>> try:
    ...     refuse_unrepeating([("F1", wf.Sine(0.0, 1.0, 1.5))], 1.0, np.linspace(0, 1, 9))
    ... except AnalysisError as err:
    ...     print(str(err).split(" (")[0])
    source F1 does not repeat with the period 1 s
    """
    for name, w in waves:
        if not wf.repeats(w, period, grid):
            raise AnalysisError(f"source {name} does not repeat with the period {period:g} s "
                                "(--t-end is the period with --periodic)")


def parse_waveform(text: str, netlist: Netlist, source: str, *,
                   values: Mapping[str, object] | None = None,
                   base_dir: str | Path | None = None) -> wf.Waveform:
    """A waveform written as in a netlist (``SIN(0 1 0.5)``, ``PWL(0 0 1 5)``, ``7``).

    The text goes through the netlist parser (a one-line netlist with the
    source's letter and the netlist's parameters), never ``eval``; the
    parameters of ``netlist`` (and ``values``) may be used.  ``CSV(path)``
    paths start at ``base_dir`` (default: the working folder).

    Raises
    ------
    AnalysisError
        ``source`` is not a source of ``netlist``.
    NetlistError
        The text is not a waveform, or uses a parameter with no number.

    Examples
    --------
    >>> net = parse_netlist(".param W0=10\\nM1 a 1\\nK1 a 0 4\\nF1 a 0 {W0}")
    >>> parse_waveform("PULSE(0 {W0} 0 0.1 0.1 1 4)", net, "F1").v2
    10.0
    """
    try:
        element = netlist.element(source)
    except KeyError:
        names = ", ".join(e.name for e in netlist.sources) or "none"
        raise AnalysisError(f"no source {source!r} in {netlist.source} (sources: {names})") \
            from None
    if not element.kind.is_source:
        raise AnalysisError(f"{element.name} is not a source")
    merged: dict[str, str] = {str(sym): str(val) for sym, val in netlist.defaults.items()}
    merged.update({k: str(v) for k, v in (values or {}).items()})
    params = [f".param {name}={{{value}}}" for name, value in merged.items()]
    letter = element.kind.letter
    text_line = f"{letter}INPUT a 0 {text.strip()}"
    try:
        fragment = parse_netlist("\n".join([*params, text_line]), source=f"--input {source}",
                                 domain=netlist.domain,
                                 base_dir=base_dir if base_dir is not None else Path.cwd())
    except NetlistError as err:
        # the fragment's element is a stand-in: name the user's source, not 'FINPUT'
        message = err.message.replace(f"{letter}INPUT", element.name)
        raise NetlistError(f"bad waveform for {element.name}: {message}",
                           source=f"--input {element.name}", expected=err.expected,
                           text=text) from None
    return source_waveform(fragment.numeric().element(f"{letter}INPUT"))
