"""Plots of time responses, hysteresis loops, Bode plots and pole-zero maps.

No backend is chosen here: matplotlib picks one (the inline backend in a
notebook, a window on a desktop, Agg on a headless machine; the command line
asks for Agg because it only writes files).  Every function takes data and an
optional ``ax`` (a new figure is made when it is None) and returns the axes it
drew on, so a notebook cell that ends with the call shows the figure.  Save
with ``ax.figure.savefig(path)`` or :func:`save`.

>>> import numpy as np
>>> t = np.linspace(0, 1, 11)
>>> ax = plot_time(t, {"x(top)": t**2}, units={"x(top)": "m"})
>>> ax.get_xlabel()
'time t [s]'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "output_quantity",
    "output_unit",
    "plot_bode",
    "plot_loop",
    "plot_pole_zero",
    "plot_response",
    "plot_response_by_unit",
    "plot_step_responses",
    "plot_time",
    "save",
]

_UNITS = {"x": "m", "v": "m/s", "a": "m/s²", "f": "N", "i": "A", "q": "m³/s", "p": "Pa"}
# The quantity an SI unit measures: the y label says what is plotted, by domain.
_QUANTITY = {"m": "displacement", "m/s": "velocity", "m/s²": "acceleration", "N": "force",
             "V": "voltage", "A": "current", "C": "charge", "Pa": "pressure",
             "m³/s": "flow"}
_PRETTY = {"m/s^2": "m/s²", "m^3/s": "m³/s"}
# Without a known SI unit (a caller's "in" or "lbf"), the output's letter says it.
_WORDS = {"x": "displacement", "v": "velocity", "a": "acceleration", "f": "force",
          "i": "current", "p": "pressure"}


def output_unit(name: str, *, electrical: bool = False) -> str:
    """The SI unit of an output name.

    ``x(top)`` -> ``m``; electrical ``v`` -> ``V`` and ``q`` (charge) -> ``C``;
    otherwise ``q`` is a hydraulic flow and ``p`` a pressure.

    >>> output_unit("p(h)"), output_unit("q(HR1)"), output_unit("q(C1)", electrical=True)
    ('Pa', 'm³/s', 'C')
    """
    letter = name.strip()[:1].lower()
    if electrical and letter in "vq":
        return {"v": "V", "q": "C"}[letter]
    return _UNITS.get(letter, "")


def output_quantity(name: str, netlist: Any | None = None, *,
                    electrical: bool = False) -> tuple[str, str]:
    """What an output measures and its SI unit, by its domain: ``("voltage", "V")``.

    With the netlist, the output's own domain decides (a ``v(n)`` of a circuit
    is a voltage, ``q(HR1)`` of a hydraulic resistance a flow, ``p(h)`` a
    pressure, in mixed netlists too); without it, the letter (and ``electrical``).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> output_quantity("v(1)", parse_netlist(".domain electrical\\nV1 1 0 1\\nR1 1 0 2"))
    ('voltage', 'V')
    >>> output_quantity("v(top)"), output_quantity("i(R1)", electrical=True)
    (('velocity', 'm/s'), ('current', 'A'))
    """
    unit = None
    if netlist is not None:
        from ve_circuits.errors import VeCircuitsError
        from ve_circuits.netlist.outputs import parse_output

        try:
            unit = parse_output(name, netlist, allow_dangling=True).unit
        except VeCircuitsError:
            unit = None
    if unit is None:
        unit = output_unit(name, electrical=electrical)
    unit = _PRETTY.get(unit, unit)
    return _QUANTITY.get(unit, "value"), unit


def _axes(ax: Any | None, size: tuple[float, float] = (7.0, 4.2)) -> Any:
    if ax is not None:
        return ax
    fig = plt.figure(figsize=size, layout="constrained")
    return fig.add_subplot()


def _finish(ax: Any, *, title: str | None, legend: bool = True) -> Any:
    """The common last touches: a light grid, the legend, the title."""
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="best")
    if title:
        ax.set_title(title)
    return ax


def save(ax: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Save the figure of ``ax`` to ``path`` (PNG, SVG or PDF by suffix) and close it.

    Written atomically (a complete file or none; an existing file is replaced);
    a name without an extension gets ``.png`` (another extension than a plot format is
    an ``OutputFileError``), and the path written is returned.
    """
    from ve_circuits.safeio import save_plot

    fig = ax.figure if not isinstance(ax, np.ndarray) else ax.flat[0].figure
    try:
        return save_plot(fig, path, force=True, dpi=dpi)
    finally:
        plt.close(fig)


