"""The Ray backend of sweeps: one Ray task per run, each reserving ``sweep.num_cpus``.

With ``sweep.address`` (or ``RAY_ADDRESS``) the sweep joins that cluster; every
machine of it must see the sweep folder and ``TRACKING_ZOO_DATA`` at the same
paths (a shared filesystem) and have tracking-zoo installed. Otherwise it starts
a local cluster bound to 127.0.0.1 with the dashboard off, and stops it at the
end. The detection caches are filled first (one task per distinct cache), then
the runs fan out; results come back as they finish, so ``sweep.fail_fast`` can
cancel the rest at the first failure.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError
from ..progress import status
from .sweep_tasks import detection_jobs, failure_reason, fill_detections, run_unit, write_error

LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


@contextmanager
def _loopback() -> Iterator[None]:
    """Ray on 127.0.0.1: while this is active, Ray takes a loopback node address as given.

    ``_node_ip_address`` alone is not enough: Ray replaces a loopback address by the
    machine's own unless its cluster mode is off (``ray_constants.ENABLE_RAY_CLUSTER``, which
    ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` sets in the processes a starting cluster spawns).
    """
    from ray._private import ray_constants

    saved, saved_env = ray_constants.ENABLE_RAY_CLUSTER, os.environ.get(LOOPBACK_ENV)
    ray_constants.ENABLE_RAY_CLUSTER = False
    os.environ[LOOPBACK_ENV] = "0"
    try:
        yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = saved
        if saved_env is None:
            os.environ.pop(LOOPBACK_ENV, None)
        else:
            os.environ[LOOPBACK_ENV] = saved_env


def start_local_cluster(kwargs: dict) -> None:
    """Start a local cluster whose every server listens on 127.0.0.1 only (``kwargs``: more
    ``ray.init`` arguments); ConfigError if Ray binds elsewhere."""
    import ray

    with _loopback():
        ray.init(_node_ip_address="127.0.0.1", **kwargs)
    gcs = ray.get_runtime_context().gcs_address
    if not gcs.startswith("127.0.0.1:"):
        ray.shutdown()
        raise ConfigError(f"sweep.backend=ray: the local Ray cluster did not bind to 127.0.0.1 (it chose {gcs}); "
                          "not running jobs on a cluster others can reach")


def connect(address: str | None) -> bool:
    """Connect to ``address`` / ``RAY_ADDRESS``, else start a local cluster (127.0.0.1, no dashboard).

    Returns whether this call started Ray (and so should shut it down). An already
    connected process (``ray.is_initialized()``) is reused as it is. A loopback address
    (``127.0.0.1:port``, ``localhost:port``: a cluster started as this module starts one)
    is joined as a loopback node.
    """
    address = address or os.environ.get("RAY_ADDRESS") or None
    import ray

    if ray.is_initialized():
        return False
    kwargs = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
    try:
        if not address:
            start_local_cluster(kwargs)
        elif address.rsplit(":", 1)[0] in ("127.0.0.1", "localhost"):
            with _loopback():
                ray.init(address=address, _node_ip_address="127.0.0.1", **kwargs)
        else:
            ray.init(address=address, **kwargs)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = f"the Ray cluster at {address}" if address else "a local Ray cluster"
        raise ConfigError(f"sweep.backend=ray: cannot connect to {where}: {str(exc).splitlines()[0]}") from None
    return True


def run_ray(todo: list, folder: Path, settings, env: dict[str, str]) -> list[dict]:
    """Run ``todo`` (sweep runs) as Ray tasks; returns their results (failed ones included)."""
    import ray

    started = connect(settings.address)
    cwd = os.getcwd()
    try:
        detect = ray.remote(fill_detections).options(num_cpus=settings.num_cpus, max_retries=0)
        jobs = detection_jobs(todo)
        if jobs:
            status(f"sweep: filling {len(jobs)} detection cache(s) on Ray")
            for res in ray.get([detect.remote(cfg, split, env, cwd) for cfg, split in jobs]):
                if res["status"] != "ok":
                    status(f"detections on {res['split']} failed: {res['reason']}")
        task = ray.remote(run_unit).options(num_cpus=settings.num_cpus, max_retries=0)
        pending = {task.remote(r.config, str(r.folder), r.id, r.name, str(folder), env, cwd): r for r in todo}
        status(f"sweep: {len(pending)} run(s) on Ray ({ray.cluster_resources().get('CPU', 0):.0f} CPUs)")
        results = []
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            run = pending.pop(ref)
            try:
                res = ray.get(ref)
            except ray.exceptions.RayError as exc:  # the worker died (killed, out of memory)
                res = {"name": run.name, "status": "failed", "reason": failure_reason(exc)}
                run.folder.mkdir(parents=True, exist_ok=True)
                write_error(run.folder, res["reason"], str(exc))
            results.append(res)
            status(f"sweep: {run.name} {res['status']}" + (f": {res['reason']}" if res["reason"] else ""))
            if res["status"] == "failed" and settings.fail_fast:
                for other in pending:
                    ray.cancel(other, force=True)
                break
        return results
    finally:
        if started:
            ray.shutdown()
