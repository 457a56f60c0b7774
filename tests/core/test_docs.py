"""The docs keep up with the tree: the README lists every sweep, research/README.md every study, research
config and script, and Markdown links resolve."""

from __future__ import annotations

import re

import pytest

from tracking_zoo.paths import project_root

ROOT = project_root()
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_the_readme_lists_every_sweep():
    readme = (ROOT / "README.md").read_text()
    missing = [p.name for p in sorted((ROOT / "configs" / "sweep").glob("*.yaml")) if p.stem not in readme]
    assert not missing, f"README.md's Configs section does not name: {missing}"


def test_the_research_index_lists_every_study_config_and_script():
    index = (ROOT / "research" / "README.md").read_text()
    research = ROOT / "research"
    files = [*sorted((research / "studies").glob("*.md")), *sorted((research / "configs").glob("*.yaml")),
             *sorted((research / "scripts").glob("*.py"))]
    assert files
    missing = [f"{p.parent.name}/{p.name}" for p in files if f"{p.parent.name}/{p.name}" not in index]
    assert not missing, f"research/README.md does not name: {missing}"


@pytest.mark.parametrize("doc", [ROOT / "README.md", *sorted(ROOT.glob("docs/**/*.md")),
                                 *sorted(ROOT.glob("research/**/*.md")), *sorted(ROOT.glob("plugins/*/README.md"))],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(doc):
    broken = [target for target in LINK.findall(doc.read_text())
              if "://" not in target and not (doc.parent / target).exists()]
    assert not broken, f"{doc.relative_to(ROOT)} links to missing files: {broken}"
