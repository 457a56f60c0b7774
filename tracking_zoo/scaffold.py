"""Scaffolds of third-party plugin packages (``tz plugin new KIND NAME [--dir PATH]``).

A scaffold is a complete, installable package: ``pyproject.toml`` (the entry point in the group
``tracking_zoo``), the plugin module with a small working plugin of its kind, its ``defaults.yaml``,
a README and a test that runs the plugin's own checks and the contract suite
(:mod:`tracking_zoo.testing`). ``plugins/_template/`` is the tracker scaffold as this module writes it.
"""

from __future__ import annotations

import re
from pathlib import Path
from string import Template

from .errors import InputError

KINDS = ("detector", "tracker", "executor", "dataset")
NAME_RULE = re.compile(r"^[a-z][a-z0-9_]*$")

PYPROJECT = """\
[build-system]
requires = ["setuptools>=68", "wheel"]
build-backend = "setuptools.build_meta"

[project]
name = "$dist"
version = "0.1.0"
description = "A $kind plugin for tracking-zoo"
requires-python = ">=3.11"
dependencies = ["tracking-zoo"]

[project.optional-dependencies]
test = ["pytest>=8"]

# tracking-zoo finds the plugin through this entry point (group tracking_zoo).
[project.entry-points.tracking_zoo]
$name = "$module"

[tool.setuptools]
packages = ["$module"]

[tool.setuptools.package-data]
$module = ["defaults.yaml"]
"""

README = """\
# $dist

A $kind plugin for tracking-zoo, registered as `$name`.

```
pip install -e .                                      # into the environment that has tracking-zoo
tz plugins                                            # lists $kind '$name'
pytest tests                                          # this package's tests (including the contract suite)
TRACKING_ZOO_PLUGINS=$name pytest --pyargs tracking_zoo.testing   # the contract suite alone
$use
```

Options (`$module/defaults.yaml`, validated against `$Class.Config`):

$options

How plugins work, and the rules the contract suite checks: tracking-zoo's `docs/writing-plugins.md`.
"""

HEADER = '''\
"""$dist: $summary

Registered under the entry-point group ``tracking_zoo`` as ``$name`` (see pyproject.toml); its
defaults are ``defaults.yaml`` beside this module.
"""

from __future__ import annotations

'''

HOOK = '''

@tz.hookimpl
def register_${kind}s(register):
    """Register this package's $kind."""
    register($Class)
'''

