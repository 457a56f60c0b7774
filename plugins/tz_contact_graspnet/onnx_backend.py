"""``backend: onnx``: the network's dense part (``ContactGraspNet.dense``) exported to ONNX, run by ONNX Runtime.

The sampling and grouping (``ContactGraspNet.neighbourhoods``: fpsample, scipy k-d trees) stay in
numpy for both backends; only the MLPs, the interpolation and the heads run in the exported graph,
which takes the cloud and its neighbourhoods and returns what ``dense`` returns. The graph is
exported from the loaded weights on first use and cached under ``$TRACKING_ZOO_DATA/onnx/``, named
by the weights' sha256 (and :data:`GRAPH_VERSION`, raised whenever ``dense`` changes), so that
other weights or another version of the code never reuse a stale graph.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from tracking_zoo.atomic import atomic_path
from tracking_zoo.errors import ConfigError
from tracking_zoo.paths import data_root
from tracking_zoo.progress import status

from .model import ContactGraspNet, NetOutput

#: Raised whenever ContactGraspNet.dense computes something else (old cached graphs are then ignored).
GRAPH_VERSION = 2
OPSET = 17


def graph_path(weights_sha256: str) -> Path:
    """Where the exported graph of the weights with this sha256 is cached."""
    return data_root() / "onnx" / f"contact_graspnet-{weights_sha256[:16]}-v{GRAPH_VERSION}.onnx"


def _names(net: ContactGraspNet) -> tuple[list[str], list[str]]:
    levels = range(len(net.set_abstract_msg))
    inputs = ["pos", *(f"centres{l}" for l in levels)]
    inputs += [f"groups{l}_{s}" for l in levels for s in range(len(net.set_abstract_msg[l]))]
    inputs += [x for f in range(len(net.feat_prop)) for x in (f"nearest{f}", f"weights{f}")]
    return inputs, ["points", "logits", "baseline", "approach", "width", "features"]


class _Dense(torch.nn.Module):
    """``net.dense`` as a module's forward (what torch.onnx.export traces)."""

    def __init__(self, net: ContactGraspNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, *flat: torch.Tensor):
        return self.net.dense(*flat)


def export(net: ContactGraspNet, path: Path) -> None:
    """Export ``net.dense`` (eval mode, float32, CPU) to ``path`` (written atomically), with every count
    of points, samples and neighbours dynamic."""
    net = net.float().cpu().eval()
    rng = np.random.default_rng(0)
    pos = torch.from_numpy(rng.uniform(-0.2, 0.2, (4096, 3)).astype(np.float32))
    nb = net.neighbourhoods(pos, num_samples=512)
    inputs, outputs = _names(net)
    flat = [x.float() if x.is_floating_point() else x for x in (pos, *nb.flat())]  # the graph runs in float32
    dynamic = {name: {d: f"{name}_{d}" for d in range(x.dim())} for name, x in zip(inputs, flat)}
    dynamic |= {name: {0: "samples"} for name in outputs}
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, suffix=".onnx") as tmp, torch.no_grad():
        torch.onnx.export(_Dense(net).eval(), tuple(flat), str(tmp), input_names=inputs, output_names=outputs,
                          dynamic_axes=dynamic, opset_version=OPSET, dynamo=False)


def session(path: Path, threads: int):
    """An ONNX Runtime CPU session on the graph at ``path`` (``threads`` intra-op threads, 0 = its default)."""
    try:
        import onnxruntime as ort
    except ImportError as exc:
        raise ConfigError("detector.backend=onnx needs onnxruntime (pip install 'tracking-zoo[onnx]')") from exc
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    # waiting threads sleep rather than spin, as the project sets OMP_WAIT_POLICY=PASSIVE for torch's pools:
    # on a shared machine spinning threads take the cores the working ones need
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


class OnnxNetwork:
    """The network with its dense part in ONNX Runtime: ``net(pos, sample, num_samples)`` as ContactGraspNet."""

    def __init__(self, net: ContactGraspNet, weights_sha256: str, threads: int = 0) -> None:
        path = graph_path(weights_sha256)
        if not path.is_file():
            status(f"contact_graspnet: exporting the network to ONNX once, to {path}")
            export(net, path)
        self.net = net
        self.inputs, _ = _names(net)
        self.session = session(path, threads)

    def __call__(self, pos: torch.Tensor, sample: torch.Tensor | None = None, num_samples: int | None = None) -> NetOutput:
        """One cloud pos (N, 3) float32 (table frame) -> NetOutput (CPU tensors)."""
        nb = self.net.neighbourhoods(pos.cpu(), sample, num_samples)
        flat = [pos.cpu(), *nb.flat()]
        feed = {name: x.numpy().astype(np.float32 if x.is_floating_point() else np.int64, copy=False)
                for name, x in zip(self.inputs, flat)}
        out = [torch.from_numpy(x) for x in self.session.run(None, feed)]
        return ContactGraspNet.output(*out, nb.centres[0])
