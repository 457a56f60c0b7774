"""The docs keep up with the tree: the README lists every sweep and study, and Markdown links resolve."""

from __future__ import annotations

import re

import pytest

from tracking_zoo.paths import project_root

ROOT = project_root()
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_the_readme_lists_every_sweep_and_study():
    readme = (ROOT / "README.md").read_text()
    files = sorted((ROOT / "configs" / "sweep").glob("*.yaml")) + sorted((ROOT / "configs" / "studies").glob("*.yaml"))
    missing = [f"{p.parent.name}/{p.name}" for p in files if p.stem not in readme]
    assert not missing, f"README.md's Configs section does not name: {missing}"


@pytest.mark.parametrize("doc", [ROOT / "README.md", *sorted(ROOT.glob("docs/**/*.md")), *sorted(ROOT.glob("plugins/*/README.md"))],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc):
    broken = [target for target in LINK.findall(doc.read_text())
              if "://" not in target and not (doc.parent / target).exists()]
    assert not broken, f"{doc.relative_to(ROOT)} links to missing files: {broken}"
