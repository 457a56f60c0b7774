"""The oracle detector: its options do what they say, on the tiny moving_synth split's ground truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.eval.metrics import any_admissible
from tracking_zoo.geometry import grasp_rotation_distance
from tz_oracle import OracleConfig, OracleDetector
from tz_oracle.labels import object_labels

#: The tiny split's label lattice (tests/plugins/moving_synth/conftest.py), no preset noise, no cap.
EXACT = dict(annotation_points=40, annotation_views=40, noise_t=0.0, noise_deg=0.0, false_positives=0.0,
             recall=1.0, num_grasps=100000)


def detections(tiny_split, **options):
    """[(frame, frame truth, objects, GraspGroup)] of every frame of the tiny split under ``options``."""
    _, _, seqs, _ = tiny_split
    det = OracleDetector(OracleConfig(**(EXACT | options)))
    out = []
    for seq in seqs:
        truth = seq.truth()
        for j, frame in enumerate(seq.frames()):
            d = det.detect_from_truth(frame, truth.frames[j], truth.objects)
            out.append((frame, truth.frames[j], truth.objects, d))
    return out


def _rows(group) -> np.ndarray:
    return np.round(group.array, 9)


def test_detections_name_no_object_and_carry_no_features(tiny_split):
    for *_, d in detections(tiny_split, per_object=50):
        assert len(d.grasps) > 0
        assert np.all(d.grasps.object_ids == -1)
        assert d.seed_features is None and d.global_feature is None
        assert np.all(np.diff(d.grasps.scores) <= 0)  # best first


def test_recall_drops_that_share_at_random(tiny_split):
    full = detections(tiny_split, per_object=0)
    half = detections(tiny_split, per_object=0, recall=0.4)
    n_full = sum(len(d.grasps) for *_, d in full)
    n_half = sum(len(d.grasps) for *_, d in half)
    assert n_full > 2000
    # binomial(n_full, 0.4): within 5 standard deviations
    assert abs(n_half - 0.4 * n_full) < 5 * np.sqrt(n_full * 0.4 * 0.6)
    for (*_, a), (*_, b) in zip(full, half):  # what is kept is a subset of what recall 1 gives
        kept = {r.tobytes() for r in _rows(a.grasps)}
        assert all(r.tobytes() in kept for r in _rows(b.grasps))


def test_noise_has_the_set_rms_magnitude(tiny_split):
    clean = detections(tiny_split, per_object=0)
    noisy = detections(tiny_split, per_object=0, noise_t=0.01, noise_deg=10.0)
    dt, dR = [], []
    for (*_, a), (*_, b) in zip(clean, noisy):  # the same draw, order (by score) unchanged by the noise
        assert len(a.grasps) == len(b.grasps)
        dt.append(np.linalg.norm(a.grasps.translations - b.grasps.translations, axis=1))
        Ra, Rb = a.grasps.rotation_matrices, b.grasps.rotation_matrices
        dR.append(np.arccos(np.clip((np.einsum("nji,nji->n", Ra, Rb) - 1) / 2, -1, 1)))
    dt, dR = np.concatenate(dt), np.concatenate(dR)
    assert np.sqrt(np.mean(dt**2)) == pytest.approx(0.01, rel=0.05)
    assert np.degrees(np.sqrt(np.mean(dR**2))) == pytest.approx(10.0, rel=0.05)


def test_false_positives_make_that_share_of_the_output(tiny_split):
    clean = detections(tiny_split, per_object=100)
    mixed = detections(tiny_split, per_object=100, false_positives=0.25)
    n_false = n_all = 0
    for (*_, a), (*_, b) in zip(clean, mixed):
        real = {r.tobytes() for r in _rows(a.grasps)}
        rows = _rows(b.grasps)
        n_false += sum(r.tobytes() not in real for r in rows)
        n_all += len(rows)
        assert len(rows) - len(a.grasps) == sum(r.tobytes() not in real for r in rows)  # the true ones all stay
    assert n_false / n_all == pytest.approx(0.25, abs=0.02)


def _posed_label_contacts(frame_truth, objects, points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every label of the frame's objects posed: rows (L, 15) (translation, rotation, width, height, depth), contacts (L, 2, 3),
    object ids (L,)."""
    ts, cs, ids = [], [], []
    for k, oid in enumerate(int(o) for o in frame_truth.object_ids):
        lab = object_labels(objects[oid], points, points, 0.0)
        T = frame_truth.object_poses[k]
        R = np.einsum("ij,njk->nik", T[:3, :3], lab.grasps[:, 4:13].reshape(-1, 3, 3))
        ts.append(np.concatenate([lab.grasps[:, 13:16] @ T[:3, :3].T + T[:3, 3], R.reshape(-1, 9), lab.grasps[:, 1:4]], axis=1))
        cs.append(lab.contacts @ T[:3, :3].T + T[:3, 3])
        ids.append(np.full(len(lab.grasps), oid))
    return np.concatenate(ts), np.concatenate(cs), np.concatenate(ids)


