"""scripts/tables.py (make tables): markers name a command; its table is spliced in, the rest kept."""

from __future__ import annotations

import importlib.util
import sys

import pytest

from tracking_zoo.paths import project_root

_spec = importlib.util.spec_from_file_location("tables", project_root() / "scripts" / "tables.py")
tables = importlib.util.module_from_spec(_spec)
sys.modules["tables"] = tables
_spec.loader.exec_module(tables)

DOC = """# Title

Text before.

<!-- table: printf '| a |\\n|---|\\n| 1 |\\n' -->
| a |
|---|
| old |
<!-- /table -->

Between.

<!-- table: SWEEP -->
stale
<!-- /table -->
After.
"""


def test_splices_stdout_tables_and_sweep_folders(tmp_path):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "table.md").write_text("# quickstart\n\n| Method | MGTA |\n|---|---|\n| gnn | 0.93 |\n")
    doc = DOC.replace("SWEEP", f"echo progress; echo {sweep}")
    cmds = tables.commands(doc)
    assert len(cmds) == 2
    found = {c: tables.run(c, cwd=tmp_path) for c in cmds}
    out = tables.splice(doc, found)
    assert "| 1 |" in out and "| old |" not in out
    assert "| gnn | 0.93 |" in out and "stale" not in out and "# quickstart" not in out
    assert out.startswith("# Title\n\nText before.\n") and "\nBetween.\n" in out and out.endswith("After.\n")
    assert tables.splice(out, found) == out  # idempotent


def test_a_failing_or_tableless_command_changes_nothing(tmp_path):
    path = tmp_path / "README.md"
    path.write_text(DOC.replace("SWEEP", "echo no table here"))
    assert tables.main([str(path)]) == 1
    assert path.read_text() == DOC.replace("SWEEP", "echo no table here")
    with pytest.raises(tables.TableError, match="exited with 3"):
        tables.run("exit 3", cwd=tmp_path)


def test_main_rewrites_only_the_markers_it_ran(tmp_path):
    path = tmp_path / "README.md"
    doc = DOC.replace("SWEEP", "exit 9")
    path.write_text(doc)
    assert tables.main([str(path), "--only", "printf"]) == 0
    text = path.read_text()
    assert "| 1 |" in text and "stale" in text  # the exit-9 marker was not selected, so not run


def test_separate_tables_in_the_output_stay_apart(tmp_path):
    out = "progress 1/2\n| a |\n|---|\n| 1 |\nthreads 2:\n| b |\n|---|\n| 2 |\n{\"json\": 1}\n"
    assert tables.table_of(out, tmp_path) == "| a |\n|---|\n| 1 |\n\n| b |\n|---|\n| 2 |\n"


def test_edits_made_while_the_commands_ran_are_kept(tmp_path):
    path = tmp_path / "README.md"
    # the command edits the file, as a person might while a long sweep runs
    path.write_text(f"Before.\n\n<!-- table: sed -i s/^Before/Edited/ {path}; echo '| 2 |' -->\n| 1 |\n<!-- /table -->\n")
    assert tables.main([str(path)]) == 0
    assert path.read_text().startswith("Edited.\n") and "\n| 2 |\n" in path.read_text()


def test_a_numbered_marker_takes_that_table_alone(tmp_path):
    path = tmp_path / "README.md"
    two = "printf 'caption\\n| a |\\n|---|\\n| 1 |\\nbetween\\n| b |\\n|---|\\n| 2 |\\n'"
    path.write_text(f"<!-- table 2: {two} -->\n| old |\n<!-- /table -->\n\n<!-- table: {two} -->\nx\n<!-- /table -->\n")
    assert tables.main([str(path)]) == 0
    first, second = path.read_text().split("\n\n", 1)
    assert first == f"<!-- table 2: {two} -->\n| b |\n|---|\n| 2 |\n<!-- /table -->"
    assert second.split(" -->\n", 1)[1] == "| a |\n|---|\n| 1 |\n\n| b |\n|---|\n| 2 |\n<!-- /table -->\n"
    assert tables.commands(path.read_text()) == [two, two]


def test_a_numbered_marker_past_the_tables_changes_nothing(tmp_path):
    path = tmp_path / "README.md"
    doc = "<!-- table 3: printf '| a |\\n' -->\n| old |\n<!-- /table -->\n"
    path.write_text(doc)
    assert tables.main([str(path)]) == 1
    assert path.read_text() == doc


def test_check_finds_unclosed_and_empty_markers_without_running_anything(tmp_path, capsys):
    good, bad = tmp_path / "good.md", tmp_path / "bad.md"
    good.write_text(DOC.replace("SWEEP", "exit 9").replace("stale", "| stale |"))
    bad.write_text("Intro.\n\n<!-- table: exit 9 -->\nno table\n<!-- /table -->\n\n<!-- table 1: exit 8 -->\n| a |\n")
    assert tables.main(["--check", str(good)]) == 0
    assert "2 tables in 1 files" in capsys.readouterr().out
    assert tables.main(["--check", str(good), str(bad)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{bad}: line 7: no '<!-- /table -->' after '<!-- table 1: exit 8 -->'",
                   f"{bad}: line 3: no table under '<!-- table: exit 9 -->'"]


def test_the_projects_own_markers_are_well_formed():
    assert tables.main(["--check"]) == 0
    results = project_root() / "docs" / "results.md"
    assert len(tables.commands(results.read_text())) >= 10  # every result table, each beside its command
