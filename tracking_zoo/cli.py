"""The ``tz`` command: plugins, run, sweep, data generate, train, and the commands in
:mod:`tracking_zoo.commands` (one module each).

Each command prints its main result (a folder or a file) as the last line of
stdout. Bad input exits with status 2 and a one-paragraph message on stderr;
``--debug`` adds the traceback. Warnings are printed as one line each, naming the command.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path

from . import __version__, progress
from .errors import ConfigError, DataWarning, TrackingZooError

EXIT_USAGE = 2
EXIT_INTERNAL = 1
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a reader that closed early


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks on errors")
    parser.add_argument("--quiet", "-q", action="store_true", default=argparse.SUPPRESS, help="no progress bars")


def subparsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """The sub-parsers of ``parser`` (its commands, or a command's actions), one level down."""
    return [p for a in parser._actions if isinstance(a, argparse._SubParsersAction) for p in dict.fromkeys(a.choices.values())]


def _common_everywhere(parser: argparse.ArgumentParser) -> None:
    """The global options on ``parser`` and on every parser below it, so that every command (and
    every action of a command, ``tz plugin new``) takes them before and after its arguments."""
    if "--quiet" not in parser._option_string_actions:
        _common(parser)
    for sub in subparsers(parser):
        _common_everywhere(sub)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``tz``."""
    p = argparse.ArgumentParser(prog="tz", description="tracking-zoo: compare target-referenced grasp trackers.")
    p.add_argument("--version", action="version", version=f"tracking-zoo {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    sp = sub.add_parser("plugins", help="list every plugin by kind, and those that failed to load")
    sp.add_argument("--json", action="store_true", help="print the listing as JSON")

    sp = sub.add_parser("run", help="run one experiment; prints the run folder")
    sp.add_argument("config", help="experiment file, e.g. configs/experiment/quickstart.yaml")
    sp.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides, applied last")

    sp = sub.add_parser("sweep", help="run every variant of a sweep, then one table; prints the sweep folder")
    sp.add_argument("sweep", help="sweep file, e.g. configs/sweep/quickstart.yaml")
    sp.add_argument("overrides", nargs="*", metavar="key=value", help="overrides applied to every variant, and sweep.backend / sweep.address / sweep.seeds / sweep.fail_fast / sweep.num_cpus (docs/sweeps.md)")
    sp.add_argument("--resume", metavar="FOLDER", type=Path, help="finish an interrupted sweep in FOLDER")

    sp = sub.add_parser("data", help="benchmark data")
    dsub = sp.add_subparsers(dest="data_command", metavar="ACTION")
    dsub.required = True
    gp = dsub.add_parser("generate", help="generate (or find cached) the config's splits; prints the data folder")
    gp.add_argument("config", help="experiment or dataset file with a 'dataset' block and 'splits'")
    gp.add_argument("overrides", nargs="*", metavar="key=value")

    sp = sub.add_parser("train", help="train a detector or tracker; prints the checkpoint path")
    sp.add_argument("kind", choices=["detector", "tracker"])
    sp.add_argument("config", help="training file, e.g. configs/train/gnn.yaml")
    sp.add_argument("overrides", nargs="*", metavar="key=value")

    for module in _command_modules().values():
        module.add_parser(sub)
    _common_everywhere(p)
    return p


def _command_modules() -> dict:
    """``{command name: module}`` for the commands that live in :mod:`tracking_zoo.commands`.

    Each such module has ``NAME`` (the command), ``add_parser(sub) -> ArgumentParser`` and
    ``run(args) -> int``; it imports its heavy dependencies inside ``run``.
    """
    import importlib

    from .commands import MODULES

    mods = [importlib.import_module(f".commands.{m}", __package__) for m in MODULES]
    return {m.NAME: m for m in mods}


def cmd_plugins(args: argparse.Namespace) -> int:
    from . import registry

    if args.json:
        print(json.dumps(registry.describe(), indent=2))
        return 0
    doc = registry.describe(descriptions=True)
    width = max([len(item["name"]) for kind in registry.KINDS for item in doc[kind]] + [14])
    for kind in registry.KINDS:
        print(f"{kind}s:")
        for item in doc[kind]:
            print(f"  {item['name']:<{width}} {item['distribution']} {item['version']}  {item['description']}".rstrip())
        if not doc[kind]:
            print("  (none)")
    if doc["failed"]:
        print("failed:")
        for f in doc["failed"]:
            print(f"  {f['entry_point']} ({f['distribution']}): {f['error']}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .config import compose
    from .experiment import execute
    from .runs import RunDir

    cfg = compose(args.config, args.overrides)
    run_dir = RunDir.create(str(cfg.experiment))
    progress.status(f"run folder: {run_dir.path}")
    execute(cfg, run_dir)
    print(run_dir.path)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .eval.sweep import failures, run_sweep

    if args.resume is not None and not args.resume.is_dir():
        raise ConfigError(f"--resume: no such sweep folder: {args.resume}")
    folder = run_sweep(Path(args.sweep), list(args.overrides), args.resume)
    failed = failures(folder)
    for variant, reason in failed.items():
        print(f"tz sweep: {variant}: {reason}", file=sys.stderr)
    print(folder)
    return EXIT_INTERNAL if failed else 0


def cmd_data(args: argparse.Namespace) -> int:
    from .config import build, compose

    cfg = compose(args.config, args.overrides)
    if "dataset" not in cfg:
        raise ConfigError(f"{args.config}: no 'dataset' block to generate")
    dataset = build("dataset", cfg.dataset)
    splits = list(cfg.splits) or dataset.splits()
    unknown = [s for s in splits if s not in dataset.splits()]
    if unknown:
        raise ConfigError(f"unknown split(s) {', '.join(unknown)} for dataset '{cfg.dataset.name}'; available: {', '.join(dataset.splits())}")
    folders = [Path(dataset.prepare(s, progress=not progress.is_quiet())) for s in splits]
    for split, folder in zip(splits, folders):
        progress.status(f"{split}: {folder}")
    print(folders[0] if len(folders) == 1 else Path(os.path.commonpath([str(f) for f in folders])))
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from . import registry
    from .config import compose, validate_train_block

    cfg = compose(args.config, args.overrides)
    if args.kind not in cfg:
        raise ConfigError(f"{args.config}: no '{args.kind}' block naming what to train")
    cls = registry.get(args.kind, str(cfg[args.kind].name))
    if cls.TrainConfig is None:
        raise ConfigError(f"{args.kind} '{cls.name}' cannot be trained (it declares no TrainConfig)")
    validate_train_block(cfg, cls.TrainConfig)  # a bad train key fails here, before anything heavy
    print(cls.train(cfg))
    return 0


COMMANDS = {"plugins": cmd_plugins, "run": cmd_run, "sweep": cmd_sweep, "data": cmd_data, "train": cmd_train}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tz``; returns the exit status."""
    args = build_parser().parse_args(argv)
    debug = getattr(args, "debug", False)
    progress.set_quiet(getattr(args, "quiet", False))
    shown = warnings.showwarning
    if not debug:  # one line per warning, naming the command, not the library's source line
        warnings.showwarning = lambda message, category, *_, **__: print(
            f"tz {args.command}: warning: {message}" if issubclass(category, DataWarning)
            else f"tz {args.command}: warning ({category.__name__}): {message}", file=sys.stderr)
    try:
        handler = COMMANDS.get(args.command) or _command_modules()[args.command].run
        return handler(args)
    except TrackingZooError as exc:
        if debug:
            traceback.print_exc()
        print(f"tz {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"tz {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`tz plugins --json | head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the exit-time flush cannot fail again
        return EXIT_BROKEN_PIPE
    except Exception as exc:  # a bug, not bad input
        if debug:
            traceback.print_exc()
        print(f"tz {args.command}: internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    raise SystemExit(main())
