"""``tracker.pick.place=hybrid``: the pick pipeline placed at the hybrid's estimate (votes, then ICP), its
pick kept within the gate of that estimate, and ``place_min_fit``; a box sliding 1 cm a frame, with
decoy grasps 6 cm beside the box's own (outside the gate, inside the follow step's radius)."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.errors import ConfigError
from tz_gnn import GnnTracker

from .conftest import box_with_decoys
from .test_tracker import _config, _weights

STEP = 0.01  # m per frame
DECOY = np.array([0.0, 0.06, 0.0])  # m, beside the box's grasps
FOLLOW = {"pipeline": "pick", "pick.match_to": "follow", "pick.lost_threshold": -1e9, "refine": False,
          "inputs.drop_from_below": False}


@pytest.fixture(scope="module")
def box():
    """The box's frames and, per frame, its 5 grasps where it is followed by 5 decoys."""
    seq, dets = box_with_decoys(STEP, DECOY)
    return seq, list(seq.frames()), dets


def _outputs(tmp_path, tiny, box, options):
    seq, frames, dets = box
    trk = GnnTracker(_config(_weights(tmp_path, tiny), tiny, {**FOLLOW, **options}))
    trk.reset(frames[0], dets[0], seq.references)
    return [(trk.update(f, d), d) for f, d in zip(frames[1:], dets[1:])]


def _on_decoys(runs) -> int:
    """How many outputs are decoys (the second half of each frame's detections)."""
    n = 0
    for out, d in runs:
        for pose in out.poses:
            i = np.argmin(np.linalg.norm(d.grasps.translations - pose[:3, 3], axis=1))
            n += int(i >= 5)
    return n


def test_placed_at_the_hybrid_estimate_the_pick_stays_on_the_box(tmp_path, tiny, box):
    """Random weights: at its last output the pick drifts onto the decoys; placed where the hybrid's ICP
    follows the box, every target is output in every frame, on one of the box's own grasps."""
    at_output = _outputs(tmp_path, tiny, box, {})
    assert _on_decoys(at_output) > 0
    placed = _outputs(tmp_path, tiny, box, {"pick.place": "hybrid"})
    assert all(sorted(out.track_ids.tolist()) == [0, 1, 2] for out, _ in placed)
    assert _on_decoys(placed) == 0


def test_below_the_fit_nothing_is_output(tmp_path, tiny, box):
    """A fit no estimate reaches (more than all of its points near the cloud) silences every target in
    every frame; at half of the points the box's aligned neighbourhood passes and every target is output."""
    silent = _outputs(tmp_path, tiny, box, {"pick.place": "hybrid", "pick.place_min_fit": 1.01})
    assert all(len(out) == 0 for out, _ in silent)
    half = _outputs(tmp_path, tiny, box, {"pick.place": "hybrid", "pick.place_min_fit": 0.5})
    assert all(sorted(out.track_ids.tolist()) == [0, 1, 2] for out, _ in half)


def test_place_hybrid_needs_the_follow_step(tmp_path, tiny):
    with pytest.raises(ConfigError, match="match_to=follow"):
        GnnTracker(_config(_weights(tmp_path, tiny), tiny, {"pipeline": "pick", "pick.place": "hybrid"}))


def test_reacquisition_by_colour_fit_brings_targets_without_an_estimate_back_to_the_box(tmp_path, tiny, box):
    """No votes and no rescue: no target gets an estimate, and the pick drifts onto the decoys from its last
    output. Re-aligned from its follow detections (the box's and the decoys', both flips) and kept at the best
    colour fit, each target is placed on the box again, and its pick stays on the box's own grasps."""
    lost = {"pick.place": "hybrid", "hybrid.votes.min_inliers": 1000, "hybrid.align.rescue": 0.0}
    assert _on_decoys(_outputs(tmp_path, tiny, box, lost)) > 0
    back = _outputs(tmp_path, tiny, box, {**lost, "pick.place_reacquire": 10, "pick.place_reacquire_fit": 0.5})
    assert all(sorted(out.track_ids.tolist()) == [0, 1, 2] for out, _ in back)
    assert _on_decoys(back) == 0


def test_the_refinement_guard_keeps_whichever_pose_fits_the_colours_better(tmp_path, tiny, box):
    """The shipped geometric refiner moves the box's picks by a few mm; with ``refine_guard`` each output is the refined
    pose or, where the target's reference neighbourhood placed by it fits the cloud's colours worse, the unrefined
    pick: so its colour fit is the better of the two in every frame, and on this box some picks are put back."""
    from tz_gnn.align import ReferenceAligner
    from tz_gnn.pick import FIT_CHECK

    seq, frames, _ = box
    placed = {"pick.place": "hybrid"}
    geo = {**placed, "refine": True, "refiner.kind": "geometry"}
    runs = [_outputs(tmp_path, tiny, box, o) for o in (placed, geo, {**geo, "pick.refine_guard": True})]
    aligner = ReferenceAligner(frames[0].points, seq.references.translations, 0.06, 0.005, 0.015,
                               colors=frames[0].colors)
    inv_ref = np.linalg.inv(seq.references.poses)
    put_back = 0
    for f, (raw, _), (refined, _), (guarded, _) in zip(frames[1:], *runs):
        assert raw.track_ids.tolist() == refined.track_ids.tolist() == guarded.track_ids.tolist() == [0, 1, 2]
        ks = np.arange(3)
        fit = [aligner.check(f.points, ks, out.poses @ inv_ref, FIT_CHECK, colors=f.colors, colour_tol=0.3)
               for out in (raw, refined, guarded)]
        np.testing.assert_allclose(fit[2], np.where(fit[1] < fit[0], fit[0], fit[1]))
        for k in ks:
            back = fit[1][k] < fit[0][k]
            np.testing.assert_allclose(guarded.poses[k], (raw if back else refined).poses[k], atol=1e-6)
            put_back += int(back)
    assert put_back > 0


def test_the_refinement_guard_needs_the_placed_pick(tmp_path, tiny):
    with pytest.raises(ConfigError, match="place=hybrid"):
        GnnTracker(_config(_weights(tmp_path, tiny), tiny, {"pipeline": "pick", "pick.refine_guard": True}))
