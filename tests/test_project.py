"""The project's own promises: the README's set-up commands are what CI runs."""

from __future__ import annotations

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


def _package_modules() -> dict[str, Path]:
    package = ROOT / "ve_circuits"
    modules = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def test_no_import_cycles_between_modules():
    # Counting imports inside functions too: a lazy import that closes a cycle is
    # still a cycle in the design, only one that fails later.
    import ast

    import networkx as nx

    modules = _package_modules()
    graph = nx.DiGraph()
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            for target in targets:
                if target in modules and target not in (name, "ve_circuits"):
                    graph.add_edge(name, target)
    assert graph.number_of_edges() > 20  # the walk really saw the package's imports
    assert list(nx.simple_cycles(graph)) == []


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
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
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
