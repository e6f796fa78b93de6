"""The project's own promises: the README's set-up commands are what CI runs."""

from __future__ import annotations

import functools
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Set up and run", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.+?)\n```", section)


def test_readme_has_exactly_two_setup_commands_demo_and_tests():
    commands = _readme_commands()
    assert len(commands) == 2
    assert commands[0].startswith("python3 -m venv") and commands[0].endswith("demo")
    assert "pytest" in commands[1]


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert _readme_commands()[1] in ci


def test_ci_runs_the_slow_tests_the_readme_command_leaves_out():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    readme = _readme_commands()[1]
    assert readme.endswith('-m "not slow"')
    assert ci.index(readme) < ci.index(".venv/bin/python -m pytest -n auto -m slow")


def test_runtime_dependencies_are_only_the_five():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = sorted(re.split(r"[<>=!~ ]", d)[0] for d in project["dependencies"])
    assert names == ["matplotlib", "networkx", "numpy", "scipy", "sympy"]


def test_lazy_exports_do_not_collide_with_submodules():
    # Importing a submodule sets the package attribute of that name to the module,
    # which would shadow a function exported lazily under the same name.
    import importlib

    import ve_circuits

    modules = {p.stem for p in (ROOT / "ve_circuits").glob("*.py")}
    modules |= {p.parent.name for p in (ROOT / "ve_circuits").glob("*/__init__.py")}
    assert not modules & set(ve_circuits._LAZY)
    for module in set(ve_circuits._LAZY.values()):
        importlib.import_module(f"ve_circuits.{module}")
    assert callable(ve_circuits.simulate) and callable(ve_circuits.fit_card)


