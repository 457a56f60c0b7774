"""Regenerate the tables of the project's Markdown files from the commands that make them (``make tables``).

A table sits between two markers, the first naming its command::

    <!-- table: tz sweep configs/sweep/quickstart.yaml -->
    | ... the table ... |
    <!-- /table -->

The command runs in the repository root (``.venv/bin`` first on ``PATH``). When the last line it
prints is a folder holding ``table.md`` (a sweep folder), that file, less its ``# title`` line, is
spliced in; otherwise the lines of its output that start with ``|``: each run of consecutive ``|``
lines is one table, and the tables are joined by a blank line, in the order printed. A marker
``<!-- table N: COMMAND -->`` takes only the N-th table (from 1) of what COMMAND gives, without
the text between tables (README.md's headline table is the first of the quickstart sweep's). A
command named by several markers runs once. A failing command stops the script and leaves every
file as it was; each file is read again just before its tables are spliced in, so edits made while
the commands ran are kept.

    python scripts/tables.py [--only TEXT] [--list | --check] [FILE ...]

FILE defaults to README.md, plugins/*/README.md, docs/**/*.md and research/**/*.md; ``--only`` runs
just the markers whose command contains TEXT; ``--list`` prints the commands without running them;
``--check`` runs nothing and fails on a marker without its closing line or without a table.
"""

from __future__ import annotations

import argparse
import itertools
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARKER = re.compile(r"^<!-- table(?: (?P<pick>\d+))?: (?P<command>.+?) -->\n(?P<body>.*?)^<!-- /table -->$",
                    re.M | re.S)
OPENING = re.compile(r"^<!-- table(?: \d+)?: .+ -->$", re.M)


class TableError(Exception):
    """A command that failed or gave no table."""


def commands(text: str) -> list[str]:
    """The commands named by the markers of ``text``, in order."""
    return [m.group("command") for m in MARKER.finditer(text)]


def table_of(output: str, cwd: Path = ROOT) -> str:
    """The table a command's stdout stands for: its last line's ``table.md``, or its ``|`` lines
    (each run of consecutive ones a table, the tables joined by a blank line)."""
    lines = output.strip().splitlines()
    if lines:
        folder = Path(lines[-1].strip())
        folder = folder if folder.is_absolute() else cwd / folder
        if (folder / "table.md").is_file():
            body = (folder / "table.md").read_text().strip().splitlines()
            if body and body[0].startswith("# "):
                body = body[1:]
            return "\n".join(body).strip() + "\n"
    groups = tables_in(output)
    if not groups:
        raise TableError("it printed neither a folder with table.md nor a Markdown table")
    return "\n\n".join(groups) + "\n"


def tables_in(text: str) -> list[str]:
    """The Markdown tables of ``text``: each run of consecutive lines starting with ``|``."""
    lines = text.strip().splitlines()
    return ["\n".join(g) for is_row, g in itertools.groupby(lines, key=lambda line: line.startswith("|")) if is_row]


def run(command: str, cwd: Path = ROOT) -> str:
    """Run ``command`` in ``cwd`` and return its table."""
    env = dict(os.environ, PATH=os.pathsep.join([str(ROOT / ".venv" / "bin"), os.environ.get("PATH", "")]))
    out = subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise TableError(f"'{command}' exited with {out.returncode}: {out.stderr.strip()[-2000:]}")
    try:
        return table_of(out.stdout, cwd)
    except TableError as exc:
        raise TableError(f"'{command}': {exc}") from None


def splice(text: str, tables: dict[str, str]) -> str:
    """``text`` with the body of every marker whose command is in ``tables`` replaced by its table."""
    def replace(m: re.Match) -> str:
        command, pick = m.group("command"), m.group("pick")
        if command not in tables:
            return m.group(0)
        if pick is None:
            return f"<!-- table: {command} -->\n{tables[command]}<!-- /table -->"
        found = tables_in(tables[command])
        if not 1 <= int(pick) <= len(found):
            raise TableError(f"'{command}' gave {len(found)} tables, the marker asks for table {pick}")
        return f"<!-- table {pick}: {command} -->\n{found[int(pick) - 1]}\n<!-- /table -->"

    return MARKER.sub(replace, text)


def check(text: str) -> list[str]:
    """What is wrong with the markers of ``text``: an opening line without its ``<!-- /table -->``, or a
    marker with no table between its lines (empty when all is well)."""
    closed = {m.start() for m in MARKER.finditer(text)}
    problems = [f"line {text.count(chr(10), 0, m.start()) + 1}: no '<!-- /table -->' after '{m.group(0)}'"
                for m in OPENING.finditer(text) if m.start() not in closed]
    problems += [f"line {text.count(chr(10), 0, m.start()) + 1}: no table under '<!-- table: {m.group('command')} -->'"
                 for m in MARKER.finditer(text) if not tables_in(m.group("body"))]
    return problems


def default_files(root: Path = ROOT) -> list[Path]:
    """README.md, plugins/*/README.md, docs/**/*.md and research/**/*.md under ``root``."""
    found = [root / "README.md", *sorted(root.glob("plugins/*/README.md")), *sorted(root.glob("docs/**/*.md")),
             *sorted(root.glob("research/**/*.md"))]
    return [p for p in found if p.is_file()]


def main(argv: list[str] | None = None) -> int:
    """Regenerate the tables; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--only", default=None, help="run only the markers whose command contains this text")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--list", action="store_true", help="print the commands, run nothing")
    mode.add_argument("--check", action="store_true", help="check the markers, run nothing")
    args = ap.parse_args(argv)
    files = args.files or default_files()
    texts = {path: path.read_text() for path in files}
    if args.check:
        problems = [f"{path}: {p}" for path, text in texts.items() for p in check(text)]
        print("\n".join(problems) or f"{sum(len(commands(t)) for t in texts.values())} tables in {len(texts)} files",
              file=sys.stderr if problems else sys.stdout)
        return 1 if problems else 0
    wanted = [c for text in texts.values() for c in commands(text) if args.only is None or args.only in c]
    wanted = list(dict.fromkeys(wanted))
    if args.list:
        print("\n".join(wanted))
        return 0
    tables = {}
    for command in wanted:
        print(f"running: {command}", file=sys.stderr, flush=True)
        try:
            tables[command] = run(command)
        except TableError as exc:
            print(f"tables: {exc}", file=sys.stderr)
            return 1
    spliced = {}
    for path in texts:
        text = path.read_text()  # again: the commands may have run for hours
        try:
            spliced[path] = (text, splice(text, tables))
        except TableError as exc:
            print(f"tables: {path}: {exc}", file=sys.stderr)
            return 1
    for path, (text, new) in spliced.items():
        if new != text:
            tmp = path.with_name(f".{path.name}.tmp")
            tmp.write_text(new)
            tmp.replace(path)
            print(f"updated {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
