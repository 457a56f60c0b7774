"""sweep.backend=ray on a local 2-CPU cluster: the same table as the local backend, a cluster
bound to 127.0.0.1, kill -9 of the sweep process at random points resumed exactly, and an
executor sweep on the real simulator, one variant per worker, episode for episode as run locally.

Real plugins (moving_synth on three small meshes, antipodal, nearest, pose6d, maniskill): Ray's
workers are processes of their own and load the installed plugins only.
"""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path

import pytest

from kill_resume import TIMING, kill_and_resume, table, tables_agree

ray = pytest.importorskip("ray")

TINY = """
sweep: tiny
base: {base}
overrides: [dataset.width=160, dataset.height=90, dataset.num_points=3000, dataset.annotation_points=40,
  dataset.annotation_views=40, dataset.splits.quickstart.objects={meshes}, dataset.splits.quickstart.sequences=2,
  dataset.splits.quickstart.frames=4, dataset.splits.quickstart.min_objects=2, dataset.splits.quickstart.max_objects=3,
  detector.num_grasps=512, eval.bootstrap_samples=50, eval.record_points=300]
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
"""

EXECUTOR = """
sweep: exec_tiny
base: {base}
overrides: [executor.episodes=1, executor.scenes=single, executor.episode_limit=1, executor.tick_mode=fixed,
  executor.record=false, executor.pictures=false, executor.max_tracking_s=6.0]
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
"""
#: episodes.csv columns measured on the wall or CPU clock (the rest repeat at a fixed tick)
CLOCKED = {"detect_ms", "track_ms", "cpu_ms", "wall_s", "setup_s"}


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(gcs address, folder with tiny.yaml, data root) of a local 2-CPU cluster this module starts."""
    import trimesh

    from tracking_zoo.eval.sweep_ray import start_local_cluster
    from tracking_zoo.paths import project_root

    root = tmp_path_factory.mktemp("ray-sweep")
    meshes = root / "meshes"
    meshes.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.07)).export(meshes / "box.stl")
    trimesh.creation.cylinder(radius=0.025, height=0.08, sections=24).export(meshes / "can.obj")
    trimesh.creation.box((0.12, 0.03, 0.04)).export(meshes / "bar.stl")
    (root / "tiny.yaml").write_text(TINY.format(base=project_root() / "configs/experiment/quickstart.yaml", meshes=meshes))
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TRACKING_ZOO_DATA", str(root / "data"))
        mp.chdir(root)
        mp.delenv("TRACKING_ZOO_PLUGINS", raising=False)
        start_local_cluster({"num_cpus": 2, "include_dashboard": False, "log_to_driver": False, "configure_logging": False})
        try:
            yield ray.get_runtime_context().gcs_address, root, root / "data"
        finally:
            ray.shutdown()


def test_local_cluster_listens_on_loopback_only(cluster):
    import psutil

    pids = [p.pid for p in psutil.Process().children(recursive=True)]
    listening = {c.laddr.ip for pid in pids for c in psutil.Process(pid).net_connections("tcp") if c.status == "LISTEN"}
    assert listening and listening <= {"127.0.0.1", "::ffff:127.0.0.1"}, listening


@pytest.mark.slow
def test_ray_table_equals_local(cluster):
    from tracking_zoo.eval.sweep import run_sweep

    _, root, _ = cluster
    on_ray = run_sweep(root / "tiny.yaml", ["sweep.backend=ray", "sweep.num_cpus=1"])  # first: on empty caches
    local = run_sweep(root / "tiny.yaml", [])
    assert tables_agree(table(on_ray), table(local)), (table(on_ray), table(local))
    rows = list(csv.DictReader(open(on_ray / "table.csv")))
    assert [r["variant"] for r in rows] == ["nearest", "pose6d"] and set(TIMING) <= set(rows[0])
    assert float(rows[0]["detector_recall"]) > 0  # a table with something in it
    pids = {line.split()[-1] for line in (on_ray / "events.log").read_text().splitlines()}
    assert f"pid={os.getpid()}" not in pids  # the runs ran in Ray's workers
    for variant in ("nearest", "pose6d"):  # the detections were made once, before the runs fanned out
        seqs = list(csv.DictReader(open(on_ray / variant / "per_sequence.csv")))
        assert seqs and all(r["detections_cached"] == "True" for r in seqs)


@pytest.mark.slow
def test_kill_9_then_resume_on_ray(cluster):
    address, root, data = cluster
    env = dict(os.environ, TRACKING_ZOO_DATA=str(data))
    tz = str(Path(sys.executable).parent / "tz")
    cmd = [tz, "-q", "sweep", "tiny.yaml", "sweep.backend=ray", f"sweep.address={address}"]
    report = kill_and_resume(cmd, root / "runs" / "tiny", root, env, trials=10, seed=1)
    print("\n".join(report))
    assert sum(": killed at" in r for r in report) >= 7


@pytest.mark.slow
def test_an_executor_sweep_on_ray_runs_the_simulator_one_variant_per_worker(cluster):
    pytest.importorskip("mani_skill")
    from tracking_zoo.eval.sweep import run_sweep
    from tracking_zoo.paths import project_root

    _, root, _ = cluster
    (root / "exec_tiny.yaml").write_text(EXECUTOR.format(base=project_root() / "configs/experiment/executor.yaml"))
    on_ray = run_sweep(root / "exec_tiny.yaml", ["sweep.backend=ray", "sweep.num_cpus=1"])
    local = run_sweep(root / "exec_tiny.yaml", [])
    for variant in ("nearest", "pose6d"):
        (ray_row,) = list(csv.DictReader(open(on_ray / variant / "episodes.csv")))
        (local_row,) = list(csv.DictReader(open(local / variant / "episodes.csv")))
        assert ray_row["scene"] == "single/box_00" and int(ray_row["ticks"]) > 0, ray_row
        # A fixed tick repeats episode for episode, so a Ray worker's episode is the local one.
        assert {k: v for k, v in ray_row.items() if k not in CLOCKED} == \
            {k: v for k, v in local_row.items() if k not in CLOCKED}
    events = (on_ray / "events.log").read_text().splitlines()
    pids = {line.split()[-1] for line in events}
    assert len(pids) == 2 and f"pid={os.getpid()}" not in pids, events
    first_done = next(i for i, line in enumerate(events) if " done " in line)
    assert sum(" start " in line for line in events[:first_done]) == 2, events  # side by side, one per CPU
    rows = list(csv.DictReader(open(on_ray / "table.csv")))
    assert [r["variant"] for r in rows] == ["nearest", "pose6d"] and all(r["episodes"] == "1" for r in rows)