def test_kept_grasps_have_a_visible_contact(tiny_split):
    """Every output is a label with a contact within visible_dist of an observed point of its own object;
    without the filter (visible_dist=0) some outputs have none."""
    unseen_without_filter = 0
    for visible_dist in (0.005, 0.0):
        for frame, ft, objects, d in detections(tiny_split, per_object=0, visible_dist=visible_dist):
            lt, lc, lid = _posed_label_contacts(ft, objects, 40)
            g = d.grasps
            dist, idx = cKDTree(lt).query(np.concatenate([g.translations, g.rotation_matrices.reshape(-1, 9), g.array[:, 1:4]], axis=1))
            assert np.all(dist < 1e-6)  # no noise: every output is a posed label
            for m, i in enumerate(idx):
                observed = frame.points[ft.point_object_ids == lid[i]]
                near = cKDTree(observed).query(lc[i])[0] if len(observed) else np.full(2, np.inf)
                if visible_dist > 0:
                    assert near.min() <= visible_dist + 1e-6
                else:
                    unseen_without_filter += near.min() > 0.005
    assert unseen_without_filter > 0


def test_clean_detections_hold_every_target_whose_contact_is_seen(tiny_split):
    """Every label drawn (per_object=0), clean noise: a present target with a contact within 5 mm of an
    observed point of its object (the oracle's visibility) has an admissible detection, nearly always
    (the exceptions: its grasp now meets the table or another object)."""
    _, _, seqs, _ = tiny_split
    det = OracleDetector(OracleConfig(preset="clean", per_object=0, annotation_points=40, annotation_views=40,
                                      num_grasps=100000))
    hits = []
    for seq in seqs:
        truth = seq.truth()
        for j, frame in enumerate(seq.frames()):
            ft = truth.frames[j]
            g = det.detect_from_truth(frame, ft, truth.objects).grasps
            for k in np.nonzero(ft.presence)[0]:
                observed = frame.points[ft.point_object_ids == ft.targets.object_ids[k]]
                if len(observed) and cKDTree(observed).query(ft.contacts[k])[0].min() <= 0.005:
                    hits.append(any_admissible(truth.target_poses(j, int(k)), g.translations, g.rotation_matrices))
    assert len(hits) > 20 and np.mean(hits) >= 0.95


def test_same_seed_same_detections_other_seed_others(tiny_split):
    a = detections(tiny_split, per_object=30)
    b = detections(tiny_split, per_object=30)
    c = detections(tiny_split, per_object=30, seed=1)
    assert all(np.array_equal(x.grasps.array, y.grasps.array) for (*_, x), (*_, y) in zip(a, b))
    assert not all(np.array_equal(x.grasps.array, y.grasps.array) for (*_, x), (*_, y) in zip(a, c))


def test_presets_and_bad_values():
    assert OracleDetector().resolved.recall == 1.0  # clean: every drawn grasp kept
    realistic = OracleDetector(OracleConfig(preset="realistic")).resolved
    assert realistic.preset == "realistic" and realistic.noise_t is not None
    assert OracleDetector(OracleConfig(preset="realistic", noise_t=0.0)).resolved.noise_t == 0.0  # an option wins
    with pytest.raises(ConfigError, match="detector.preset"):
        OracleDetector(OracleConfig(preset="dirty"))
    with pytest.raises(ConfigError, match="detector.recall"):
        OracleDetector(OracleConfig(recall=1.5))


def test_detect_without_truth_is_refused(tiny_split):
    _, _, seqs, _ = tiny_split
    with pytest.raises(InputError, match="reads ground truth"):
        OracleDetector().detect(next(iter(seqs[0].frames())))


def test_rotation_noise_is_about_the_grasp_centre(tiny_split):
    """Rotation noise alone leaves every translation where it was."""
    clean = detections(tiny_split, per_object=20)
    turned = detections(tiny_split, per_object=20, noise_deg=20.0)
    for (*_, a), (*_, b) in zip(clean, turned):
        assert np.allclose(a.grasps.translations, b.grasps.translations)
        assert np.all(grasp_rotation_distance(a.grasps.rotation_matrices, b.grasps.rotation_matrices) > 0)


def test_runner_path_gives_truth_and_the_core_treatment(tiny_split):
    """A built oracle through the runner's truth path: detections with detector.min_score applied."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build
    from tracking_zoo.eval.runner import detector_call

    _, _, seqs, _ = tiny_split
    truth = seqs[0].truth()
    frame = next(iter(seqs[0].frames()))
    block = {"name": "oracle", "annotation_points": 40, "annotation_views": 40, "noise_t": 0.0}
    every = detector_call(build("detector", OmegaConf.create(block)), truth, 0)(frame).grasps
    floor = detector_call(build("detector", OmegaConf.create(block | {"min_score": 0.85})), truth, 0)(frame).grasps
    assert every.scores.min() < 0.85 <= floor.scores.min()
    assert len(floor) == int((every.scores >= 0.85).sum())


def test_changed_presets_are_never_served_old_cached_detections(tmp_path):
    """The presets file is named by the detector block, so its contents key the detection cache."""
    from tracking_zoo.eval.detection_cache import DetectionCache
    from tz_oracle.settings import PRESET_KEYS

    presets = tmp_path / "presets.yaml"
    values = "\n".join(f"  {k}: {1 if k in ('per_object', 'recall') else 0}" for k in PRESET_KEYS)
    presets.write_text(f"clean:\n{values}\n")
    block = {"name": "oracle", "preset": "clean", "presets": str(presets)}
    before = DetectionCache(block, {"name": "moving_synth"}, "val", root=tmp_path).key
    assert OracleDetector(OracleConfig(presets=str(presets))).resolved.per_object == 1
    presets.write_text(f"clean:\n{values.replace('per_object: 1', 'per_object: 2')}\n")
    assert DetectionCache(block, {"name": "moving_synth"}, "val", root=tmp_path).key != before
    presets.write_text("clean: {recall: 1.0}\n")
    with pytest.raises(ConfigError, match="every preset must set"):
        OracleDetector(OracleConfig(presets=str(presets)))
