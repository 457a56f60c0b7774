import json
import os
import subprocess
import sys

import pytest

from tracking_zoo.cli import main


def test_plugins_json_shape(fake_plugins, capsys):
    assert main(["plugins", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"detector", "tracker", "executor", "dataset", "failed"}
    assert {"name": "fake_detector", "distribution": "<registered: tests-fakes>", "version": "?"} in doc["detector"]


def test_bad_input_exits_nonzero_with_one_paragraph(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err
    assert "config file not found" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_debug_shows_traceback(tmp_path, capsys):
    assert main(["--debug", "run", str(tmp_path / "missing.yaml")]) == 2
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.parametrize("args", [[], ["plugins"], ["run"], ["sweep"], ["data", "generate"], ["train"]])
def test_help_everywhere(args):
    out = subprocess.run([sys.executable, "-m", "tracking_zoo.cli", *args, "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "usage: tz" in out.stdout


def test_import_is_light():
    code = "import sys, tracking_zoo, tracking_zoo.registry; print(sorted(m for m in ('torch', 'open3d', 'sapien', 'trimesh', 'rerun') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _parsers(parser, path=()):
    """(command path, parser) of every parser of tz: the top level, each command, each command's actions."""
    import argparse

    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def test_global_options_on_every_command_and_action():
    from tracking_zoo.cli import build_parser

    leaves = dict(_parsers(build_parser()))
    assert ("plugin", "new") in leaves and ("data", "generate") in leaves and ("track",) in leaves
    for path, parser in leaves.items():
        assert {"--quiet", "-q", "--debug"} <= set(parser._option_string_actions), path


def test_plugin_new_takes_quiet_after_its_arguments(tmp_path, capsys):
    folder = tmp_path / "tz-h1"
    assert main(["plugin", "new", "tracker", "h1_probe", "--dir", str(folder), "--quiet"]) == 0  # was: unrecognized
    assert capsys.readouterr().out.strip().splitlines()[-1] == str(folder)
    assert main(["plugin", "new", "detector", "h1_probe", "--dir", str(tmp_path / "b"), "--debug", "-q"]) == 0


def test_reader_that_closes_early_is_no_internal_error():
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before tz writes, as in `tz plugins --json | head -c0`
    out = subprocess.run([sys.executable, "-m", "tracking_zoo.cli", "plugins", "--json"], stdout=write_end,
                         stderr=subprocess.PIPE, text=True)
    os.close(write_end)
    assert out.returncode == 141
    assert "internal error" not in out.stderr and "Traceback" not in out.stderr
