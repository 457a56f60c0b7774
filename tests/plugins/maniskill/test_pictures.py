"""Episode picture strips: projection of a grasp into the wrist image, the PNG strip."""

import numpy as np
import pytest

from tz_maniskill.pictures import PANELS, EpisodeStrip, Panel, project

K = np.array([[100.0, 0.0, 64.0], [0.0, 100.0, 48.0], [0.0, 0.0, 1.0]])


def test_projection_through_a_moved_camera():
    cam = np.eye(4)
    cam[:3, 3] = [0.1, 0.0, 0.0]  # camera 10 cm along world x, looking along world z
    uv = project(np.array([[0.1, 0.0, 0.5], [0.2, 0.05, 0.5], [0.1, 0.0, -0.5]]), K, cam)
    assert np.allclose(uv[0], [64.0, 48.0])  # on the optical axis: the principal point
    assert np.allclose(uv[1], [64.0 + 100 * 0.1 / 0.5, 48.0 + 100 * 0.05 / 0.5])
    assert np.isnan(uv[2]).all()  # behind the camera


def test_strip_has_one_panel_per_phase_and_marks_the_missing(tmp_path):
    import matplotlib.image

    image = np.zeros((96, 128, 3), np.uint8)
    image[:, :, 1] = 200
    grasp = np.eye(4)
    grasp[:3, :3] = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # approach along camera z
    grasp[:3, 3] = [0.0, 0.0, 0.4]
    strip = EpisodeStrip()
    strip.add("detection", Panel(image, K, np.eye(4), (grasp, 0.05, 0.02)))
    strip.add("pre-grasp", Panel(image, K, np.eye(4), None))
    with pytest.raises(ValueError, match="unknown panel"):
        strip.add("grasped", Panel(image, K, np.eye(4), None))
    out = strip.save(tmp_path / "episodes" / "0.png", "episode 0")
    png = matplotlib.image.imread(out)[..., :3]
    assert png.shape[1] > 3 * png.shape[0]
    quarter = png.shape[1] // len(PANELS)
    detection, close = png[:, :quarter], png[:, 2 * quarter: 3 * quarter]
    red = (detection[..., 0] > 0.8) & (detection[..., 1] < 0.4)
    assert red.sum() > 20  # the grasp is drawn
    green = (close[..., 1] > 0.7) & (close[..., 0] < 0.2)
    assert green.sum() == 0  # the close panel was never reached: no image there
    assert list(tmp_path.joinpath("episodes").iterdir()) == [out]  # no temporary left behind
