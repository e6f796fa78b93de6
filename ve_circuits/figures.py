"""The demo's figures: the seed paper's time responses and hysteresis loops as PNG files.

:func:`write_demo_figures` writes

* ``kelvin_step.png``, ``maxwell_step.png``: the Kelvin and Maxwell models
  under the dead weight ``W0 = 10 N`` over 30 s (the paper's Figs. 2 and 3);
* ``maxwell_consistent_start.png``: the consistent start against the
  paper's state form with the ``F'`` term dropped and zero initial
  acceleration;
* ``hysteresis_loops.png``: both models in periodic steady state under the
  shipped (synthetic) polished-rod load, read in klbf and inches as the
  paper's numbers require and magnified 85 times as in the paper (its Figs. 4
  and 5; see :class:`PaperLoop`);
* ``bode_pole_zero.png``: Bode plots and pole-zero maps of ``x(top)/F1``.

It returns the paths and a short text summary for the demo to print.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import read_netlist
from ve_circuits.timedomain.energy import energy_balance, loop_area
from ve_circuits.timedomain.lti import simulate_lti
from ve_circuits.timedomain.timeresponse import load_series, periodic_response, simulate
from ve_circuits.timedomain.waveforms import Series
from ve_circuits.units import IN, KLBF

__all__ = [
    "FIGURE_NAMES",
    "KLBF",
    "DemoFigures",
    "PaperLoop",
    "maxwell_without_dF",
    "paper_loop",
    "plot_paper_loop",
    "prepare_folder",
    "write_demo_figures",
]

#: The files :func:`write_demo_figures` writes (and the only ones it will overwrite).
FIGURE_NAMES = ("kelvin_step.png", "maxwell_step.png", "maxwell_consistent_start.png",
                "hysteresis_loops.png", "bode_pole_zero.png")
#: The paper's magnification factor for the hysteresis loops.
PAPER_SCALE = 85.0
#: One klbf in newtons (the load unit the paper's numbers fit, see :func:`paper_loop`)
#: and one inch in metres: from the one table.
INCH = IN


@dataclass(frozen=True)
class PaperLoop:
    """A hysteresis loop made the way the paper must have made its Figs. 4-5.

    The paper feeds a measured polished-rod load to models with ``k = k0 = 4``,
    ``m = 1``, ``c0 = 0.2`` and a dead weight ``W0 = 10``; the card's load is
    7,300-12,200 lbf.  Those numbers fit together only if the load is in
    **klbf** (a 10 klbf dead weight), so the springs are 4 klbf/in, the mass
    1 klbf*s^2/in and the dashpot 0.2 klbf*s/in, and the displacement comes out
    in **inches**; the paper then magnifies it 85 times.  Fed in newtons, as SI
    would read it, the same loop spans about 1.5e6 m.

    ``t`` [s], ``x`` the model displacement [in] (unmagnified), ``load`` [klbf];
    ``stroke_m`` is the magnified loop's span in metres.
    """

    model: str
    t: np.ndarray
    x: np.ndarray
    load: np.ndarray
    scale: float
    period: float

    @property
    def stroke_in(self) -> float:
        return float(self.scale * (self.x.max() - self.x.min()))

    @property
    def stroke_m(self) -> float:
        return self.stroke_in * INCH


def paper_loop(netlist, load_path: str | Path, *, scale: float = PAPER_SCALE,
               dt: float = 0.01, output: str = "x(top)") -> PaperLoop:
    """The periodic loop of ``netlist`` under the load in ``load_path``, in klbf and inches.

    The load is read (converted to N by its header), expressed in klbf and fed
    to the model with its own parameter values read as klbf, inches and
    seconds (see :class:`PaperLoop`); periodic steady state, no start-up.
    """
    in_newtons = load_series(load_path, periodic=True)
    load = Series(in_newtons.times, tuple(v / KLBF for v in in_newtons.values), periodic=True)
    source = next(e.name for e in netlist.elements if e.kind.is_source)
    r = periodic_response(netlist, outputs=[output, f"f({source})"], inputs={source: load},
                          dt=dt)
    return PaperLoop(netlist.title, r.t[:-1], r[output][:-1], r[f"f({source})"][:-1], scale,
                     load.period)


def plot_paper_loop(loop: PaperLoop, *, ax=None, label: str | None = None):
    """The magnified loop: ``scale`` x displacement [in] against load [klbf]; returns ``ax``."""
    from ve_circuits import plots

    return plots.plot_loop(loop.x - loop.x.min(), loop.load, ax=ax, scale=loop.scale,
                           label=label, x_label="polished-rod position (model, from its lowest)",
                           x_unit="in", f_label="polished-rod load", f_unit="klbf",
                           title=f"{loop.model}: loop × {loop.scale:g}, spans "
                           f"{loop.stroke_in:.0f} in = {loop.stroke_m:.2f} m")


@dataclass(frozen=True)
class DemoFigures:
    """What :func:`write_demo_figures` made: the files and lines to print."""

    paths: tuple[Path, ...]
    summary: str


def _root() -> Path:
    here = Path(__file__).resolve().parent.parent / "netlists"
    if not (here / "kelvin.net").is_file():
        raise AnalysisError(f"cannot find the shipped netlists (looked in {here})")
    return here


def prepare_folder(folder: str | Path) -> Path:
    """Create ``folder``, or reuse it if it holds only the demo's own files.

    Raises :class:`AnalysisError` rather than mix the figures with other files.
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise AnalysisError(f"{path} exists and is not a folder; not writing the figures there")
    if path.is_dir():
        foreign = sorted(p.name for p in path.iterdir() if p.name not in FIGURE_NAMES)
        if foreign:
            shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
            raise AnalysisError(f"{path} holds files that are not the demo's ({shown}); "
                                "not writing the figures there (name another folder)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # a read-only or missing place: say so, not a traceback
        raise AnalysisError(f"cannot make the folder {path}: {err.strerror or err}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise AnalysisError(f"cannot write into the folder {path}: it is not writable")
    return path


def maxwell_without_dF(t: np.ndarray, *, m: float = 1.0, k: float = 4.0, c0: float = 0.2,
                       k0: float = 4.0, W0: float = 10.0) -> np.ndarray:
    """The paper's Maxwell state form with the ``F'`` term dropped, from zero state.

    ``y = (u, u', u'')``, ``y' = A y + f`` with
    ``A = [[0, 1, 0], [0, 0, 1], [-k k0/(m c0), -(k + k0)/m, -k0/c0]]`` and
    ``f = (0, 0, k0 F/(m c0))`` for ``F = W0``; returns ``u(t)``.  This misses
    the jump of ``u''`` to ``W0/m`` at ``0+`` that the ``F' = W0 delta(t)``
    term gives.
    """
    A = np.array([[0, 1, 0], [0, 0, 1], [-k * k0 / (m * c0), -(k + k0) / m, -k0 / c0]])
    B = np.array([[0.0], [0.0], [k0 / (m * c0)]])
    r = simulate_lti(A, B, np.array([[1.0, 0, 0]]), np.zeros((1, 1)), t, np.full(t.size, W0))
    return r.y[:, 0]


def _loop_figure(out: Path, root: Path, kelvin, maxwell, *, dt: float,
                 lines: list[str]) -> Path:
    """The two periodic loops in the paper's reading; their areas appended to ``lines``."""
    import matplotlib.pyplot as plt

    from ve_circuits import plots

    load_path = root / "data" / "polished_rod_load.csv"
    load = load_series(load_path, periodic=True)
    fig = plt.figure(figsize=(11.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    in_klbf = Series(load.times, tuple(v / KLBF for v in load.values), periodic=True)
    for a, (label, net) in zip(axes, (("Kelvin", kelvin), ("Maxwell", maxwell)), strict=True):
        plot_paper_loop(paper_loop(net, load_path, dt=dt), ax=a)
        # The figure's reading (klbf, in, s): work comes out in klbf*in.
        r = periodic_response(net, outputs=["x(top)", "f(F1)"], inputs={"F1": in_klbf}, dt=dt)
        x, f = r["x(top)"], r["f(F1)"]
        e = energy_balance(r)
        work, cycle = float(e.work["F1"][-1]), float(e.total_dissipated[-1])
        lines.append(f"{label}, synthetic polished-rod load ({load.period:.4g} s stroke), read "
                     f"in klbf and inches as in the figure: loop area oint F dx = {work:.6g} "
                     f"klbf*in ({work * KLBF * INCH:.6g} J; the figure's x-axis is "
                     f"magnified {PAPER_SCALE:g} times), dissipated per cycle {cycle:.6g} "
                     f"klbf*in, shoelace area of the samples {loop_area(x[:-1], f[:-1]):.6g} "
                     "klbf*in")
    fig.suptitle(f"Loops under {load_path.name} (synthetic, 6.4 strokes/min) read as the "
                 f"paper must have: load in klbf, springs 4 klbf/in, displacement [in] × "
                 f"{PAPER_SCALE:g}", fontsize=10)
    return plots.save(axes, out / "hysteresis_loops.png")


def write_demo_figures(folder: str | Path, *, dt: float = 0.01) -> DemoFigures:
    """Write the demo's PNG figures into ``folder`` (see the module notes).

    Returns the files written and a summary (peaks, the consistent-start
    numbers, loop areas against dissipated energy per cycle).
    """
    from ve_circuits import plots

    out = prepare_folder(folder)
    root = _root()
    kelvin = read_netlist(root / "kelvin.net")
    maxwell = read_netlist(root / "maxwell.net")
    lines: list[str] = []
    paths: list[Path] = []

    # Step responses under the dead weight.
    rk = simulate(kelvin, outputs=["x(top)", "x(mid)", "a(top)"], t_end=30.0, dt=dt)
    ax = plots.plot_time(rk.t, {"x(top)": rk["x(top)"], "x(mid)": rk["x(mid)"]},
                         title="Kelvin model, dead weight W0 = 10 N at t = 0 (from rest)")
    ax.text(0.98, 0.05, "x(mid) is the paper's u2", transform=ax.transAxes, ha="right")
    paths.append(plots.save(ax, out / "kelvin_step.png"))
    rm = simulate(maxwell, outputs=["x(top)", "v(top)", "a(top)"], t_end=30.0, dt=dt)
    ax = plots.plot_time(rm.t, {"x(top)": rm["x(top)"]},
                         title="Maxwell model, dead weight W0 = 10 N at t = 0 (from rest)")
    ax.text(0.98, 0.05, "x(top) is the paper's u", transform=ax.transAxes, ha="right")
    paths.append(plots.save(ax, out / "maxwell_step.png"))
    lines.append(f"Kelvin, dead weight: x(mid) peaks at {rk['x(mid)'].max():.4f} m, "
                 f"x(top) at {rk['x(top)'].max():.4f} m; a(top) at 0+ = {rk['a(top)'][0]:g} "
                 "m/s^2 (= W0/m)")

    # Consistent start against the paper's form without F'.
    dropped = maxwell_without_dF(rm.t)
    gap = np.abs(dropped - rm["x(top)"])
    ax = plots.plot_step_responses(
        {"consistent start (netlist; a(top) = W0/m at 0+)": (rm.t, rm["x(top)"]),
         "paper's state form, F' term dropped, u''(0) = 0": (rm.t, dropped)},
        y_label="displacement x(top) [m]",
        title="Maxwell model under the dead weight: the start matters")
    twin = ax.twinx()
    twin.plot(rm.t, gap, color="0.5", lw=0.8, ls=":", label="difference")
    twin.set_ylabel("difference [m]", color="0.4")
    paths.append(plots.save(ax, out / "maxwell_consistent_start.png"))
    lines.append(f"Maxwell, dead weight: consistent start peaks at {rm['x(top)'].max():.3f} m "
                 f"(a(top) = {rm['a(top)'][0]:g} m/s^2 at 0+); the paper's state form with "
                 f"F' dropped and zero initial acceleration peaks at {dropped.max():.3f} m and is "
                 f"off by up to {gap.max():.2f} m over 30 s")

    # Hysteresis loops under the shipped load, periodic steady state.
    paths.append(_loop_figure(out, root, kelvin, maxwell, dt=dt, lines=lines))

    # Bode plots and pole-zero maps.
    import matplotlib.pyplot as plt

    from ve_circuits.analysis.laplace import transfer_function

    fig = plt.figure(figsize=(11.0, 6.0), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    mag, ph = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0])
    pz = fig.add_subplot(grid[:, 1])
    for label, net in (("Kelvin", kelvin), ("Maxwell", maxwell)):
        tf = transfer_function(net, "F1", "x(top)").subs(net.defaults)
        plots.plot_bode(tf, ax=(mag, ph), label=f"{label} x(top)/F1", gain_unit="m/N")
        poles = tf.poles()
        zeros = tf.zeros()
        pz.scatter(poles.real, poles.imag, marker="x", s=60, label=f"{label} poles")
        if zeros.size:
            pz.scatter(zeros.real, zeros.imag, marker="o", s=60, facecolors="none",
                       edgecolors="C2" if label == "Kelvin" else "C3", label=f"{label} zeros")
    mag.set_title("Bode plot of x(top)/F1 (paper values)")
    pz.axhline(0, color="0.6", lw=0.8)
    pz.axvline(0, color="0.6", lw=0.8)
    pz.set_xlabel("real part σ [1/s]")
    pz.set_ylabel("imaginary part ω [rad/s]")
    pz.set_title("pole-zero map of x(top)/F1")
    pz.grid(True, alpha=0.3)
    pz.legend(loc="best")
    paths.append(plots.save(pz, out / "bode_pole_zero.png"))
    return DemoFigures(tuple(paths), "\n".join(lines))