def test_readme_python_example_runs(monkeypatch):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.+?)\n```", text, re.S)
    assert blocks
    monkeypatch.chdir(ROOT)
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "__readme__"})


@functools.cache
def _parsed(path: Path):
    """The module at ``path`` parsed once per test process (the rules below read every
    module of the package many times over; the trees are only read)."""
    import ast

    return ast.parse(path.read_text(encoding="utf-8"))


@functools.cache
def _package_modules() -> dict[str, Path]:
    package = ROOT / "ve_circuits"
    modules = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def _imports(name: str, path: Path, modules) -> list[tuple[str, str | None, int]]:
    """``(module imported, name taken from it or None, line)`` for every import of the
    package in one module, at any depth (imports inside functions count: a lazy
    import is still an arrow of the design), relative imports resolved."""
    import ast

    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(_parsed(path)):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            if not base.startswith("ve_circuits"):
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.append((sub, None, node.lineno) if sub in modules
                             else (base, alias.name, node.lineno))
        elif isinstance(node, ast.Import):
            found += [(a.name, None, node.lineno) for a in node.names
                      if a.name.startswith("ve_circuits")]
    return found


def _import_graph():
    import networkx as nx

    modules = _package_modules()
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        for target, _, line in _imports(name, path, modules):
            while target not in modules:  # ve_circuits.x.y.z -> the module that holds it
                target = target.rpartition(".")[0]
            if target not in (name, "ve_circuits"):
                graph.add_edge(name, target, line=line)
    return graph


def test_import_reader_by_hand(tmp_path):
    # a relative import, an import inside a function, a name and a submodule
    path = tmp_path / "b.py"
    path.write_text("from .a import f\ndef g():\n    from ve_circuits.p import a\n"
                    "import ve_circuits.p.a as m\nfrom ..q import _h\n")
    modules = {"ve_circuits.p.a": None, "ve_circuits.p.b": path}
    assert set(_imports("ve_circuits.p.b", path, modules)) == {
        ("ve_circuits.p.a", None, 3), ("ve_circuits.p.a", None, 4),
        ("ve_circuits.p.a", "f", 1), ("ve_circuits.q", "_h", 5)}


def test_no_import_cycles_between_modules():
    import networkx as nx

    graph = _import_graph()
    assert graph.number_of_edges() > 300  # the walk really saw the package's imports
    assert list(nx.simple_cycles(graph)) == []


# The layers, lowest first (docs/architecture.md draws them): a module imports only
# from its own layer or below.  A package or top-level module missing here fails the
# test below: place a new one in the layer it belongs to.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "units", "budget", "safeio", "checks", "comments", "_gc", "_moved",
     "_lazy"),  # foundation
    ("numerics", "fitting", "motion"),  # numbers only: eigen-solvers, kernels, least
    # squares; and the polished rod's motion over a stroke (kinematics, no network)
    ("netlist",),  # the language: kinds, parser, topology
    ("analysis",),  # symbolic and numeric state space, transfer functions
    ("timedomain",),  # time responses, waveforms, the switching engine
    ("analog", "drawing", "plots"),  # other views of a netlist: SPICE, analogues, pictures
    ("wells", "materials"),  # subjects built on the engine
    ("pump", "unit"),  # the pump, built on wells
    ("figures", "demo", "teaching"),  # the paper's figures, the demo, the course helpers
    ("cli", "__main__", "ve_circuits"),  # the command line; the package's front door
)


def _layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else module
    for rank, names in enumerate(LAYERS):
        if top in names:
            return rank
    raise AssertionError(f"{module}: in no layer of LAYERS (tests/test_project.py)")


def test_every_module_is_in_a_layer():
    for module in _package_modules():
        _layer(module)


def test_no_import_from_a_higher_layer():
    graph = _import_graph()
    upward = [f"{a} -> {b} (line {graph.edges[a, b]['line']})" for a, b in graph.edges
              if _layer(b) > _layer(a)]
    assert upward == []


def test_no_imports_of_another_modules_private_names():
    import ast

    modules = _package_modules()
    private = []
    for name, path in modules.items():
        for target, taken, line in _imports(name, path, modules):
            if taken and taken.startswith("_") and not taken.startswith("__") and target != name:
                private.append(f"{name}:{line}: {target}.{taken}")
        # module.attr on a module of the package bound to a name (import x.y as m)
        bound = {a.asname or a.name for n in ast.walk(_parsed(path))
                 if isinstance(n, ast.Import | ast.ImportFrom) for a in n.names
                 if (isinstance(n, ast.Import) and a.name.startswith("ve_circuits") and a.asname)
                 or (isinstance(n, ast.ImportFrom) and f"{n.module}.{a.name}" in modules)}
        for n in ast.walk(_parsed(path)):
            if (isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                    and n.value.id in bound and n.attr.startswith("_")
                    and not n.attr.startswith("__")):
                private.append(f"{name}:{n.lineno}: {n.value.id}.{n.attr}")
    assert private == []


def _defined_at_top(names: set[str]) -> dict[str, list[str]]:
    """Modules of the package that define any of ``names`` at their top level
    (a function, a class or an assignment), each with the names it defines."""
    import ast

    found: dict[str, list[str]] = {}
    for module, path in _package_modules().items():
        for node in _parsed(path).body:
            if isinstance(node, ast.FunctionDef | ast.ClassDef):
                defined = [node.name]
            elif isinstance(node, ast.Assign | ast.AnnAssign):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                defined = [t.id for t in targets if isinstance(t, ast.Name)]
            else:
                continue
            for d in defined:
                if d in names:
                    found.setdefault(module, []).append(d)
    return found


# One meaning, one definition: (what, the module that defines it, the names a copy
# would go by).  Any of the names defined elsewhere, or twice, is a second copy.
ONE_DEFINITION: list[tuple[str, str, set[str]]] = [
    ("the phi1/phi2 (first-order hold) kernel", "ve_circuits.numerics.kernels",
     {"phi12", "_phi12", "_phi"}),
    # the classical engine's periodic steady state starts from periodic_modal_start and runs
    # the modes with modal_recurrence: a second runner of the periodic modes is refused
    ("the periodic modal kernel", "ve_circuits.numerics.kernels",
     {"periodic_modal", "_modal_periodic", "periodic_modal_start", "_periodic_modal_start",
      "modal_recurrence", "_modal_run", "step_classes", "_step_classes"}),
    ("the banded and modal eigen-solvers", "ve_circuits.numerics.banded",
     {"classical_modes", "ClassicalModes", "TridiagonalVectors"}),
    ("the switching engine", "ve_circuits.timedomain.switching",
     {"simulate_switched", "switched_system", "SwitchedSystem"}),
    ("the rod string", "ve_circuits.wells.rodstring", {"RodString"}),
    # predict.polished_rod_motion(well, t) stays: it asks ve_circuits.motion for the well's
    # motion (an adapter, no kinematics of its own)
    ("polished-rod motion", "ve_circuits.motion",
     {"kinematics_curve", "_harmonic", "HarmonicMotion", "SliderCrankMotion"}),
    ("standard gravity g", "ve_circuits.units", {"G", "GRAVITY", "_G"}),
    # timedomain.series picks the force and time units it accepts out of UNITS (a view of
    # the one table, not a table of its own numbers)
    ("the unit tables", "ve_circuits.units", {"LBF", "_LBF", "FT", "IN", "PSI", "LB_FT3"}),
    ("the atomic writer", "ve_circuits.safeio",
     {"write_atomic", "_atomic_write", "_save_atomically"}),
    # series._declared asks the one reader (loose) and refuses what it could not read
    ("the card/series comment reader", "ve_circuits.comments",
     {"read_comments", "read_comment", "_DECLARED_RE"}),
]

# TO ENABLE AT MERGE (lead): the one-definition rules whose fix is on another branch
# this round.  Each still has copies on this branch (the test below says so); once the
# branch that unifies it is merged, that test fails for it: move its row up into
# ONE_DEFINITION (and set the module to the one the branch chose).
ONE_DEFINITION_AT_MERGE: list[tuple[str, str, set[str]]] = []


def _copies(module: str, names: set[str]) -> dict[str, list[str]]:
    """Where the names are defined, if anywhere but once each in ``module`` ({} if not)."""
    found = _defined_at_top(names)
    own = found.get(module, [])
    if list(found) == [module] and len(own) == len(set(own)):
        return {}
    return found or {module: []}


def test_one_definition_checker_by_hand():
    # the netlist's frame node is defined once, in the parser
    assert _copies("ve_circuits.netlist.parser", {"FRAME"}) == {}
    assert _copies("ve_circuits.errors", {"FRAME"}) == {"ve_circuits.netlist.parser": ["FRAME"]}
    assert _copies("ve_circuits.errors", {"NO_SUCH_NAME"}) == {"ve_circuits.errors": []}


def test_one_definition_of_each():
    copies = {what: found for what, module, names in ONE_DEFINITION
              if (found := _copies(module, names))}
    assert copies == {}


def test_rules_to_enable_at_merge_still_have_copies_here():
    # A rule that holds already belongs in ONE_DEFINITION, checked for good.
    holding = [what for what, module, names in ONE_DEFINITION_AT_MERGE
               if not _copies(module, names)]
    assert holding == [], f"these hold now: move them into ONE_DEFINITION: {holding}"


# Functions past ~80 lines of code (docstrings not counted) are split into named steps;
# none is left (a function that must stay longer is listed here with its length as a cap).
LONG_FUNCTIONS: dict[tuple[str, str], int] = {}


def _code_lines(node) -> int:
    """Lines of a function from its signature to its end, less its docstring."""
    import ast

    length = node.end_lineno - node.lineno + 1
    first = node.body[0]
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        length -= first.end_lineno - first.lineno + 1
    return length


def test_long_functions_do_not_grow():
    import ast

    found = {}
    for path in (ROOT / "ve_circuits").rglob("*.py"):
        for node in ast.walk(_parsed(path)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = _code_lines(node)
                if length > 80:
                    found[(path.relative_to(ROOT / "ve_circuits").as_posix(), node.name)] = length
    grown = {k: (v, LONG_FUNCTIONS.get(k)) for k, v in found.items()
             if v > LONG_FUNCTIONS.get(k, 80)}
    assert grown == {}, f"functions past 80 lines (length, allowed): {grown}"


# The public functions the command line calls that ve_circuits/__init__ does not export
# itself (tf --numeric, simulate --input, spice --run, the netlist reader).
CLI_FACING = [
    "ve_circuits.analysis.laplace:numeric_factors",
    "ve_circuits.analysis.laplace:numeric_factors_all",
    "ve_circuits.timedomain.timeresponse:parse_waveform",
    "ve_circuits.timedomain.timeresponse:source_waveform",
    "ve_circuits.timedomain.timeresponse:check_response",
    "ve_circuits.analog.spice:reference_response",
    "ve_circuits.wells.cards:parse_card",
]
# Errors defined next to their subject, listed in errors.py's hierarchy and docs/errors.md.
_SUBCLASSES = {"CardError": "ve_circuits.wells.cards", "FitError": "ve_circuits.wells.fit",
               "ExpressionError": "ve_circuits.netlist.expr",
               "UsageError": "ve_circuits.cli.common"}


def _raises_section(doc: str) -> list[str]:
    """The exception names of a numpydoc ``Raises`` section ([] if there is none)."""
    lines = doc.splitlines()
    for i, line in enumerate(lines[:-1]):
        if line.strip() == "Raises" and set(lines[i + 1].strip()) == {"-"}:
            names: list[str] = []
            for entry in lines[i + 2:]:
                if not entry.strip():
                    continue
                if entry[:1].isspace():  # a description line
                    continue
                if entry.strip() in ("Warns", "Examples", "See Also", "Notes", "Returns"):
                    break
                names += [n.strip() for n in entry.split(",")]
            return names
    return []


def _exported_functions() -> dict[str, object]:
    import importlib
    import inspect

    import ve_circuits as vc

    found = {name: getattr(vc, name) for name in vc.__all__
             if inspect.isfunction(getattr(vc, name))}
    for spec in CLI_FACING:
        module, name = spec.split(":")
        found[spec] = getattr(importlib.import_module(module), name)
    return found


def test_raises_section_parser_by_hand():
    doc = "Do.\n\nRaises\n------\nTypeError, NetlistError\n    why\nAnalysisError\n    why\n"
    assert _raises_section(doc) == ["TypeError", "NetlistError", "AnalysisError"]
    assert _raises_section("Do.\n\nRaises :class:`AnalysisError` on failure.\n") == []


def test_every_exported_function_documents_what_it_raises():
    import builtins
    import importlib
    import inspect

    from ve_circuits import errors

    docs = (ROOT / "docs" / "errors.md").read_text(encoding="utf-8")
    functions = _exported_functions()
    assert len(functions) >= 25  # the 18 of __init__ and the CLI-facing ones
    missing, unknown = [], {}
    for name, function in functions.items():
        names = _raises_section(inspect.getdoc(function) or "")
        if not names:
            missing.append(name)
        for exc in names:
            short = exc.rsplit(".", 1)[-1]
            if exc in ("TypeError", "ValueError") or exc in errors.__all__:
                cls = getattr(errors, exc, None) or getattr(builtins, exc, None)
                ok = isinstance(cls, type) and issubclass(cls, Exception)
            elif short in _SUBCLASSES:
                cls = getattr(importlib.import_module(_SUBCLASSES[short]), short)
                ok = issubclass(cls, errors.VeCircuitsError) and short in docs
            else:
                ok = False
            if not ok or short not in docs:
                unknown.setdefault(name, []).append(exc)
    assert missing == [], f"no numpydoc Raises section: {missing}"
    assert unknown == {}, f"raises names not in ve_circuits.errors nor docs/errors.md: {unknown}"


# Subpackages whose every raise is an error of the ve_circuits.errors hierarchy (a
# ValueError subclass where callers caught ValueError): no bare builtin exception.
OWN_ERRORS_ONLY = ("pump",)


def test_listed_packages_raise_only_the_hierarchy():
    import ast
    import builtins

    bare = []
    for package in OWN_ERRORS_ONLY:
        for path in (ROOT / "ve_circuits" / package).rglob("*.py"):
            for node in ast.walk(_parsed(path)):
                if isinstance(node, ast.Raise) and node.exc is not None:
                    exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                    if isinstance(exc, ast.Name) and isinstance(getattr(builtins, exc.id, None),
                                                                type):
                        bare.append(f"{path.relative_to(ROOT)}:{node.lineno}: {exc.id}")
    assert bare == []


def test_the_command_line_holds_no_solver():
    # Physics belongs to the library: a cli module that needs scipy (a root finder,
    # an integrator) is computing what a library function should.
    import ast

    modules = _package_modules()
    solving = []
    for name, path in modules.items():
        if name.startswith("ve_circuits.cli"):
            for node in ast.walk(_parsed(path)):
                if isinstance(node, ast.Import | ast.ImportFrom):
                    mod = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
                    if mod and mod.split(".")[0] == "scipy":
                        solving.append(f"{name}:{node.lineno}")
    assert solving == []


def test_app_only_routes():
    # cli/app.py defines no command: every subcommand is registered by its own module
    import ast

    tree = ast.parse((ROOT / "ve_circuits" / "cli" / "app.py").read_text(encoding="utf-8"))
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert not {f for f in functions if f.startswith("cmd_")}
    assert "add_parser" not in (ROOT / "ve_circuits" / "cli" / "app.py").read_text("utf-8")


def test_old_paths_of_moved_modules_still_import():
    import importlib

    for old, new in [("ve_circuits.pump.netvalves", "ve_circuits.timedomain.netswitches"),
                     ("ve_circuits.pump.switching", "ve_circuits.timedomain.switching"),
                     ("ve_circuits.timedomain.banded", "ve_circuits.numerics.banded")]:
        assert importlib.import_module(old) is importlib.import_module(new)
    from ve_circuits.pump.netvalves import simulate_valves

    from ve_circuits.timedomain.netswitches import simulate_switches

    assert simulate_valves is simulate_switches
