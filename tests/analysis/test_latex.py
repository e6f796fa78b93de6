"""Every LaTeX output compiled by a real engine (pdflatex) and read back (pdftotext).

pdflatex is what a lecturer compiles notes with; the same text must render in MathJax and
KaTeX (notebooks, web pages), so besides compiling, the math is held to the environments
and macros all three know (checked here against a list).  Without pdflatex the tests skip;
with ``REQUIRE_LATEX=1`` (CI, ``.ci/run``) a missing engine fails them.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import sympy as sp

from ve_circuits.analysis.steps import derive
from ve_circuits.analysis.tex import tex_document
from ve_circuits.cli import main
from ve_circuits.netlist.parser import parse_netlist, read_netlist

NETS = Path(__file__).resolve().parents[2] / "netlists"

#: (netlist, source, output) of every shipped netlist with a transfer function; the two
#: valve netlists have none (a check valve is piecewise linear: tf refuses, tested below).
TF_CASES = [("kelvin.net", "F1", "x(mid)"), ("maxwell.net", "F1", "x(top)"),
            ("generalized.net", "F1", "x(top)"), ("hydraulic/plunger.net", "F1", "x(top)"),
            ("hydraulic/plunger_spring.net", "F1", "x(top)"),
            ("hydraulic/rlc.net", "P1", "p(out)"), ("msl/cauer_low_pass.net", "V1", "v(3)"),
            ("msl/oscillator.net", "F1", "x(mass1)")]
VALVES = ["valves/pump_valves.net", "valves/rectifier.net"]
NUMERIC_STEPS = {"generalized.net", "msl/cauer_low_pass.net"}

#: What MathJax 3 and KaTeX both render (and pdflatex with amsmath): a macro outside this
#: list in a math output would be an error in one of the browsers.
KNOWN_MACROS = {
    "frac", "left", "right", "begin", "end", "mathrm", "mathbf", "dot", "ddot", "dddot", "text",
    "quad", "qquad", "cdot", "infty", "pm", "to", "times", "sqrt", "log", "exp", "sin", "cos",
    "alpha", "beta", "gamma", "delta", "epsilon", "eta", "theta", "lambda", "mu", "nu", "rho",
    "sigma", "tau", "phi", "omega", "Delta", "Omega", "operatorname", "displaystyle", "\\",
    ",", "ast", "parallel"}
KNOWN_ENVS = {"align*", "aligned", "matrix", "array"}


def _engine() -> tuple[str, str]:
    found = shutil.which("pdflatex"), shutil.which("pdftotext")
    if all(found):
        return found  # type: ignore[return-value]
    if os.environ.get("REQUIRE_LATEX"):
        pytest.fail("REQUIRE_LATEX is set but pdflatex or pdftotext is missing "
                    "(apt-get install texlive-latex-base poppler-utils)")
    pytest.skip("pdflatex/pdftotext not installed (apt-get install texlive-latex-base "
                "poppler-utils)")


def compile_tex(document: str, where: Path) -> str:
    """Compile ``document``; fail on any TeX error; return the PDF's text."""
    pdflatex, pdftotext = _engine()
    source = where / "out.tex"
    source.write_text(document, encoding="utf-8")
    run = subprocess.run([pdflatex, "-interaction=nonstopmode", "-halt-on-error",
                          "-no-shell-escape", source.name], cwd=where, capture_output=True,
                         text=True, timeout=60, check=False)
    log = (where / "out.log").read_text(encoding="latin-1") if (where / "out.log").exists() else ""
    errors = [line for line in log.splitlines() if line.startswith("!")]
    assert run.returncode == 0 and not errors, "\n".join(errors) or run.stdout[-2000:]
    text = subprocess.run([pdftotext, "out.pdf", "-"], cwd=where, capture_output=True,
                          text=True, timeout=60, check=True).stdout
    return text


def _cli(*args: str) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(list(args))
    assert code == 0, args
    return out.getvalue()


def _portable(math: str) -> None:
    """The math uses only what MathJax, KaTeX and pdflatex share; no ``\\\\[``."""
    assert not re.search(r"\\\\\s*\[", math), "a line break followed by '[' reads as a length"
    macros = set(re.findall(r"\\([A-Za-z]+|.)", math))
    assert macros <= KNOWN_MACROS | {"{", "}", " "}, macros - KNOWN_MACROS
    assert set(re.findall(r"\\begin\{([^}]*)\}", math)) <= KNOWN_ENVS
    assert "gathered" not in math


@pytest.mark.parametrize(("name", "out"), [("kelvin.net", "x(mid)"), ("maxwell.net", "x(top)")])
def test_steps_latex_of_both_examples_compiles(name, out, tmp_path):
    tex = _cli("ss", str(NETS / name), "--to", out, "--steps", "--latex")
    assert tex.startswith(r"\documentclass")
    text = compile_tex(tex, tmp_path)
    for heading in ("1. The graph", "4. Node force balances", "8. The result"):
        assert heading in text
    assert not re.search(r"\\\\\s*\[", tex)


