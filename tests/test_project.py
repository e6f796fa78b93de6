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