def plot_time(t: ArrayLike, series: Mapping[str, ArrayLike], *, ax: Any | None = None,
              units: Mapping[str, str] | None = None, title: str | None = None) -> Any:
    """Curves over time, one per entry of ``series`` (label: the key, with its unit)."""
    ax = _axes(ax)
    tt = np.asarray(t, dtype=float)
    units = dict(units or {})
    shown = set()
    for name, values in series.items():
        unit = units.get(name, output_unit(name))
        shown.add(unit)
        ax.plot(tt, np.asarray(values, dtype=float), label=f"{name} [{unit}]" if unit else name)
    ax.set_xlabel("time t [s]")
    if len(shown) == 1:  # one unit: say what it measures (a voltage, not a velocity)
        unit = next(iter(shown))
        letters = {n.strip()[:1].lower() for n in series}
        word = _QUANTITY.get(unit) or (_WORDS.get(next(iter(letters)), "value")
                                       if len(letters) == 1 else "value")
        ax.set_ylabel(f"{word} [{unit}]" if unit else word)
    else:
        ax.set_ylabel("value (units in the legend)")
    return _finish(ax, title=title)


def plot_response(response: Any, names: Sequence[str] | None = None, *, ax: Any | None = None,
                  title: str | None = None, units: Mapping[str, str] | None = None) -> Any:
    """The outputs of a :class:`~ve_circuits.timedomain.timeresponse.Response` over time.

    ``units``: output name -> the unit its numbers are in, for a response in another
    unit system than SI (``simulate --units paper``: ``{"x(top)": "in"}``)."""
    chosen = list(names) if names is not None else list(response.names)
    series = {n: response[n] for n in chosen}
    units = _response_units(response, chosen, units)
    return plot_time(response.t, series, ax=ax, units=units,
                     title=title or f"{response.netlist.title}: time response")


def _response_units(response: Any, chosen: list[str],
                    given: Mapping[str, str] | None) -> dict[str, str]:
    """Each output's unit: ``given`` where it says, else the SI unit of its quantity."""
    electrical = response.netlist.domain.value == "electrical"
    return {n: (given or {}).get(n) or output_quantity(n, response.netlist,
                                                       electrical=electrical)[1]
            for n in chosen}


def plot_response_by_unit(response: Any, names: Sequence[str] | None = None, *,
                          axes: Sequence[Any] | None = None, title: str | None = None,
                          units: Mapping[str, str] | None = None) -> Any:
    """The outputs of a response over time, one panel per unit, sharing the time axis.

    Outputs of different quantities (a pressure of 1e5 Pa and a flow of 1e-4
    m^3/s) drawn on one axis hide all but the largest; here each unit gets its
    own panel, in the order the outputs first use it.  ``axes``: as many axes
    as units (else a new figure); ``units`` as for :func:`plot_response`.  Returns the
    axes as a numpy array.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> from ve_circuits.timedomain.timeresponse import simulate
    >>> net = parse_netlist("M1 top 1\\nK1 top 0 4\\nD1 top 0 1\\nF1 top 0 1")
    >>> r = simulate(net, outputs=["x(top)", "v(top)", "f(K1)"], t_end=1.0, dt=0.1)
    >>> [a.get_ylabel() for a in plot_response_by_unit(r)]
    ['displacement [m]', 'velocity [m/s]', 'force [N]']
    >>> plt.close("all")
    """
    chosen = list(names) if names is not None else list(response.names)
    units = _response_units(response, chosen, units)
    groups: dict[str, list[str]] = {}
    for n in chosen:
        groups.setdefault(units[n], []).append(n)
    if axes is None:
        fig = plt.figure(figsize=(7.0, 2.2 + 1.9 * len(groups)), layout="constrained")
        made = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    else:
        made = np.asarray(axes, dtype=object).ravel()
        if made.size != len(groups):
            raise ValueError(f"plot_response_by_unit: {len(groups)} units need {len(groups)} "
                             f"axes, got {made.size}")
    for k, (a, members) in enumerate(zip(made, groups.values(), strict=True)):
        plot_time(response.t, {n: response[n] for n in members}, ax=a,
                  units={n: units[n] for n in members},
                  title=(title or f"{response.netlist.title}: time response") if k == 0 else None)
        if k < len(groups) - 1:
            a.set_xlabel("")
    return made


