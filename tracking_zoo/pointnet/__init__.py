"""PointNet++ building blocks in plain PyTorch (no CUDA extensions).

:mod:`.ops` holds the point operators (farthest point sampling, ball and
cylinder queries, grouping, three-nearest interpolation) with the semantics of
graspnet-baseline's ``pointnet2`` extension; :mod:`.backbone` the SA/FP layers
and graspnet's SA1-SA4 + FP1-FP2 backbone. Both import torch, so this package
file imports nothing.
"""
