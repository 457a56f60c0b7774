"""eval.export: outputs.npz holds what a re-scorer needs; an independent script re-scores a run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rescore_outputs import rescore

from tracking_zoo.config import compose
from tracking_zoo.experiment import execute
from tracking_zoo.runs import RunDir

EXPERIMENT = """
experiment: export_test
mode: tracking
splits: [test, val]
dataset: {name: fake_synth, sequences: 3, frames: 6, speed: 0.02}
detector: {name: fake_oracle, num_grasps: 16, noise_m: 0.01}
tracker: {name: nearest}
eval: {bootstrap_samples: 50, record: false}
"""


@pytest.fixture
def experiment(tmp_path, synth_plugins, data_root):
    (tmp_path / "export.yaml").write_text(EXPERIMENT)
    return tmp_path / "export.yaml"


def test_export_only_when_asked(experiment, tmp_path):
    run = RunDir.create("export_test", path=tmp_path / "plain")
    execute(compose(experiment, []), run)
    assert not (run.path / "outputs.npz").exists()


def test_rescoring_the_export_gives_the_summary(experiment, tmp_path):
    run = RunDir.create("export_test", path=tmp_path / "run")
    summary = execute(compose(experiment, ["eval.export=true"]), run)
    z = np.load(run.path / "outputs.npz")
    assert z["output_grasp"].shape[1] == 17 and z["truth_grasp"].shape[1] == 17
    assert list(z["sequence_split"]) == ["test"] * 3 + ["val"] * 3
    assert len(z["truth_target"]) == sum(z["sequence_frames"] * z["sequence_targets"])
    ours = rescore(run.path / "outputs.npz")
    assert set(ours) == {"test", "val"}
    for split, figures in ours.items():
        s = summary["splits"][split]
        assert s["mgta"] < 1.0 and s["mgta_published"] > s["mgta"]  # a case where the protocols differ
        for key, value in figures.items():
            assert value == pytest.approx(s[key], rel=1e-9, abs=1e-9), (split, key)
    on_disk = json.loads((run.path / "summary.json").read_text())
    assert on_disk["splits"]["test"]["protocol"] == "strict"


def test_published_protocol_reports_published_headline(experiment, tmp_path):
    strict = execute(compose(experiment, []), RunDir.create("export_test", path=tmp_path / "s"))["splits"]["test"]
    pub = execute(compose(experiment, ["eval.protocol=published"]), RunDir.create("export_test", path=tmp_path / "p"))
    p = pub["splits"]["test"]
    assert p["protocol"] == "published"
    assert p["mgta"] == p["mgta_published"] == strict["mgta_published"]
    assert p["mgta_strict"] == strict["mgta"] and p["trans_err_cm"] == strict["trans_err_cm_published"]


def test_unknown_protocol_is_a_config_error(experiment, tmp_path):
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="eval.protocol"):
        execute(compose(experiment, ["eval.protocol=loose"]), RunDir.create("export_test", path=tmp_path / "x"))