def plot_loop(x: ArrayLike, f: ArrayLike, *, ax: Any | None = None, scale: float = 1.0,
              label: str | None = None, x_label: str = "displacement",
              f_label: str = "load", x_unit: str = "m", f_unit: str = "N",
              title: str | None = None, close: bool = True) -> Any:
    """Force-displacement hysteresis loop, dynamometer-card style.

    Displacement (times ``scale``, the paper's magnification factor, e.g. 85)
    on the horizontal axis, load on the vertical axis.  ``close`` joins the
    last sample to the first.
    """
    ax = _axes(ax, (6.4, 4.8))
    xx = np.asarray(x, dtype=float) * scale
    ff = np.asarray(f, dtype=float)
    if close and xx.size:
        xx = np.append(xx, xx[0])
        ff = np.append(ff, ff[0])
    ax.plot(xx, ff, label=label)
    if xx.size > 2:  # direction of travel
        k = xx.size // 8
        ax.annotate("", xy=(xx[k + 1], ff[k + 1]), xytext=(xx[k], ff[k]),
                    arrowprops={"arrowstyle": "->", "color": ax.lines[-1].get_color()})
    prefix = f"{scale:g} × " if scale != 1 else ""
    ax.set_xlabel(f"{prefix}{x_label} [{x_unit}]")
    ax.set_ylabel(f"{f_label} [{f_unit}]")
    return _finish(ax, title=title, legend=bool(label))


def plot_step_responses(curves: Mapping[str, tuple[ArrayLike, ArrayLike]], *,
                        ax: Any | None = None, y_label: str = "displacement [m]",
                        title: str | None = None) -> Any:
    """Several step responses overlaid: ``{label: (t, y)}``."""
    ax = _axes(ax)
    for label, (t, y) in curves.items():
        ax.plot(np.asarray(t, dtype=float), np.asarray(y, dtype=float), label=label)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(y_label)
    return _finish(ax, title=title)


def _polys(tf: Any) -> tuple[np.ndarray, np.ndarray]:
    if hasattr(tf, "num_coeffs"):
        return (np.array([float(c) for c in tf.num_coeffs]),
                np.array([float(c) for c in tf.den_coeffs]))
    num, den = tf
    return np.atleast_1d(np.asarray(num, dtype=float)), np.atleast_1d(np.asarray(den, dtype=float))


def plot_bode(tf: Any, *, ax: Any | None = None, w: ArrayLike | None = None,
              title: str | None = None, label: str | None = None,
              gain_unit: str = "") -> Any:
    """Bode plot (magnitude in dB and phase in degrees over rad/s).

    ``tf`` is a :class:`~ve_circuits.analysis.laplace.TransferFunction` with numbers
    or a pair ``(num, den)`` of coefficients, highest power first.  ``ax``
    is a pair of axes (magnitude, phase); returns that pair.
    """
    num, den = _polys(tf)
    if ax is None:
        fig = plt.figure(figsize=(7.0, 5.6), layout="constrained")
        ax = fig.subplots(2, 1, sharex=True)
    mag_ax, ph_ax = ax
    if w is None:
        roots = np.concatenate((np.roots(den), np.roots(num))) if num.size > 1 else np.roots(den)
        scales = np.abs(roots[np.abs(roots) > 0])
        lo = scales.min() / 30 if scales.size else 1e-2
        hi = scales.max() * 30 if scales.size else 1e2
        w = np.logspace(np.log10(lo), np.log10(hi), 800)
    ww = np.asarray(w, dtype=float)
    h = np.polyval(num, 1j * ww) / np.polyval(den, 1j * ww)
    mag_ax.semilogx(ww, 20 * np.log10(np.abs(h)), label=label)
    ph_ax.semilogx(ww, np.degrees(np.unwrap(np.angle(h))), label=label)
    unit = f" re 1 {gain_unit}" if gain_unit else ""
    mag_ax.set_ylabel(f"magnitude [dB{unit}]")
    ph_ax.set_ylabel("phase [deg]")
    ph_ax.set_xlabel("angular frequency ω [rad/s]")
    for a in (mag_ax, ph_ax):
        a.grid(True, which="both", alpha=0.3)
    if label:
        mag_ax.legend(loc="best")
    if title:
        mag_ax.set_title(title)
    return ax


def plot_pole_zero(tf: Any, *, ax: Any | None = None, title: str | None = None) -> Any:
    """Pole-zero map: poles as x, zeros as o, in the complex s-plane."""
    num, den = _polys(tf)
    ax = _axes(ax, (5.6, 4.8))
    poles = np.roots(den)
    zeros = np.roots(num) if num.size > 1 else np.zeros(0)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axvline(0, color="0.6", lw=0.8)
    ax.scatter(poles.real, poles.imag, marker="x", s=60, label=f"poles ({poles.size})")
    if zeros.size:
        ax.scatter(zeros.real, zeros.imag, marker="o", s=60, facecolors="none",
                   edgecolors="C1", label=f"zeros ({zeros.size})")
    ax.set_xlabel("real part σ [1/s]")
    ax.set_ylabel("imaginary part ω [rad/s]")
    return _finish(ax, title=title)