@pytest.mark.slow
def test_steps_latex_of_every_shipped_netlist_compiles(tmp_path):
    """One document of every derivation ss gives (the valve netlists have none); the
    two largest with their .param values (sympy's symbolic elimination takes seconds)."""
    bodies = []
    for name, _, out in TF_CASES:
        net = read_netlist(NETS / name)
        bodies.append(derive(net.numeric() if name in NUMERIC_STEPS else net,
                             outputs=[out]).latex())
    text = compile_tex(tex_document("\n\\clearpage\n".join(bodies)), tmp_path)
    assert text.count("The result") == len(TF_CASES)


@pytest.mark.parametrize(("name", "source", "out"), TF_CASES)
def test_tf_and_ss_latex_of_every_shipped_netlist_compile(name, source, out, tmp_path):
    blocks = []
    for extra in ((), ("--numeric",)):
        tex = _cli("tf", str(NETS / name), "--from", source, "--to", out, "--latex", *extra)
        assert "DC gain:" not in tex  # no plain-text line
        _portable(tex)
        blocks.append(tex)
    numeric = ("--numeric",) if name in NUMERIC_STEPS else ()
    ss = _cli("ss", str(NETS / name), "--to", out, "--latex", *numeric)
    _portable(ss)
    blocks.append(ss)
    text = compile_tex(tex_document("\n".join(blocks)), tmp_path)
    assert text.count("DC gain") == 2 and text.count("poles") == 1


@pytest.mark.parametrize("name", VALVES)
def test_valve_netlists_have_no_transfer_function_to_print(name):
    assert main(["tf", str(NETS / name), "--from", "F1" if "pump" in name else "P1",
                 "--to", "x(top)" if "pump" in name else "p(a)", "--latex"]) == 2


def test_first_entries_of_a_and_b_and_all_of_d_survive_compilation(tmp_path):
    """m = 1/4, c = 7, k = 3, the load at a; outputs a(a) and f(D1).  By hand, states
    (v(a), f(K1)): v' = (F1 - c v - f)/m, f' = k v, so A = [[-28, -4], [3, 0]],
    B = [[4], [0]]; a(a) = v' gives C row [-28, -4], D 4; f(D1) = c v gives D 0."""
    net = "M1 a 1/4\nK1 a 0 3\nD1 a 0 7\nF1 a 0 1\n"
    path = tmp_path / "msd.net"
    path.write_text(net)
    tex = _cli("ss", str(path), "--to", "a(a)", "--to", "f(D1)", "--latex")
    compile_tex(tex_document(tex), tmp_path)
    words = _words(tmp_path / "out.pdf")
    assert _matrix(words, "A") == [["-28", "-4"], ["3", "0"]]
    assert _matrix(words, "B") == [["4"], ["0"]]
    assert _matrix(words, "C") == [["-28", "-4"], ["7", "0"]]
    assert _matrix(words, "D") == [["4"], ["0"]]


def _words(pdf: Path) -> list[tuple[float, float, float, str]]:
    """(x left, x right, y centre, text) of every word on the PDF's pages."""
    _, pdftotext = _engine()
    html = subprocess.run([pdftotext, "-bbox", str(pdf), "-"], capture_output=True, text=True,
                          timeout=60, check=True).stdout
    pattern = (r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" yMax="([\d.]+)">'
               r"([^<]*)</word>")
    return [(float(a), float(c), (float(b) + float(d)) / 2, w.replace("\u2212", "-"))
            for a, b, c, d, w in re.findall(pattern, html)]


def _matrix(words, label: str) -> list[list[str]]:
    """The entries typeset right of ``label =``, rows by height (a row within 12 pt of the
    label's centre line belongs to its matrix; the next align row is 20 pt or more away)."""
    at = [i for i, w in enumerate(words[:-1]) if w[3] == label and words[i + 1][3] == "="]
    assert len(at) == 1, f"{label} = not found once"
    equals = words[at[0] + 1]
    cells = sorted((round(w[2]), w[0], w[3]) for w in words
                   if w[0] > equals[1] and abs(w[2] - equals[2]) < 12
                   and re.fullmatch(r"[-\w./]+", w[3]))  # not the brackets' pieces
    rows: dict[int, list[str]] = {}
    for y, _, text in cells:
        rows.setdefault(y, []).append(text)
    return list(rows.values())


