import open3d as o3d
import pytest

from tracking_zoo.errors import ConfigError
from tracking_zoo.threads import set_open3d_threads


def test_sets_open3d_threads_and_zero_leaves_them():
    before = o3d.utility.get_max_threads()
    try:
        set_open3d_threads(1)
        assert o3d.utility.get_max_threads() == 1
        set_open3d_threads(0)
        assert o3d.utility.get_max_threads() == 1
        with pytest.raises(ConfigError, match=">= 0"):
            set_open3d_threads(-2)
    finally:
        o3d.utility.set_max_threads(before)
