"""Rerun recordings of tracking runs (rerun-sdk 0.41) and the side-by-side
comparison of several runs.

Entity layout of one run's ``recording.rrd`` (timeline ``frame``):
``/<split>/<sequence>`` (view coordinates: the camera frame, x right, y down, z forward),
``/<split>/<sequence>/camera`` (the pinhole camera the clouds were seen through),
``/<split>/<sequence>/cloud`` (subsampled points with colours),
``/<split>/<sequence>/reference`` (frame-0 references),
``/<split>/<sequence>/truth`` (ground truth of present targets),
``/<split>/<sequence>/tracked`` (the tracker's outputs, labelled by track id),
``/metrics/<split>/<sequence>/<name>`` (per-frame scalars), ``/legend`` (what the colours mean).
Grasps are drawn as gripper outlines (line strips) in the fixed colours of
:data:`COLORS`, named by the annotation context at ``/`` and the legend, each
labelled ``<kind> <track id>`` on hover.

Every recording carries a blueprint (:func:`layout`): a grid of 3D views, one
per run, each opening through that run's camera; the legend; and one plot per
metric (:data:`PLOTS`) with every run's series overlaid. A comparison
(:func:`compare`) puts each run under its own entity root ``/<run>``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path
from ..conventions import FINGER_LENGTH
from ..grasps import GraspGroup

COLORS = {"reference": (160, 160, 160), "truth": (40, 200, 60), "tracked": (255, 140, 0)}
#: class id and label of each kind of grasp (the annotation context at the recording's root)
CLASSES = {"truth": (1, "truth"), "reference": (2, "reference"), "tracked": (3, "output")}
#: plot title -> the per-frame scalars it overlays
PLOTS = {
    "translation error (cm)": ("trans_err_cm",),
    "rotation error (deg)": ("rot_err_deg",),
    "coverage": ("coverage",),
    "ms per frame": ("detector_ms", "tracker_ms"),
    "FN, FP, IDSW per frame": ("fn", "fp", "idsw"),
}
#: series colours of the runs in a comparison, in order
RUN_COLORS = [(31, 119, 180), (214, 39, 40), (148, 103, 189), (23, 190, 207), (140, 86, 75), (227, 119, 194),
              (127, 127, 127), (188, 189, 34)]
LEGEND = ("**Grasps**: green = truth (present targets), grey = reference (frame 0), orange = tracker output; "
          "hover a grasp for its kind and track id.\n\nPlots: one per metric, one series per run and scalar.")


def gripper_strips(grasps: GraspGroup) -> list[np.ndarray]:
    """Two line strips per grasp (the U of fingers and base; the approach stem), in the grasps' frame."""
    strips = []
    for T, w, d in zip(grasps.poses, grasps.widths, grasps.depths):
        R, t = T[:3, :3], T[:3, 3]
        base = d - FINGER_LENGTH
        u = np.array([[d, -w / 2, 0], [base, -w / 2, 0], [base, w / 2, 0], [d, w / 2, 0]])
        stem = np.array([[base, 0, 0], [base - 0.04, 0, 0]])
        strips.append((u @ R.T + t).astype(np.float32))
        strips.append((stem @ R.T + t).astype(np.float32))
    return strips


class Recorder:
    """Writes one run's ``recording.rrd``; call :meth:`close` at the end."""

    def __init__(self, path: Path, application_id: str = "tracking_zoo", max_points: int = 2000, seed: int = 0) -> None:
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.max_points = max_points
        self.rng = np.random.default_rng(seed)
        self.rec = rr.RecordingStream(application_id, recording_id=f"{application_id}-{self.path.parent.name}")
        self._tmp = self.path.with_name(f".{self.path.name}.tmp")
        self.rec.save(str(self._tmp))
        self.origins: list[str] = []
        self.metric_paths: list[str] = []
        log_static(self.rec)

    def _grasps(self, entity: str, grasps: GraspGroup, kind: str) -> None:
        rr = self._rr
        strips = gripper_strips(grasps)
        cid, label = CLASSES[kind]
        labels = [f"{label} {int(i)}" for i in grasps.track_ids for _ in range(2)]
        # labels on hover only: drawn, one per strip, they hide the cloud
        self.rec.log(entity, rr.LineStrips3D(strips, colors=[COLORS[kind]] * len(strips), labels=labels or None,
                                             class_ids=[cid] * len(strips), show_labels=False))

    def _cloud(self, entity: str, points: np.ndarray, colors: np.ndarray) -> None:
        """Log a cloud (N, 3) with colours (N, 3), a random ``max_points`` of it when larger."""
        n = len(points)
        idx = self.rng.choice(n, self.max_points, replace=False) if n > self.max_points else np.arange(n)
        self.rec.log(entity, self._rr.Points3D(points[idx], colors=colors[idx], radii=0.002))

    def frame(self, split: str, sequence: str, j: int, points: np.ndarray, colors: np.ndarray,
              references: GraspGroup | None, truth: GraspGroup, tracked: GraspGroup, scalars: dict[str, float],
              intrinsics: np.ndarray | None = None, image_size: tuple[int, int] | None = None) -> None:
        """Log frame ``j`` of a sequence: the cloud, grasps and per-frame metrics; the camera
        (``intrinsics`` (3, 3), ``image_size`` (width, height)) once per sequence when given."""
        rr = self._rr
        origin = f"/{split}/{sequence}"
        if origin not in self.origins:
            self.origins.append(origin)
            self.rec.log(origin, rr.ViewCoordinates.RDF, static=True)
            if intrinsics is not None:
                w, h = image_size or (int(2 * intrinsics[0, 2]), int(2 * intrinsics[1, 2]))
                self.rec.log(f"{origin}/camera", rr.Pinhole(image_from_camera=np.asarray(intrinsics, np.float32),
                                                            resolution=[w, h], image_plane_distance=0.1), static=True)
        self.rec.set_time("frame", sequence=j)
        self._cloud(f"{origin}/cloud", points, colors)
        if references is not None:
            self._grasps(f"{origin}/reference", references, "reference")
        self._grasps(f"{origin}/truth", truth, "truth")
        self._grasps(f"{origin}/tracked", tracked, "tracked")
        for name, value in scalars.items():
            if value is not None and np.isfinite(value):
                path = f"/metrics/{split}/{sequence}/{name}"
                if path not in self.metric_paths:
                    self.metric_paths.append(path)
                    self.rec.log(path, rr.SeriesLines(names=f"{split}/{sequence} {name}"), static=True)
                self.rec.log(path, rr.Scalars(float(value)))

    def close(self) -> Path:
        """Flush, finish the file (with its blueprint) and move it into place; returns its path."""
        import os

        if self.origins:
            self.rec.send_blueprint(layout({"": self.origins[0]}, {"": self.metric_paths}), make_active=False)
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self._tmp, self.path)
        return self.path


