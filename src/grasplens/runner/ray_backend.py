"""The Ray backend: the same batches as the local pool, run as Ray tasks on a cluster.

Each batch is one task running :func:`grasplens.runner.worker.execute`, so results are
identical to the local backend. A task whose worker dies is retried by Ray; the driver receives
each batch's table once and is the only writer, so nothing is lost or duplicated. Ray is an
optional extra (``pip install grasplens[ray]``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from itertools import islice
from types import ModuleType

import pyarrow as pa

from grasplens.errors import ConfigError, GraspLensError
from grasplens.runner.plan import RunPlan
from grasplens.runner.worker import execute
from grasplens.sim.batch import BatchTask

__all__ = ["RayBackend", "import_ray"]

TASK_RETRIES = 3  # attempts after a worker dies (node loss, OOM kill, segfault)
IN_FLIGHT_PER_CPU = 2  # tasks submitted ahead per cluster CPU: busy CPUs, bounded driver memory


def import_ray() -> ModuleType:
    """The ray module, or a clear error saying how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(
            "the Ray backend needs the 'ray' package, which is not installed; "
            "install it with: pip install 'grasplens[ray]'"
        ) from exc
    return ray


class RayBackend:
    """Runs batches as Ray tasks; pass an instance as ``simulate(..., execute_tasks=...)``.

    address : a running cluster ("auto", "ray://host:10001", ...); None starts a local Ray
        instance with ``workers`` CPUs (and shuts it down afterwards).
    execute : the function a task runs (tests substitute one that dies once).

    A task whose worker dies is retried ``retries`` times; a task that raises stops the run with
    its exception, as with the local backend.
    """

    name = "ray"  # as run.json's "backends" records it

    def __init__(
        self,
        address: str | None = None,
        *,
        execute: Callable[[RunPlan, BatchTask], pa.Table] = execute,
        retries: int = TASK_RETRIES,
    ) -> None:
        self.address = address
        self.execute = execute
        self.retries = retries

    def __call__(
        self, plan: RunPlan, tasks: Iterable[BatchTask], workers: int
    ) -> Iterator[pa.Table]:
        ray = import_ray()
        started_here = not ray.is_initialized()
        if started_here:
            self._init(ray, workers)
        try:
            remote = ray.remote(max_retries=self.retries, num_cpus=1)(self.execute)
            plan_ref = ray.put(plan)  # sent to the cluster once, not with every task
            cpus = int(ray.cluster_resources().get("CPU", workers)) or workers
            tasks = iter(tasks)
            pending = [remote.remote(plan_ref, t) for t in islice(tasks, IN_FLIGHT_PER_CPU * cpus)]
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for task in islice(tasks, 1):
                    pending.append(remote.remote(plan_ref, task))
                try:
                    yield ray.get(done[0])
                except ray.exceptions.RayTaskError as exc:
                    # The task's own code raised: Ray does not retry that. Stop the run with the
                    # task's exception, as the local pool does (not Ray's coloured traceback).
                    raise exc.cause from exc
                except ray.exceptions.RayError as exc:
                    raise GraspLensError(
                        f"a Ray task failed after {self.retries} retries: {exc}"
                    ) from exc
        finally:
            if started_here:
                ray.shutdown()

    def _init(self, ray: ModuleType, workers: int) -> None:
        if self.address is None:
            # A local instance needs no authentication and no dashboard (offline machines).
            os.environ.setdefault("RAY_AUTH_MODE", "disabled")
            kwargs: dict[str, int | str] = {"num_cpus": workers}
        else:
            kwargs = {"address": self.address}
        try:
            ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
        except Exception as exc:  # ConnectionError, ValueError, RuntimeError from Ray
            where, expected = "a local instance", ""
            if self.address is not None:
                where = self.address
                expected = (
                    "; expected a running cluster's address: auto, host:port or ray://host:port"
                )
            raise GraspLensError(f"cannot start Ray on {where}: {exc}{expected}") from exc
