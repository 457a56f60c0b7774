"""Hook specifications: the four ways a package extends tracking-zoo.

A plugin package declares an entry point in the group ``tracking_zoo`` that
names a module; the module implements one or more of these hooks with
:data:`tracking_zoo.hookimpl`. Each hook receives a ``register`` callback and
calls it once per plugin class::

    import tracking_zoo as tz

    @tz.hookimpl
    def register_trackers(register):
        register(MyTracker)

Classes are registered, not instances: building one may load weights or start
a simulator, which only happens when an experiment asks for it by name.

Training is declared on the classes, not by a hook of its own: a class of any kind that sets
``TrainConfig`` (a dataclass) and overrides ``train`` (:meth:`tracking_zoo.interfaces.Plugin.train`)
is what ``tz train <kind> FILE`` trains, and a dataset that overrides ``training_sequence`` and
``training_key`` (:class:`tracking_zoo.interfaces.Dataset`) is what training code of another
plugin draws its sequences from. A plugin reaches another plugin only through these interfaces
and the registry (:func:`tracking_zoo.config.build`), never by importing its modules.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from .interfaces import Dataset, Detector, Executor, Tracker

PROJECT = "tracking_zoo"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def register_detectors(register: Callable[[type[Detector]], None]) -> None:
    """Register grasp detector classes.

    :param register:
        Call ``register(cls)`` once per class. ``cls`` must subclass
        :class:`tracking_zoo.Detector`, set ``name`` and a dataclass ``Config``
        with a ``num_grasps: int`` field.

    .. note::
        The registry raises :class:`~tracking_zoo.errors.DuplicatePluginError`,
        naming both distributions, when another package already registered a
        detector under the same ``name``.

    .. note::
        A trainable class sets ``TrainConfig``, the dataclass its experiment's ``train:``
        block is validated against, and overrides the classmethod ``train(config) -> Path``,
        which ``tz train detector FILE`` calls with the composed experiment and which returns
        the checkpoint written. The registry refuses a class with one and not the other.

    Use in plugin modules
    ---------------------
    Any module named by a ``tracking_zoo`` entry point may implement this hook.
    It is called every time the registry collects plugins, so it must not have
    side effects beyond calling ``register``.
    """


@hookspec
def register_trackers(register: Callable[[type[Tracker]], None]) -> None:
    """Register grasp tracker classes.

    :param register:
        Call ``register(cls)`` once per class. ``cls`` must subclass
        :class:`tracking_zoo.Tracker` and set ``name`` and a dataclass ``Config``.

    .. note::
        A tracker never receives ground truth: :meth:`Tracker.reset` and
        :meth:`Tracker.update` get frames and detections only. Thresholds it
        needs are chosen on the ``val`` split.

    .. note::
        A trainable tracker declares ``TrainConfig`` and ``train`` as a detector does
        (:func:`register_detectors`); ``tz train tracker FILE`` calls it. Its training code
        gets sequences with ground truth from a dataset's ``training_sequence`` and
        detections from a detector built by :func:`tracking_zoo.config.build`.

    Use in plugin modules
    ---------------------
    As for :func:`register_detectors`.
    """


@hookspec
def register_executors(register: Callable[[type[Executor]], None]) -> None:
    """Register executor classes (closed-loop grasping back-ends).

    :param register:
        Call ``register(cls)`` once per class. ``cls`` must subclass
        :class:`tracking_zoo.Executor`, set ``name`` and a dataclass ``Config``
        with an ``episodes: int`` field.

    Use in plugin modules
    ---------------------
    As for :func:`register_detectors`.
    """


@hookspec
def register_datasets(register: Callable[[type[Dataset]], None]) -> None:
    """Register dataset classes (sources of sequences with ground truth).

    :param register:
        Call ``register(cls)`` once per class. ``cls`` must subclass
        :class:`tracking_zoo.Dataset` and set ``name`` and a dataclass ``Config``.

    .. note::
        A dataset that can make training data overrides
        ``training_sequence(stream, index) -> TrainingSequence`` (a
        :class:`~tracking_zoo.interfaces.TrainingStream` names the object set, frames, seed
        and stream) and ``training_key(stream) -> dict`` (what identifies that data, for the
        caches training keeps). The defaults raise :class:`~tracking_zoo.errors.PluginError`
        naming the dataset. A training sequence's truth is its own type
        (:class:`~tracking_zoo.interfaces.TrainingTruth`), for losses and labels only.

    Use in plugin modules
    ---------------------
    As for :func:`register_detectors`.
    """