def entity_paths(path: Path) -> list[str]:
    """The entity paths of the first recording in an ``.rrd`` file (for tests and checks)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    recs = reader.recordings()
    if not recs:
        return []
    return sorted({c.entity_path for c in reader.stream(store=recs[0])})


def blueprint_views(path: Path) -> list[dict]:
    """The views of an ``.rrd`` file's first blueprint (for tests and checks): one dict per view
    with ``kind`` (``3D``, ``TimeSeries``, ``TextDocument``), ``name``, ``origin``, ``contents``
    (its query) and ``eye`` (``{"position", "look_target", "eye_up"}`` for a 3D view that sets them)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    stores = reader.blueprints()
    views: dict[str, dict] = {}

    def cell(batch: Any, name: str) -> Any:
        col = batch.column(name).to_pylist()[-1] if name in batch.schema.names else None
        while isinstance(col, list) and len(col) == 1:
            col = col[0]
        return col

    for chunk in reader.stream(store=stores[0]) if stores else []:
        parts = chunk.entity_path.strip("/").split("/")
        if parts[0] != "view" or len(parts) < 2:
            continue
        batch = chunk.to_record_batch()
        view = views.setdefault(parts[1], {"kind": None, "name": None, "origin": None, "contents": None, "eye": None})
        if len(parts) == 2:
            view.update(kind=cell(batch, "ViewBlueprint:class_identifier"), name=cell(batch, "ViewBlueprint:display_name"),
                        origin=cell(batch, "ViewBlueprint:space_origin"))
        elif parts[2] == "ViewContents":
            query = batch.column("ViewContents:query").to_pylist()[-1]
            view["contents"] = query
        elif parts[2] == "EyeControls3D":
            view["eye"] = {k: cell(batch, f"EyeControls3D:{k}") for k in ("position", "look_target", "eye_up")}
    return list(views.values())


def prefixed_chunks(recordings: dict[str, Path]) -> Iterator[tuple[str, str, Any]]:
    """Chunks of the first recording in each ``.rrd``, re-prefixed under ``/<name>``.

    Yields (name, original entity path, re-prefixed chunk); recording
    properties (``/__...``) and missing files are skipped.
    """
    from rerun.chunk import RrdReader

    for name, path in recordings.items():
        if not Path(path).is_file():
            continue
        reader = RrdReader(str(path))
        stores = reader.recordings()
        if not stores:
            continue
        for chunk in reader.stream(store=stores[0]):
            if not chunk.entity_path.startswith("/__"):
                yield name, chunk.entity_path, chunk.with_entity_path(f"/{name}{chunk.entity_path}")


def write_chunks(chunks: Iterable[Any], out: Path, application_id: str, recording_id: str, blueprint: Any = None,
                 extra: Callable[[Any], None] | None = None) -> Path:
    """Write chunks as one recording to ``out`` (temp + rename), with an optional default blueprint;
    ``extra(rec)`` may log more into the recording stream before it is closed."""
    import rerun as rr

    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    with atomic_path(out, suffix=".rrd") as tmp:
        rec.save(str(tmp), default_blueprint=blueprint)
        for chunk in chunks:
            rec.send_chunks(chunk)
        if extra is not None:
            extra(rec)
        rec.flush()
        rec.disconnect()
    return out


