"""``tz plugin new KIND NAME [--dir PATH]``: scaffolds a third-party plugin package; prints its folder."""

from __future__ import annotations

import argparse

NAME = "plugin"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz plugin`` to the ``tz`` sub-parsers; returns its parser."""
    from ..scaffold import KINDS

    sp = sub.add_parser(NAME, help="scaffold a third-party plugin package; prints its folder",
                        description="Plugin-author tools. 'tz plugin new KIND NAME' writes an installable package "
                                    "(pyproject.toml with the tracking_zoo entry point, the plugin module with a small "
                                    "working plugin, defaults.yaml, README.md, tests/) into --dir (default ./tz-NAME). "
                                    "See docs/writing-plugins.md.")
    actions = sp.add_subparsers(dest="action", required=True, metavar="ACTION")
    new = actions.add_parser("new", help="write a new plugin package", description="Write a new plugin package.")
    new.add_argument("kind", choices=KINDS, help="the plugin kind")
    new.add_argument("name", help="the plugin's registry name: lower case letters, digits and _")
    new.add_argument("--dir", default=None, help="the package folder to create (default ./tz-NAME); must not exist or be empty")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz plugin new``; returns the exit status."""
    from ..progress import status
    from ..scaffold import write

    folder = write(args.kind, args.name, args.dir)
    status(f"wrote the {args.kind} plugin '{args.name}': pip install -e {folder}; then tz plugins")
    print(folder)
    return 0
