"""Make the drawings docs/teaching.md shows (run from anywhere: python make_drawing_figures.py).

Each is what ``ve-circuits draw`` writes for the netlist: the spring bridge
(netlists/bridge.net) and its two electrical analogues, the MSL oscillator
(two separate systems), the MSL Cauer low-pass ladder, and the plunger pump
with its two check valves (also docs/valves.md).  Prints each figure's
arrangement and what the layout had to leave out (nothing, when all is well).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a script that only writes files

from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.demo import netlists_dir
from ve_circuits.drawing import layout, render
from ve_circuits.drawing.render import new_axes
from ve_circuits.netlist.parser import read_netlist

HERE = Path(__file__).resolve().parent
NETS = netlists_dir()
FIGURES = {
    "draw_bridge.png": ("bridge.net", None),
    "draw_bridge_force_voltage.png": ("bridge.net", "force-voltage"),
    "draw_bridge_force_current.png": ("bridge.net", "force-current"),
    "draw_msl_oscillator.png": ("msl/oscillator.net", None),
    "draw_cauer_ladder.png": ("msl/cauer_low_pass.net", None),
    "valve_pump_schematic.png": ("valves/pump_valves.net", None),
}

for name, (file, analogy) in FIGURES.items():
    net = read_netlist(NETS / file)
    title = None
    if analogy:
        net = electrical_analogue(net, analogy=analogy).electrical
        title = f"{read_netlist(NETS / file).title}: {analogy} analogue"
    drawing = layout(net)
    ax = render(drawing, ax=new_axes(drawing), title=title)
    ax.figure.savefig(HERE / name, dpi=110)
    left = [n for n in drawing.notes if "overlap" in n or "left out" in n]
    print(f"wrote {name}: {drawing.arrangement}", *left)
