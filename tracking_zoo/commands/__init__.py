"""Commands of ``tz`` beyond the core five, one module each.

A command module defines ``NAME: str``, ``add_parser(sub) -> argparse.ArgumentParser`` (adds its
sub-parser to ``sub``, the ``tz`` sub-parsers, and returns it) and ``run(args) -> int`` (the exit
status; bad input raises :class:`tracking_zoo.errors.TrackingZooError`). It prints its main result
(a folder) as the last line of stdout and imports heavy libraries inside ``run`` so ``tz --help``
stays fast. List the module here to add it to ``tz``.
"""

MODULES: tuple[str, ...] = ("detect", "track", "plot", "plugin", "bench", "compare")
