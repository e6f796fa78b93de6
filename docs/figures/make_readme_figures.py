"""Make the two figures the README shows (run from anywhere: python make_readme_figures.py).

schematics.png: the paper's Kelvin and Maxwell models and their force-current analogues,
drawn from the netlists; loops.png: the paper's hysteresis loops (Figs. 4b, 5b) under the
shipped synthetic load, read in klbf and inches as the paper's numbers require.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # a script that only writes files

import matplotlib.pyplot as plt

import ve_circuits as vc
from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.demo import netlists_dir
from ve_circuits.drawing import draw
from ve_circuits.figures import paper_loop, plot_paper_loop

HERE = Path(__file__).resolve().parent
NETS = netlists_dir()
kelvin, maxwell = (vc.read_netlist(NETS / f"{n}.net") for n in ("kelvin", "maxwell"))

fig, axes = plt.subplots(1, 4, figsize=(17, 5.2), layout="constrained",
                         width_ratios=(1, 1, 1.3, 1.5))
draw(kelvin, ax=axes[0])
draw(maxwell, ax=axes[1])
for ax, net in zip(axes[2:], (kelvin, maxwell), strict=True):
    draw(electrical_analogue(net, analogy="force-current").electrical, ax=ax,
         title=f"{net.title}: force-current analogue")
fig.savefig(HERE / "schematics.png", dpi=100)

fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
for ax, net in zip(axes, (kelvin, maxwell), strict=True):
    plot_paper_loop(paper_loop(net, NETS / "data" / "polished_rod_load.csv"), ax=ax)
fig.savefig(HERE / "loops.png", dpi=100)
print("wrote", HERE / "schematics.png", HERE / "loops.png")