BODIES = {
    "tracker": (
        "a tracker that follows each target to the nearest detection.",
        '''\
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import tracking_zoo as tz


class $Class(tz.Tracker):
    """Follows each target to the detection nearest its last output.

    Inputs: each frame's detections. State kept: the last output of each target.
    Failure modes: loses a target that moves more than ``max_jump_m`` between frames; jumps to a
    neighbouring grasp closer than that. Cost per frame: O(K x M) distances.
    """

    name: ClassVar[str] = "$name"
    summary_keys: ClassVar[tuple[str, ...]] = ("max_jump_m",)

    @dataclass
    class Config:
        max_jump_m: float = 0.02  # m: a target is lost in a frame with no detection this close

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        """Start from ``targets``; called for each sequence, and once more as the runner's warm-up."""
        self.last = targets

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        """One grasp per target with a detection within ``max_jump_m``; the others are left out."""
        dets = detections.grasps
        if len(dets) == 0 or len(self.last) == 0:
            return tz.GraspGroup.empty()
        dist = np.linalg.norm(self.last.translations[:, None] - dets.translations[None], axis=-1)  # (K, M)
        best = dist.argmin(axis=1)
        found = dist[np.arange(len(best)), best] <= self.cfg.max_jump_m
        kept = self.last.array.copy()
        kept[found] = dets.array[best[found]]
        self.last = tz.GraspGroup(kept, self.last.track_ids)
        return self.last[found]
''',
        "  max_jump_m: 0.02\n",
        "- `max_jump_m` (m): a target is lost in a frame where no detection lies this close to its last output.",
        "tz run configs/experiment/quickstart.yaml tracker.name=$name      # in a tracking-zoo checkout",
    ),
    "detector": (
        "a detector proposing top-down grasps at the points nearest the camera.",
        '''\
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import tracking_zoo as tz


class $Class(tz.Detector):
    """Top-down grasps (approach along the camera's z axis) at the points nearest the camera.

    Inputs: the cloud. Failure modes: ignores the surface's shape, so many grasps collide or miss.
    Cost per frame: one partial sort of the N points.
    """

    name: ClassVar[str] = "$name"

    @dataclass
    class Config:
        num_grasps: int = 64  # M: at most this many grasps
        width_m: float = 0.08  # m: opening width of every grasp

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """At most ``num_grasps`` grasps, best (nearest the camera) first."""
        pts = np.asarray(frame.points, np.float64)
        m = min(self.cfg.num_grasps, len(pts))
        order = np.argsort(pts[:, 2], kind="stable")[:m]
        approach, closing = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
        R = np.column_stack([approach, closing, np.cross(approach, closing)])
        scores = 1.0 - np.arange(m) / max(m, 1)
        grasps = tz.GraspGroup.from_parts(np.repeat(R[None], m, axis=0), pts[order], scores=scores, widths=self.cfg.width_m)
        return tz.Detections(grasps)
''',
        "  num_grasps: 64\n  width_m: 0.08\n",
        "- `num_grasps` (M): at most this many grasps per frame.\n- `width_m` (m): opening width of every grasp.",
        "tz run configs/experiment/quickstart.yaml detector.name=$name     # in a tracking-zoo checkout",
    ),
    "dataset": (
        "a dataset of sequences of a box sliding across a table, made on the fly.",
        '''\
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import tracking_zoo as tz
from tracking_zoo.errors import ConfigError
from tracking_zoo.paths import data_root
from tracking_zoo.testing.scene import BoxSequence, box_sequence


class $Class(tz.Dataset):
    """Sequences of a box sliding along the camera's x axis, three reference grasps on it.

    Splits: ``toy``. Made on the fly (nothing is written); replace :meth:`sequences` with a reader
    of your data. Cost: a few ms per frame.
    """

    name: ClassVar[str] = "$name"

    @dataclass
    class Config:
        sequences: int = 2  # per split
        frames: int = 5  # per sequence
        step_m: float = 0.004  # m the box moves per frame

    def splits(self) -> list[str]:
        """The split names."""
        return ["toy"]

    def prepare(self, split: str, progress: bool = True) -> Path:
        """The split's folder (nothing to generate here)."""
        if split not in self.splits():
            raise ConfigError(f"dataset '{self.name}' has no split '{split}'; it has: {', '.join(self.splits())}")
        return data_root() / self.name / split

    def sequences(self, split: str) -> list[BoxSequence]:
        """The split's sequences, in a fixed order."""
        self.prepare(split)
        return [box_sequence(f"{split}_{i}", split, self.cfg.frames, self.cfg.step_m, seed=i)
                for i in range(self.cfg.sequences)]
''',
        "  sequences: 2\n  frames: 5\n  step_m: 0.004\n",
        "- `sequences`: per split.\n- `frames`: per sequence.\n- `step_m` (m): how far the box moves per frame.",
        "tz run configs/experiment/quickstart.yaml dataset.name=$name 'splits=[toy]'     # in a tracking-zoo checkout",
    ),
    "executor": (
        "an executor running toy episodes on a sliding box (no simulator).",
        '''\
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

import tracking_zoo as tz
from tracking_zoo.conventions import SAME_GRASP_DIST
from tracking_zoo.testing.scene import box_sequence


class $Class(tz.Executor):
    """Toy episodes without a simulator: a box slides; the detector and tracker follow one grasp.

    An episode succeeds when the tracked grasp ends within 3 cm of where the target moved.
    Replace :meth:`run` with your robot or simulator loop. Cost: detect + track per frame.
    """

    name: ClassVar[str] = "$name"

    @dataclass
    class Config:
        episodes: int = 2
        frames: int = 5  # perception ticks per episode
        step_m: float = 0.004  # m the box moves per tick

    def run(self, detector: tz.Detector, tracker: tz.Tracker, run_dir: Path, seed: int) -> list[dict]:
        """One record per episode (the episodes.csv rows)."""
        rows = []
        for e in range(self.cfg.episodes):
            t0 = time.perf_counter()
            seq = box_sequence(f"episode_{e}", "toy", self.cfg.frames, self.cfg.step_m, seed=seed + e)
            frames = list(seq.frames())
            target = seq.references[np.array([1])]
            tracker.reset(frames[0], detector.detect(frames[0]), target)
            out = target
            for frame in frames[1:]:
                out = tracker.update(frame, detector.detect(frame))
            truth = seq.truth().frames[-1].targets.translations[1]
            miss = float(np.linalg.norm(out.translations[0] - truth)) if len(out) else float("inf")
            ok = miss <= SAME_GRASP_DIST
            rows.append({"episode": e, "scene": "box", "object": "box", "success": ok,
                         "reason": "on_target" if ok else ("lost" if not len(out) else "off_target"),
                         "object_switches": 0, "wall_s": time.perf_counter() - t0})
        return rows
''',
        "  episodes: 2\n  frames: 5\n  step_m: 0.004\n",
        "- `episodes`: how many episodes.\n- `frames`: perception ticks per episode.\n- `step_m` (m): how far the box moves per tick.",
        "tz run configs/experiment/executor.yaml executor.name=$name     # in a tracking-zoo checkout",
    ),
}

