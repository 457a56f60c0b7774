"""Ground truth: targets move exactly with their objects; presence follows docs/definitions.md."""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import invert_pose


def test_targets_move_with_their_objects(tiny_split):
    _, _, seqs, _ = tiny_split
    for seq in seqs:
        truth = seq.truth()
        first = truth.frames[0]
        assert np.allclose(first.targets.poses, seq.references.poses)
        for ft in truth.frames:
            for k, oid in enumerate(seq.references.object_ids):
                G1, Gj = first.targets.poses[k], ft.targets.poses[k]
                expected = ft.pose_of(oid) @ invert_pose(first.pose_of(oid)) @ G1
                assert np.allclose(Gj, expected, atol=1e-9)
                # in the object's own frame the grasp never changes
                assert np.allclose(invert_pose(ft.pose_of(oid)) @ Gj, invert_pose(first.pose_of(oid)) @ G1, atol=1e-9)
                assert np.allclose(invert_pose(ft.pose_of(oid))[:3, :3] @ ft.contacts[k].T + invert_pose(ft.pose_of(oid))[:3, 3:],
                                   invert_pose(first.pose_of(oid))[:3, :3] @ first.contacts[k].T + invert_pose(first.pose_of(oid))[:3, 3:], atol=1e-9)
            assert ft.point_object_ids.shape == (3000,)
            assert set(np.unique(ft.point_object_ids)) <= {0, 1, 2, 3}
        assert set(truth.objects) == set(first.object_ids)


def test_point_ids_match_object_surfaces(tiny_split, helpers):
    """Observed points labelled with an object lie on that object's surface (sensor noise aside)."""
    import trimesh

    _, _, seqs, meshes = tiny_split
    for seq in seqs:
        truth = seq.truth()
        for f, ft in zip(seq.frames(), truth.frames):
            for oid in ft.object_ids:
                pts = f.points[ft.point_object_ids == oid]
                if len(pts) == 0:
                    continue
                info = truth.objects[int(oid)]
                local = (pts - ft.pose_of(oid)[:3, 3]) @ ft.pose_of(oid)[:3, :3]
                mesh = trimesh.Trimesh(info.vertices, info.faces, process=False)
                d = np.abs(trimesh.proximity.signed_distance(mesh, local[:200]))
                assert np.median(d) < 0.005


def _ray_presence(seq, helpers, j):
    """Presence recomputed from the stored meshes, poses and contacts alone: a ray from the camera to
    each contact; visible when in view and within 5 mm of the first surface the ray meets."""
    import open3d as o3d

    import trimesh

    from tz_moving_synth.render import TABLE_HALF, TABLE_THICKNESS

    truth = seq.truth()
    infos = truth.objects
    ft = truth.frames[j]
    scene = o3d.t.geometry.RaycastingScene()
    frame = list(seq.frames())[j]
    cam_from_world = invert_pose(frame.camera_pose)
    table = trimesh.creation.box((2 * TABLE_HALF[0], 2 * TABLE_HALF[1], TABLE_THICKNESS))  # its top at z = 0
    table.apply_translation([0, 0, -TABLE_THICKNESS / 2])
    meshes = [(np.asarray(table.vertices) @ cam_from_world[:3, :3].T + cam_from_world[:3, 3], table.faces)]
    for oid in ft.object_ids:
        T = ft.pose_of(oid)
        meshes.append((infos[int(oid)].vertices @ T[:3, :3].T + T[:3, 3], infos[int(oid)].faces))
    for v, f in meshes:
        scene.add_triangles(o3d.t.geometry.TriangleMesh(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(np.asarray(f, np.int32))))
    c = ft.contacts.reshape(-1, 3)
    dist = np.linalg.norm(c, axis=1)
    rays = np.concatenate([np.zeros_like(c), c / dist[:, None]], axis=1).astype(np.float32)
    hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    K = frame.intrinsics
    W, H = frame.image_size
    u = K[0, 0] * c[:, 0] / c[:, 2] + K[0, 2]
    v = K[1, 1] * c[:, 1] / c[:, 2] + K[1, 2]
    inside = (c[:, 2] > 0) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    vis = inside & (np.abs(hit - dist) <= 0.005)
    return vis.reshape(-1, 2).any(axis=1)


def test_presence_follows_the_definition(tiny_split, helpers):
    _, _, seqs, _ = tiny_split
    agree, total = 0, 0
    for seq in seqs:
        truth = seq.truth()
        for j in range(seq.num_frames):
            other = _ray_presence(seq, helpers, j)
            agree += int((other == truth.frames[j].presence).sum())
            total += len(other)
    assert agree / total >= 0.99


def test_presence_hand_made():
    from tz_moving_synth.camera import intrinsics
    from tracking_zoo.objects.references import hits_from_depth, presence

    K = intrinsics(40, 30, 60.0)
    depth = np.full((30, 40), 0.5, np.float32)  # a wall at z = 0.5 m
    depth[:, 30:] = np.inf  # nothing on the right
    on_wall = np.array([0.0, 0.0, 0.5])
    behind = np.array([0.0, 0.0, 0.52])  # 2 cm behind the wall: occluded
    near = np.array([0.01, 0.0, 0.496])  # 4 mm in front: within 5 mm
    outside = np.array([5.0, 0.0, 0.5])  # outside the view
    right = np.array([0.2, 0.0, 0.5])  # in view, but no surface there
    contacts = np.array([[on_wall, behind], [behind, near], [behind, outside], [outside, right], [behind, behind]])
    hits = hits_from_depth(contacts.reshape(-1, 3), depth, K).reshape(-1, 2)
    assert presence(contacts, hits, K, (40, 30)).tolist() == [True, True, False, False, False]


def test_scene_level_labels_hold_the_references(tiny_split):
    """The references were chosen among frame 0's scene labels; later frames' labels sit on the moved objects."""
    from tracking_zoo.geometry import pairwise_grasp_distance

    _, _, seqs, _ = tiny_split
    seq = seqs[0]
    labels = seq.scene_grasps(0, max_mu=0.4)
    refs = seq.references
    dt, dR = pairwise_grasp_distance(refs.translations, refs.rotation_matrices, labels.translations, labels.rotation_matrices)
    assert np.all((dt < 1e-3).any(axis=1))  # stored points are quantised, the rest is exact
    later = seq.scene_grasps(3, max_mu=0.4)
    assert len(later) > 0 and set(later.object_ids) <= set(seq.truth().frames[3].object_ids)
