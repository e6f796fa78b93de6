"""Issue 19's promise as a table: every command in ``ve-circuits --help`` against the ten
hostile families, each cell the test that covers it (``path::test_function``, optionally with
a ``[parametrize id]``) or, where the family cannot apply, the written reason (``none: ...``).

The test checks that the table's commands are exactly ``cli.app.COMMANDS`` (a new command
without hostile coverage fails here), that every named test function exists in the named
file (and its id appears there), and that no family is left without a test or a reason.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

FAMILIES = ("empty file", "binary file", "nan/inf", "1e+-300", "huge size", "wrong unit",
            "output is a folder", "symlink", "read-only folder", "SIGTERM mid-write")

NF = "tests/hostile/test_netlist_files.py::"
EC = "tests/hostile/test_every_command.py::"
SW = "tests/test_safeio_writes.py::"
CO = "tests/hostile/test_core.py::"
CA = "tests/hostile/test_cards.py::"
RO = "tests/hostile/test_rods.py::"
MS = "tests/hostile/test_materials_signals.py::"
MC = "tests/hostile/test_materials_master_curve.py::"
PU = "tests/hostile/test_pump.py::"

NO_FILE_OUT = "none: writes no file (its report goes to stdout)"
ONE_WRITER = ("none: no file option; stdout only (every file goes through safeio.write_atomic:"
              " test_only_the_one_writer_writes_files)")


def _netlist_reader() -> dict[str, str]:
    every = NF + "test_every_netlist_reader_refuses_them_too"
    return {"empty file": every + "[empty]", "binary file": every + "[binary]",
            "nan/inf": every + "[nan]", "1e+-300": every + "[1e301]",
            "huge size": every + "[huge file]", "wrong unit": every + "[wrong unit]"}


def _writer(option: str) -> dict[str, str]:
    """The output families of a command through one of its WRITERS entries."""
    return {"output is a folder": SW + f"test_every_writer_refuses_a_folder[{option}]",
            "symlink": SW + "test_every_writer_refuses_to_replace_through_a_symlink_without_force",
            "read-only folder": SW + f"test_every_writer_refuses_a_read_only_folder[{option}]",
            "SIGTERM mid-write": SW + "test_a_signal_mid_write_leaves_no_temporary_file"
            f"[{option}-TERM]"}


def _no_output() -> dict[str, str]:
    return {"output is a folder": NO_FILE_OUT, "symlink": CO + "test_symlink_loop",
            "read-only folder": NO_FILE_OUT, "SIGTERM mid-write": NO_FILE_OUT}


def _cards(command: str) -> dict[str, str]:
    if command in ("analyze", "torque", "fit"):
        every = EC + f"test_card_readers_refuse_the_families[{command}]"
        return {"empty file": every, "binary file": every, "nan/inf": every,
                "1e+-300": EC + "test_a_load_of_1e_minus_300_is_a_zero_load_not_a_fault"
                f"[{command}]",
                "huge size": every, "wrong unit": every}
    bad = CA + ("test_downhole_refuses_a_bad_card" if command == "downhole"
                else "test_every_other_reader_refuses_a_bad_card")
    return {"empty file": bad, "binary file": bad, "nan/inf": bad,
            "1e+-300": CA + "test_loads_near_1e300_are_refused_or_finite",
            "huge size": EC + "test_every_data_reader_refuses_a_file_over_the_input_cap",
            "wrong unit": bad}


def _course(command: str) -> dict[str, str]:
    group = "bode pzmap equivalent" if command in ("bode", "pzmap") else \
        "phase loop simulate --units"
    every = EC + f"test_course_and_other_netlist_readers_refuse_the_families[{group}]"
    return {f: every for f in FAMILIES[:6]}


COVERAGE: dict[str, dict[str, str]] = {
    "check": {"empty file": NF + "test_check_refuses_the_generic_families",
              "binary file": NF + "test_check_refuses_the_generic_families",
              "nan/inf": NF + "test_check_refuses_the_generic_families",
              "1e+-300": NF + "test_check_refuses_the_generic_families",
              "huge size": NF + "test_check_refuses_the_generic_families",
              "wrong unit": NF + "test_check_refuses_the_generic_families", **_no_output()},
    "ss": {**_netlist_reader(), **_no_output()},
    "tf": {**_netlist_reader(), **_no_output()},
    "compare": {**_netlist_reader(), **_no_output(),
                "huge size": EC + "test_every_data_reader_refuses_a_file_over_the_input_cap"},
    "demo": {**{f: "none: reads no file (the seed paper's models are built in)"
                for f in FAMILIES[:6]},
             "output is a folder": SW + "test_the_folder_writers_refuse_a_file_or_a_read_only_"
             "folder_before_any_work[demo]",
             "symlink": "none: --figures names a folder; a link to a file is 'not a folder' "
             "(test_the_folder_writers_refuse_a_file_or_a_read_only_folder_before_any_work)",
             "read-only folder": SW + "test_the_folder_writers_refuse_a_file_or_a_read_only_"
             "folder_before_any_work[demo]",
             "SIGTERM mid-write": "none: each figure goes through safeio.save_plot, the writer "
             "whose signal handling test_a_signal_mid_write_leaves_no_temporary_file proves"},
    "analog": {**_netlist_reader(), **_writer("analog -o")},
    "spice": {**_netlist_reader(), **_writer("spice -o")},
    "simulate": {**_netlist_reader(), **_writer("simulate --plot"),
                 "wrong unit": EC + "test_course_and_other_netlist_readers_refuse_the_families"
                 "[phase loop simulate --units]"},
    "fit": {**_cards("fit"), **_writer("fit --table")},
    "rodstring": {"empty file": RO + "test_rodstring_refuses_a_bad_rods_file",
                  "binary file": RO + "test_rodstring_refuses_a_bad_rods_file",
                  "nan/inf": RO + "test_rodstring_refuses_a_bad_rods_file",
                  "1e+-300": RO + "test_rodstring_refuses_a_bad_rods_file",
                  "huge size": RO + "test_too_many_cells_are_refused_before_the_netlist_is_built",
                  "wrong unit": RO + "test_rodstring_refuses_a_bad_rods_file",
                  **_writer("rodstring -o")},
    "downhole": {**_cards("downhole"), **_writer("downhole --csv")},
    "fit-rods": {**_cards("fit-rods"), **_writer("fit-rods --plot")},
    "draw": {**_netlist_reader(), **_writer("draw -o")},
    "material": {**_netlist_reader(), **_writer("material -o")},
    "equivalent": {**_netlist_reader(), **_no_output(),
                   "wrong unit": EC + "test_course_and_other_netlist_readers_refuse_the_"
                   "families[bode pzmap equivalent]"},
    "fit-material": {"empty file": MS + "test_fit_material_refuses_bad_data_naming_the_file",
                     "binary file": MS + "test_fit_material_refuses_bad_data_naming_the_file",
                     "nan/inf": MS + "test_fit_material_refuses_bad_data_naming_the_file",
                     "1e+-300": MS + "test_fit_material_refuses_bad_data_naming_the_file",
                     "huge size": EC + "test_fit_material_counts_its_arms_before_the_fit",
                     "wrong unit": MS + "test_fit_material_refuses_bad_data_naming_the_file",
                     **_writer("fit-material -o")},
    "master-curve": {
        **{f: MC + "test_master_curve_refuses_bad_sweeps_naming_the_file" for f in FAMILIES[:6]},
        "huge size": EC + "test_every_data_reader_refuses_a_file_over_the_input_cap",
        **_writer("master-curve --out")},
    "leakage": {"empty file": "none: reads no file (every input is an option)",
                "binary file": "none: reads no file (every input is an option)",
                "nan/inf": PU + "test_leakage_refuses_values_no_pump_has",
                "1e+-300": PU + "test_leakage_refuses_values_no_pump_has",
                "huge size": PU + "test_leakage_refuses_a_density_no_fluid_has",
                "wrong unit": PU + "test_leakage_refuses_values_no_pump_has",
                "output is a folder": ONE_WRITER, "symlink": ONE_WRITER,
                "read-only folder": ONE_WRITER, "SIGTERM mid-write": ONE_WRITER},
    "predict": {"empty file": EC + "test_predict_refuses_a_bad_rods_file_of_every_family",
                "binary file": EC + "test_predict_refuses_a_bad_rods_file_of_every_family",
                "nan/inf": PU + "test_predict_refuses_before_the_work",
                "1e+-300": PU + "test_predict_refuses_before_the_work",
                "huge size": PU + "test_predict_refuses_before_the_work",
                "wrong unit": EC + "test_well_readers_refuse_the_families[predict --unit]",
                **_writer("predict --plot")},
    "analyze": {**_cards("analyze"), **_writer("analyze --csv")},
    "torque": {**_cards("torque"), **_writer("torque --csv")},
    "design": {"empty file": EC + "test_well_readers_refuse_the_families[design]",
               "binary file": EC + "test_well_readers_refuse_the_families[design]",
               "nan/inf": EC + "test_well_readers_refuse_the_families[design]",
               "1e+-300": EC + "test_well_readers_refuse_the_families[design]",
               "huge size": EC + "test_design_counts_a_huge_sweep_before_it_runs",
               "wrong unit": EC + "test_well_readers_refuse_the_families[design]",
               **_writer("design --csv")},
    "bode": {**_course("bode"), **_writer("bode --csv"),
             "huge size": EC + "test_a_course_sweep_over_its_count_is_refused"},
    "pzmap": {**_course("pzmap"), **_writer("pzmap --csv"),
              "1e+-300": EC + "test_pzmap_prints_no_pole_floating_point_lost"},
    "loop": {**_course("loop"), **_writer("loop --csv"),
             "1e+-300": EC + "test_loop_under_a_load_beyond_1e300_answers_in_finite_numbers_"
             "or_refuses"},
    "phase": {**_course("phase"), **_writer("phase --csv"),
              "huge size": EC + "test_phase_refuses_a_huge_grid_before_it_runs"},
    "examples": {**{f: "none: reads no file (copies the shipped examples)"
                    for f in FAMILIES[:6]},
                 "output is a folder": EC + "test_examples_into_a_file_or_a_read_only_folder",
                 "symlink": "none: DIR is a folder; a link to a file is 'not a folder' "
                 "(test_the_folder_writers_refuse_a_file_or_a_read_only_folder_before_any_work)",
                 "read-only folder": SW + "test_the_folder_writers_refuse_a_file_or_a_read_"
                 "only_folder_before_any_work[examples]",
                 "SIGTERM mid-write": "none: each file goes through safeio.write_atomic, whose "
                 "signal handling test_a_signal_mid_write_leaves_no_temporary_file proves"},
}


def _defined(path: Path, function: str, case: str | None) -> bool:
    text = path.read_text(encoding="utf-8")
    if not re.search(rf"^def {re.escape(function)}\(", text, re.MULTILINE):
        return False
    # a parametrize id is a string in the file ("predict --unit", "[huge file]" ...)
    return case is None or case in text or case.removesuffix("-TERM") in text


def _literal(path: Path, name: str) -> list[str]:
    """The value of the module-level list ``name`` in ``path`` (read, not imported)."""
    import ast

    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(getattr(t, "id", None) == name for t in targets):
                return ast.literal_eval(node.value)
    raise AssertionError(f"no {name} in {path}")


def test_every_sigterm_cell_is_a_case_that_runs():
    # the signal test's ids come from SIGNALLED, the output tests' from WRITERS' names
    signalled = set(_literal(ROOT / SW.rstrip(":"), "SIGNALLED"))
    for command, row in COVERAGE.items():
        cell = row["SIGTERM mid-write"]
        if "::" in cell:
            assert cell.split("[")[1].removesuffix("-TERM]") in signalled, (command, cell)


def test_the_matrix_names_every_command_of_the_cli():
    from ve_circuits.cli.app import COMMANDS

    commands = {name for names in COMMANDS.values() for name in names}
    assert set(COVERAGE) == commands, (commands - set(COVERAGE), set(COVERAGE) - commands)


def test_every_family_has_a_test_or_a_written_reason():
    missing = [(c, f) for c, row in COVERAGE.items() for f in FAMILIES if not row.get(f)]
    assert missing == []
    extra = [(c, f) for c, row in COVERAGE.items() for f in row if f not in FAMILIES]
    assert extra == []
    for command, row in COVERAGE.items():
        for family, cell in row.items():
            assert "::" in cell or (cell.startswith("none: ") and len(cell) > 20), (
                command, family, cell)


def test_every_named_test_exists():
    absent = []
    for command, row in COVERAGE.items():
        for family, cell in row.items():
            if "::" not in cell:
                continue
            path, _, node = cell.partition("::")
            function, _, case = node.partition("[")
            file = ROOT / path
            if not file.is_file() or not _defined(file, function, case.rstrip("]") or None):
                absent.append((command, family, cell))
    assert absent == []


def test_the_check_finds_a_test_that_is_not_there():
    assert not _defined(ROOT / EC.rstrip(":"), "test_no_such_test", None)
    assert _defined(ROOT / EC.rstrip(":"), "test_pzmap_prints_no_pole_floating_point_lost",
                    None)
