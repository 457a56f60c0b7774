"""The plugin README's options table names every option of the ``tracker:`` block, and only those."""

import re

from omegaconf import OmegaConf

from tracking_zoo.paths import project_root
from tz_gnn import TrackerConfig


def _leaves(node, prefix=""):
    for key, value in node.items():
        name = f"{prefix}{key}"
        if name == "model":
            yield "model.*"  # the architecture: one row
        elif OmegaConf.is_dict(value):
            yield from _leaves(value, f"{name}.")
        else:
            yield name


def test_the_options_table_lists_every_option_and_no_other():
    text = (project_root() / "plugins/tz_gnn/README.md").read_text()
    table = text.split("## Options (`tracker:`)", 1)[1].split("\n## ", 1)[0]
    named = {n for line in table.splitlines() if line.startswith("| `")
             for n in re.findall(r"`([^`]+)`", line.split(" | ")[0])}
    options = set(_leaves(OmegaConf.structured(TrackerConfig)))
    assert options - named == set(), "options missing from the README's table"
    assert named - options == set(), "the README's table names options that do not exist"
