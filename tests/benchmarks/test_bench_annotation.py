"""benchmarks/bench_annotation.py: an object folder's labels computed once, then read from the cache."""

from __future__ import annotations

import bench_annotation


def test_labels_are_computed_then_cached(run_script, tmp_path, data_root):
    import trimesh

    folder = tmp_path / "meshes"
    folder.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.06)).export(folder / "box.obj")
    args = (folder, "--points", 30, "--views", 4)
    first, second = run_script(bench_annotation, *args), run_script(bench_annotation, *args)
    assert " computed " in first and " cached " in second
    assert "1 objects: wall" in first and "collision-free force-closure grasps/object" in first
    grasps = [row.split("grasps ")[-1] for out in (first, second) for row in out.splitlines() if " candidates " in row]
    assert len(grasps) == 2 and grasps[0] == grasps[1]  # the cache gives back what was computed
