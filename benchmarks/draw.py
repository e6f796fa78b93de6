"""Drawing: layout time at size, and our matplotlib renderer against schemdraw.

``PYTHONPATH=. python benchmarks/draw.py`` prints, for a few networks, the
layout time (arrangement, symbols) and the time to render and write a PNG with
ve_circuits' renderer; where ``schemdraw`` is installed (an optional look-alike,
not a dependency) also the time for schemdraw to draw the same placed symbols
(its Resistor/Inductor2/Capacitor/SourceV/SourceI between the same ends), and it
writes both PNGs to the current folder to be looked at.  schemdraw has no
mechanical or hydraulic symbols, so only circuits are compared.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a script that only writes files

from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.drawing import layout, render
from ve_circuits.drawing.render import new_axes
from ve_circuits.netlist.parser import parse_netlist, read_netlist

NETS = Path(__file__).resolve().parents[1] / "netlists"


def best(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def schemdraw_png(drawing, out: str) -> None:
    import schemdraw
    import schemdraw.elements as elm

    kinds = {"R": elm.Resistor, "L": elm.Inductor2, "C": elm.Capacitor, "V": elm.SourceV,
             "I": elm.SourceI}
    with schemdraw.Drawing(show=False) as sd:
        for node in drawing.nodes:
            for a, b in node.segments:
                sd += elm.Line().endpoints(a, b)
            if node.is_frame and node.mark is not None:
                sd += elm.Ground().at(node.mark[0])
        for s in drawing.symbols:
            sd += kinds[s.symbol.letter]().endpoints(*s.ends).label(s.label.replace("\n", " "),
                                                                    fontsize=8)
        sd.save(out)


def ours_png(drawing, out: str) -> None:
    ax = render(drawing, ax=new_axes(drawing))
    ax.figure.savefig(out, dpi=110)


def chain(n: int) -> str:
    return "\n".join([f"K{i} n{i} n{i - 1} 1".replace("n0", "0") for i in range(1, n + 1)]
                     + [f"M{i} n{i} 1" for i in range(1, n + 1)] + [f"F1 n{n} 0 1"])


def ladder(n: int) -> str:  # springs to the frame, dashpots along, bridging springs
    lines = [f"K{i} n{i} 0 1" for i in range(1, n + 1)]
    lines += [f"D{i} n{i} n{i + 1} 1" for i in range(1, n)]
    lines += [f"K{n + i} n{i} n{i + 2} 1" for i in range(1, n - 1, 3)]
    return "\n".join([*lines, "M1 n1 1", "F1 n1 0 1"])


def main() -> None:
    bridge = read_netlist(NETS / "bridge.net")
    circuits = {"cauer_low_pass": read_netlist(NETS / "msl" / "cauer_low_pass.net"),
                "bridge_fc": electrical_analogue(bridge, analogy="force-current").electrical}
    big = {"chain of 500 masses": parse_netlist(chain(500)),
           "bridged ladder, 300 nodes": parse_netlist(ladder(300)),
           "bridged ladder, 850 nodes (the symbol budget)": parse_netlist(ladder(850))}
    for name, net in {**circuits, **big}.items():
        t = best(lambda net=net: layout(net), 1 if name in big else 3)
        d = layout(net)
        print(f"{name}: layout {t:.3f} s ({d.arrangement}, {len(d.symbols)} symbols)")
    from importlib.util import find_spec

    for name, net in circuits.items():
        d = layout(net)
        ours = best(lambda d=d, out=f"{name}_ours.png": ours_png(d, out))
        line = f"{name}: render+PNG ours {ours:.3f} s"
        if find_spec("schemdraw") is not None:
            t = best(lambda d=d, out=f"{name}_schemdraw.png": schemdraw_png(d, out))
            line += f", schemdraw {t:.3f} s"
        print(line)


if __name__ == "__main__":
    main()
