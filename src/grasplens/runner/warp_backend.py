"""The warp backend: a run's trials in thousands of parallel MuJoCo Warp worlds, on one GPU.

The batches are the local backend's; each is sampled and pre-filtered on the CPU exactly as
there (:func:`grasplens.sim.batch.screen`, then MuJoCo's own check of the open gripper), so
collision outcomes are the same bit for bit. The trials that reach the dynamics go to one
:class:`grasplens.sim.warp_trials.WarpTrials` per (object, context, preshape), which keeps its
worlds full by taking hypotheses from the next batches as worlds free up. A batch's rows are
returned once all its trials have ended; this process writes them, with the same writer, lock
and resume as every backend.

MuJoCo Warp's numerics are not CPU MuJoCo's, so a database records its engine
(``"physics": "mujoco_warp"`` in run.json's configuration) and is resumed only with the same
engine; ``bench/warp_agreement.py`` measures how often the two agree.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from itertools import groupby
from typing import cast

import numpy as np
import pyarrow as pa

from grasplens.errors import ConfigError
from grasplens.runner.plan import RunPlan
from grasplens.runner.worker import prepare
from grasplens.sim.batch import BatchTask, Screened, screen, trial_table
from grasplens.sim.protocol import TrialResult, collision_result
from grasplens.sim.scene import Scene
from grasplens.sim.trial import open_gripper_collision
from grasplens.sim.warp_import import import_warp, warp_versions
from grasplens.sim.warp_trials import WarpTrials, default_nworld

__all__ = ["PHYSICS", "WarpBackend"]

PHYSICS = "mujoco_warp"  # run.json's configuration records it: resumed only by this engine


@dataclass
class _Open:
    """A batch whose trials are under way: its hypotheses, results so far, trials left."""

    task: BatchTask
    screened: Screened
    results: list[TrialResult | None]
    left: int


class WarpBackend:
    """Runs a run's batches on MuJoCo Warp; pass an instance as
    ``simulate(..., execute_tasks=...)`` (``backend="warp"`` makes one with the defaults).

    nworld : parallel worlds; None: from the device (:func:`grasplens.sim.warp_trials.
        default_nworld`: 256 on the CPU, enough to fill half a GPU's free memory there).
    device : a Warp device ("cuda:0", "cpu"); None: Warp's default, the first GPU if any.
    """

    physics = PHYSICS

    def __init__(self, nworld: int | None = None, device: str | None = None) -> None:
        if nworld is not None and (
            isinstance(nworld, bool) or not isinstance(nworld, int) or nworld < 1
        ):
            raise ConfigError(f"--nworld {nworld!r}; expected a whole number of worlds >= 1")
        wp, _ = import_warp()
        try:
            self.device = str(wp.get_device(device))
        except (RuntimeError, ValueError) as exc:
            names = ", ".join(str(d) for d in wp.get_devices())
            raise ConfigError(f"--device {device!r}: {exc}; this machine has {names}") from exc
        self.nworld = nworld
        versions = warp_versions()
        #: run.json's "backends" records it.
        self.name = (
            f"warp (mujoco_warp {versions['mujoco_warp']}, warp {versions['warp']}, {self.device})"
        )

    def __call__(
        self, plan: RunPlan, tasks: Iterable[BatchTask], workers: int
    ) -> Iterator[pa.Table]:
        """Each batch's rows as its trials end (batches of one scene and preshape at a time)."""
        for (index, context, preshape), group in groupby(
            tasks, key=lambda t: (t.object_index, t.context, t.preshape)
        ):
            yield from self._run_group(plan, index, context, preshape, group)

    def _run_group(
        self,
        plan: RunPlan,
        index: int,
        context: str,
        preshape: str,
        tasks: Iterable[BatchTask],
    ) -> Iterator[pa.Table]:
        scene = prepare(plan, index, context)
        nworld = self.nworld or default_nworld(scene, self.device)
        engine: WarpTrials[tuple[int, int]] = WarpTrials(scene, preshape, nworld, self.device)
        under_way: dict[int, _Open] = {}
        ready: list[int] = []

        def hypotheses() -> Iterator[tuple[tuple[int, int], np.ndarray, np.ndarray]]:
            for number, task in enumerate(tasks):
                batch = _start(plan, scene, task)
                under_way[number] = batch
                if batch.left == 0:
                    ready.append(number)
                for i, result in enumerate(batch.results):
                    if result is None:
                        yield (number, i), batch.screened.pos_world[i], batch.screened.quat_world[i]

        def finished() -> Iterator[pa.Table]:
            while ready:
                batch = under_way.pop(ready.pop())
                obj = plan.objects[batch.task.object_index]
                yield trial_table(
                    scene, obj.name, preshape, plan.config.seed, batch.screened.hypotheses,
                    cast(list[TrialResult], batch.results),  # every result is in
                )  # fmt: skip

        for (number, i), result in engine.run(hypotheses()):
            batch = under_way[number]
            batch.results[i] = result
            batch.left -= 1
            if batch.left == 0:
                ready.append(number)
            yield from finished()
        yield from finished()


def _start(plan: RunPlan, scene: Scene, task: BatchTask) -> _Open:
    """Sample and pre-filter a batch, and judge its open-gripper collisions with CPU MuJoCo:
    what is left (None results) goes to the worlds."""
    obj = plan.objects[task.object_index]
    screened = screen(
        scene, obj.surface, task.preshape, plan.config.seed, np.array(task.ids),
        plan.make_sampler(scene.pose_world_obj),
    )  # fmt: skip
    results = list(screened.results)
    left = 0
    for i, result in enumerate(results):
        if result is not None:
            continue
        start = time.perf_counter()
        collision = open_gripper_collision(
            scene, screened.pos_world[i], screened.quat_world[i], task.preshape
        )
        if collision is None:
            left += 1
            continue
        rejected = results[i] = collision_result(collision)
        rejected.wall_time = time.perf_counter() - start
    return _Open(task, screened, results, left)