def test_notebook_displays_compile_and_are_portable(tmp_path):
    """What the notebooks display: derive() (Markdown with $$ aligned $$ blocks) of both
    models, and sympy's rendering of the transfer functions."""
    from ve_circuits.analysis.laplace import transfer_function

    kelvin, maxwell = read_netlist(NETS / "kelvin.net"), read_netlist(NETS / "maxwell.net")
    shown = [derive(kelvin, outputs=["x(mid)"])._repr_markdown_(),
             derive(maxwell, outputs=["x(top)"], scale={"x(top)": sp.Symbol("c0")})
             ._repr_markdown_()]
    blocks = [b for md in shown for b in re.findall(r"\$\$(.*?)\$\$", md, flags=re.S)]
    assert len(blocks) >= 12
    for block in blocks:
        _portable(block)
    for md in shown:  # no raw TeX outside the math: prose is prose
        assert "\\begin" not in re.sub(r"\$\$.*?\$\$", "", md, flags=re.S)
    tf = transfer_function(kelvin, "F1", "x(mid)")
    blocks.append(sp.latex(sp.Eq(sp.Symbol("u2/F"), tf.expr)))
    text = compile_tex(tex_document("\n".join(f"\\[{b}\\]" for b in blocks)), tmp_path)
    assert "F1" in text.replace(" ", "") or "F" in text


def test_derivatives_are_dotted_symbols_and_terms_in_order():
    d = derive(read_netlist(NETS / "kelvin.net"), outputs=["x(mid)"])
    tex = d.latex()
    assert r"\dot{v}_{\mathrm{M1}}" in tex and r"\dot{v}_{\mathrm{top}}" in tex
    assert "\\dot{v_" not in tex and "v(top)" not in tex.split("subsection*{8.")[1]
    lhs, rhs = d.io[0].latex()  # (m c0/k) u2''' + (m/k)(k+k0) u2'' + c0 u2' + k0 u2 = F1
    order = [lhs.index(p) for p in (r"\dddot{x}", r"\ddot{x}", r"\dot{x}", r"k_{0} x")]
    assert order == sorted(order) and rhs == "F_{1}"


def test_text_is_escaped_for_tex(tmp_path):
    net = parse_netlist("* a_b & c # 100% $5 ~ ^\nM1 a 1\nK1 a 0 2\nF1 a 0 1", source="x.net")
    text = compile_tex(derive(net, outputs=["x(a)"]).latex(document=True), tmp_path)
    assert "1. The graph" in text


def test_edge_case_derivations_compile(tmp_path):
    """No states, a velocity source, two masses, an electrical circuit, dependent stores."""
    texts = ["D1 a 0 1\nF1 a 0 1", "V1 a 0 1\nK1 a b 2\nD1 b 0 3",
             "M1 a 1\nM2 b 2\nK1 a 0 1\nK2 a b 1\nD1 b 0 1\nF1 b 0 1",
             ".domain electrical\nR1 a b 1\nC1 b 0 1\nL1 b 0 1\nV1 a 0 1",
             "M1 a 1\nM2 a 2\nK1 a 0 4\nF1 a 0 1"]
    bodies = [derive(parse_netlist(t), outputs=["v(a)"]).latex() for t in texts]
    text = compile_tex(tex_document("\n\\clearpage\n".join(bodies)), tmp_path)
    assert text.count("The result") == len(texts)


def test_a_linearised_derivation_says_so_in_every_form(tmp_path, cli):
    """``ss --steps --at``: the derivation is of the small-signal network. The text states
    the linearisation once, first; the LaTeX document (compiled) states it in its body,
    not only on stderr; the graph gives the source as the deviation from its DC value, and
    the spring as its tangent stiffness, k + 3 k3 x0^2 at the equilibrium k x0 + k3 x0^3 = F
    (solved here by hand: Newton on the cubic)."""
    net = tmp_path / "hardening.net"
    net.write_text("M1 a 2\nK1 a 0 poly=100,0,1e6\nD1 a 0 3\nF1 a 0 5\n")
    x0 = 0.0
    for _ in range(60):
        x0 -= (100 * x0 + 1e6 * x0**3 - 5) / (100 + 3e6 * x0**2)
    tangent = 100 + 3e6 * x0**2
    r = cli("ss", str(net), "--steps", "--at", "equilibrium")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("linearised about the equilibrium")
    assert r.stdout.count("linearised about") == 1
    graph = r.stdout.split("1. The graph")[1].split("2. The normal tree")[0]
    assert "F1: force source, a -> 0, the small-signal input: its deviation from its " \
        "value at the operating point, 5 [N]" in graph
    shown = float(re.search(r"K1: spring, a -> 0, value ([0-9.]+)", graph).group(1))
    assert abs(shown / tangent - 1) < 1e-12
    r = cli("ss", str(net), "--steps", "--at", "equilibrium", "--latex")
    assert r.returncode == 0 and "linearised about" in r.stderr
    text = " ".join(compile_tex(r.stdout, tmp_path).split())
    assert "The small-signal state space of" in text
    assert "The small-signal network. linearised about the equilibrium" in text
    assert "the small-signal input: its deviation from its value at the operating point" in text