TEST = '''\
"""$dist: the plugin's own check and the tracking-zoo contract suite on it."""

import os
import subprocess
import sys

$test_body

def test_contract_suite_passes():
    env = dict(os.environ, TRACKING_ZOO_PLUGINS="$name")
    out = subprocess.run([sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider", "--pyargs", "tracking_zoo.testing"],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "[$kind:$name] PASSED" in out.stdout  # the suite found this plugin
'''

TEST_BODIES = {
    "tracker": '''\
import numpy as np

from tracking_zoo.interfaces import Detections
from tracking_zoo.testing.scene import box_frame, box_grasps

from $module import $Class


def test_follows_a_moving_target_and_loses_a_far_one():
    tracker = $Class()
    tracker.reset(box_frame(), Detections(box_grasps()), box_grasps())
    moved = box_grasps(np.array([0.01, 0.0, 0.0]))
    out = tracker.update(box_frame(index=1), Detections(moved))
    np.testing.assert_allclose(out.translations, moved.translations)
    far = box_grasps(np.array([0.2, 0.0, 0.0]))
    assert len(tracker.update(box_frame(index=2), Detections(far))) == 0
''',
    "detector": '''\
import numpy as np

from tracking_zoo.testing.scene import box_frame

from $module import $Class


def test_grasps_start_at_the_nearest_points():
    frame = box_frame()
    out = $Class($Class.Config(num_grasps=10)).detect(frame)
    assert len(out.grasps) == 10
    assert np.isclose(out.grasps.translations[0, 2], frame.points[:, 2].min())
''',
    "dataset": '''\
from $module import $Class


def test_sequences_have_frames_and_truth():
    seqs = $Class($Class.Config(sequences=1, frames=3)).sequences("toy")
    assert len(seqs) == 1 and len(list(seqs[0].frames())) == 3
    assert len(seqs[0].truth().frames) == 3 and len(seqs[0].references) == 3
''',
    "executor": '''\
from tracking_zoo import registry

from $module import $Class


def test_episodes_with_builtin_plugins(tmp_path):
    detector = registry.get("detector", "antipodal")()
    tracker = registry.get("tracker", "nearest")()
    rows = $Class($Class.Config(episodes=1)).run(detector, tracker, tmp_path, seed=0)
    assert len(rows) == 1 and {"episode", "scene", "object", "success", "reason", "object_switches", "wall_s"} <= set(rows[0])
''',
}


def class_name(kind: str, name: str) -> str:
    """``my_thing`` of kind ``tracker`` -> ``MyThingTracker`` (``my_tracker`` -> ``MyTracker``)."""
    base = "".join(part.capitalize() for part in name.split("_"))
    return base if base.endswith(kind.capitalize()) else base + kind.capitalize()


def render(kind: str, name: str) -> dict[str, str]:
    """The scaffold's files: {relative path: text}. InputError on an unknown kind or a bad name."""
    if kind not in KINDS:
        raise InputError(f"unknown plugin kind '{kind}'; kinds are: {', '.join(KINDS)}")
    if not NAME_RULE.match(name):
        raise InputError(f"plugin name '{name}' must be lower case letters, digits and _, starting with a letter")
    module = f"tz_{name}"
    summary, body, defaults, options, use = BODIES[kind]
    values = {"kind": kind, "name": name, "module": module, "dist": f"tz-{name.replace('_', '-')}",
              "Class": class_name(kind, name), "summary": summary}
    sub = lambda text: Template(text).substitute(values)  # noqa: E731
    values["use"] = sub(use)
    values["options"] = options
    values["test_body"] = sub(TEST_BODIES[kind])
    return {
        "pyproject.toml": sub(PYPROJECT),
        "README.md": sub(README),
        f"{module}/__init__.py": sub(HEADER) + sub(body) + sub(HOOK),
        f"{module}/defaults.yaml": f"# Defaults of the {kind} '{name}' (every key is a field of its Config).\n{kind}:\n  name: {name}\n{defaults}",
        f"tests/test_{name}.py": sub(TEST),
    }


def write(kind: str, name: str, folder: str | Path | None = None) -> Path:
    """Write the scaffold into ``folder`` (default ``./tz-<name>``), which must not exist or be empty."""
    files = render(kind, name)
    out = Path(folder) if folder is not None else Path.cwd() / f"tz-{name.replace('_', '-')}"
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError(f"{out} already exists and is not an empty folder; choose another --dir")
    for rel, text in files.items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return out.resolve()