def log_static(rec: Any, root: str = "") -> None:
    """The annotation context naming the grasp colours, and the legend text, under ``root``."""
    import rerun as rr

    rec.log(f"{root}/", rr.AnnotationContext([(cid, label, COLORS[kind]) for kind, (cid, label) in CLASSES.items()]),
            static=True)
    rec.log(f"{root}/legend", rr.TextDocument(LEGEND, media_type=rr.MediaType.MARKDOWN), static=True)


def layout(origins: dict[str, str], metric_paths: dict[str, list[str]]) -> Any:
    """The blueprint of a recording of runs.

    Takes ``{run label: entity path of the sequence its 3D view shows}`` and
    ``{run label: its metric entity paths}``. Returns a blueprint: a grid of 3D views
    (one per run, opening at the camera's centre looking along its z axis, y down),
    the legend, and one time-series view per entry of :data:`PLOTS` overlaying every
    run's series of those scalars; all on the ``frame`` timeline.
    """
    import rerun.blueprint as rrb

    eye = rrb.EyeControls3D(position=[0.0, 0.0, 0.0], look_target=[0.0, 0.0, 1.0], eye_up=[0.0, -1.0, 0.0],
                            kind=rrb.Eye3DKind.FirstPerson)
    views = [rrb.Spatial3DView(origin=origin, name=label or origin, eye_controls=eye)
             for label, origin in origins.items()]
    first = next(iter(origins), "")
    legend_root = f"/{first}" if first else ""
    legend = rrb.TextDocumentView(origin=f"{legend_root}/legend", name="legend")
    plots = []
    for title, names in PLOTS.items():
        contents = [p for paths in metric_paths.values() for p in paths if p.rsplit("/", 1)[-1] in names]
        if contents:
            plots.append(rrb.TimeSeriesView(origin="/", contents=contents, name=title))
    grid = rrb.Grid(*views, grid_columns=min(3, max(1, len(views)))) if views else rrb.Spatial3DView(origin="/")
    bottom = rrb.Grid(*plots, legend, grid_columns=3)
    return rrb.Blueprint(rrb.Vertical(grid, bottom, row_shares=[3, 2]), rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"), rrb.TimePanel(state="expanded", timeline="frame"))


def merge_runs(recordings: list[Path], out: Path, application_id: str = "tracking_zoo") -> Path:
    """Concatenate recordings of one run's parts (disjoint splits) into one recording with its layout."""
    from rerun.chunk import RrdReader

    chunks, origin, metrics = [], None, []
    for path in recordings:
        reader = RrdReader(str(path))
        stores = reader.recordings()
        for chunk in reader.stream(store=stores[0]) if stores else []:
            ep = chunk.entity_path
            if ep.startswith("/__"):
                continue
            chunks.append(chunk)
            origin = origin or (ep[: -len("/cloud")] if ep.endswith("/cloud") else None)
            if ep.startswith("/metrics/") and ep not in metrics:
                metrics.append(ep)
    blueprint = layout({"": origin}, {"": metrics}) if origin else None
    return write_chunks(chunks, out, application_id, f"{application_id}-{out.parent.name}", blueprint)


def compare(recordings: dict[str, Path], out: Path, application_id: str = "tracking_zoo_compare") -> Path:
    """Merge runs' recordings into one, each under its entity root ``/<name>``, with the
    :func:`layout` blueprint (the first recorded sequence of every run side by side, one plot
    per metric with each run's series in its own colour, labelled by run).

    ``recordings``: {run name (an entity path part): recording.rrd}; missing files are skipped.
    """
    import rerun as rr

    origins: dict[str, str] = {}
    metrics: dict[str, list[str]] = {}
    items = list(prefixed_chunks(recordings))
    for name, ep, _ in items:
        if name not in origins and ep.endswith("/cloud"):
            origins[name] = f"/{name}{ep[: -len('/cloud')]}"
    for name, ep, _ in items:
        shown = origins.get(name, "")[len(name) + 1:]
        if ep.startswith("/metrics/") and ep.rsplit("/", 1)[0] == f"/metrics{shown}" and f"/{name}{ep}" not in metrics.get(name, []):
            metrics.setdefault(name, []).append(f"/{name}{ep}")
    for name in recordings:
        origins.setdefault(name, f"/{name}")

    def series(rec: Any) -> None:  # each run's series in its own colour, named by run
        for i, (name, paths) in enumerate(metrics.items()):
            color = RUN_COLORS[i % len(RUN_COLORS)]
            for p in paths:
                scalar = p.rsplit("/", 1)[-1]
                shade = 1.0 if PLOTS_ORDER.get(scalar, 0) == 0 else 0.6
                rec.log(p, rr.SeriesLines(names=f"{name} {scalar}", colors=[tuple(int(c * shade) for c in color)]),
                        static=True)

    return write_chunks((c for _, _, c in items), out, application_id, f"{application_id}-{out.parent.name}",
                        layout(origins, metrics), series)


#: position of a scalar within its plot (the second and later series of a plot are drawn darker)
PLOTS_ORDER = {n: i for names in PLOTS.values() for i, n in enumerate(names)}
