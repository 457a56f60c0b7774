"""A real third-party package, pip-installed into the venv, found through its entry point."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "data" / "tz-toyplugin"


@pytest.fixture(scope="module")
def installed_toy():
    pip = [sys.executable, "-m", "pip", "-q"]
    subprocess.run([*pip, "install", "--no-deps", "--no-build-isolation", str(PACKAGE)], check=True, capture_output=True)
    yield
    subprocess.run([*pip, "uninstall", "-y", "tz-toyplugin"], check=True, capture_output=True)


def tz(*args, env_extra=None):
    import os

    env = dict(os.environ)
    env.pop("TRACKING_ZOO_PLUGINS", None)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "tracking_zoo.cli", *args], capture_output=True, text=True, env=env)


@pytest.mark.slow
def test_entry_point_plugin_is_listed(installed_toy):
    out = tz("plugins", "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert {"name": "toy_still", "distribution": "tz-toyplugin", "version": "0.3.1"} in doc["tracker"]


@pytest.mark.slow
def test_selection_env_can_exclude_it(installed_toy):
    doc = json.loads(tz("plugins", "--json", env_extra={"TRACKING_ZOO_PLUGINS": "nearest"}).stdout)
    assert all(p["name"] != "toy_still" for p in doc["tracker"])
    doc = json.loads(tz("plugins", "--json", env_extra={"TRACKING_ZOO_PLUGINS": ""}).stdout)
    assert all(doc[k] == [] for k in ("detector", "tracker", "executor", "dataset"))
