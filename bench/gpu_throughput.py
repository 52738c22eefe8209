"""Throughput of the warp backend: non-colliding trials/s against nworld, next to its ceilings.

For the built-in mug with the parallel jaw (``--context``, default free_float) it builds a pool
of non-colliding hypotheses (sampled and checked on the CPU, not timed; the trials cycle
through it) and reports, for each nworld:

- trials/s: ``WarpTrials.run`` over ``--trials-per-world`` x nworld trials (the worlds are
  refilled as trials end, and the last ones finish while the others idle, as in a real run),
  after an untimed warm-up run that compiles Warp's kernels and captures the CUDA graph;
- the ratio to the CPU engine's trials/s on one core (the same trials, ``run_trial_world``),
  measured in the same process: what one GPU is worth in CPU cores;
- MuJoCo Warp's raw world-steps/s on the same worlds (every world mid-trial, nothing but
  ``mjw.step`` between the timer's reads, one CUDA graph per chunk as the engine launches it),
  and the ceiling it gives, raw world-steps/s / mean steps per trial: the share of it reached
  is what the protocol's host work (reading states, contacts and metrics between chunks)
  costs;
- host ms/trial: the wall time outside stepping and reading the states back (the protocol's
  checks, contacts, Q1-Q3, resets and refills), per trial: 1000 / it bounds trials/s whatever
  the device;
- the device memory in use with the engine built (a GPU's memory pool; "-" on the CPU).

nworld doubles from ``--nworld`` (default 256 on a GPU) until trials/s grows by less than 5 %
or the time budget is spent. The table is printed as it grows; a last line gives the best.
On a machine without a GPU it runs on Warp's CPU device (``--device cpu --nworld 8 16``) to
check the script end to end; those figures say nothing about a GPU.

    python bench/gpu_throughput.py                          # GPU: 256, 512, ... worlds
    python bench/gpu_throughput.py --device cpu --nworld 8 16 --trials-per-world 2
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from grasplens.runner import RunConfig
from grasplens.sim.batch import screen
from grasplens.sim.trial import open_gripper_collision, run_trial_world
from grasplens.sim.warp_trials import WarpTrials, import_warp, warp_versions

GROWTH = 1.05  # stop doubling nworld once trials/s grows by less than this factor


def hypothesis_pool(context: str, size: int, seed: int = 0):
    """(scene, preshape, [(id, pos, quat)]) with ``size`` non-colliding hypotheses (fewer if
    100 x size samples do not give them)."""
    plan = RunConfig(objects=("mug",), contexts=(context,)).resolve()
    scene = plan.build_scene(0, plan.contexts[0].name)
    preshape, obj = plan.preshapes[0], plan.objects[0]
    sampler = plan.make_sampler(scene.pose_world_obj)
    pool: list[tuple[int, np.ndarray, np.ndarray]] = []
    start, block = 0, 4096
    while len(pool) < size and start < 100 * size:
        ids = np.arange(start, start + block)
        s = screen(scene, obj.surface, preshape, seed, ids, sampler)
        for i, rejected in enumerate(s.results):
            pos, quat = s.pos_world[i], s.quat_world[i]
            if rejected is None and open_gripper_collision(scene, pos, quat, preshape) is None:
                pool.append((int(ids[i]), pos, quat))
        start += block
    return scene, preshape, pool[:size]


def cpu_trials_per_second(scene, preshape, pool, n: int) -> tuple[float, float]:
    """(trials/s of the CPU engine on one core, mean steps per trial) over ``n`` pool trials."""
    chosen = pool[:n]
    start = time.perf_counter()
    steps = [run_trial_world(scene, pos, quat, preshape).steps for _, pos, quat in chosen]
    return len(chosen) / (time.perf_counter() - start), statistics.fmean(steps)


def raw_world_steps_per_second(engine: WarpTrials, pool, chunks: int) -> float:
    """MuJoCo Warp's world-steps/s with every world mid-trial: fill the worlds, close for a
    few chunks, then time ``chunks`` chunks of nothing but stepping."""
    wp, _ = import_warp()
    trials = engine.run(_cycle(pool, engine.nworld))
    next(trials, None)  # stops inside the run: every world holds a trial under way
    engine._step_chunk()
    wp.synchronize_device(engine.device)
    start = time.perf_counter()
    for _ in range(chunks):
        engine._step_chunk()
    wp.synchronize_device(engine.device)
    elapsed = time.perf_counter() - start
    trials.close()
    return chunks * engine.chunk * engine.nworld / elapsed


def timed_run(engine: WarpTrials, trials) -> tuple[float, float]:
    """(trials/s, host seconds per trial) of one run: the host time is the wall time outside
    stepping and reading the states back (on a GPU the read waits for the steps)."""
    device_time = 0.0
    step, read = engine._step_chunk, engine._read

    def timed(function):
        def call():
            nonlocal device_time
            start = time.perf_counter()
            result = function()
            device_time += time.perf_counter() - start
            return result

        return call

    engine._step_chunk, engine._read = timed(step), timed(read)
    start = time.perf_counter()
    done = sum(1 for _ in engine.run(trials))
    elapsed = time.perf_counter() - start
    del engine._step_chunk, engine._read  # back to the class's methods
    return done / elapsed, (elapsed - device_time) / done


def _cycle(pool, n: int):
    return [(k, pool[k % len(pool)][1], pool[k % len(pool)][2]) for k in range(n)]


def memory_in_use(device) -> str:
    wp, _ = import_warp()
    if not device.is_cuda or not wp.is_mempool_enabled(device):
        return "-"
    return f"{wp.get_mempool_used_mem_current(device) / 2**20:.0f} MiB"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default=None, help="Warp device (default: Warp's, a GPU)")
    parser.add_argument(
        "--nworld",
        type=int,
        nargs="+",
        default=None,
        help="nworld values (default: 256 doubling until it stops growing)",
    )
    parser.add_argument("--context", default="free_float")
    parser.add_argument("--trials-per-world", type=int, default=4)
    parser.add_argument("--pool", type=int, default=4096, help="distinct hypotheses to cycle")
    parser.add_argument("--cpu-trials", type=int, default=200)
    parser.add_argument("--raw-chunks", type=int, default=20)
    parser.add_argument("--budget", type=float, default=240.0, help="seconds for the sweep")
    args = parser.parse_args()  # fmt: skip

    wp, _ = import_warp()
    device = wp.get_device(args.device)
    versions = warp_versions()
    print(f"MuJoCo Warp {versions['mujoco_warp']}, Warp {versions['warp']}, device {device}"
          f" ({device.name})")  # fmt: skip
    scene, preshape, pool = hypothesis_pool(args.context, args.pool)
    cpu_rate, steps = cpu_trials_per_second(scene, preshape, pool, args.cpu_trials)
    print(
        f"mug, parallel jaw, {args.context}: {len(pool)} non-colliding hypotheses in the pool,"
        f" {steps:.0f} steps per trial (mean); CPU engine {cpu_rate:.0f} trials/s on one core"
    )
    print()
    header = (f"{'nworld':>7} {'trials/s':>10} {'x CPU core':>10} {'raw wsteps/s':>13} "
              f"{'ceiling/s':>10} {'of ceiling':>10} {'host ms/trial':>13} "
              f"{'memory':>10}")  # fmt: skip
    print(header)
    print("-" * len(header))
    sizes = args.nworld or [256 * 2**k for k in range(10)]
    started, best, previous = time.perf_counter(), (0.0, 0), 0.0
    for nworld in sizes:
        engine = WarpTrials(scene, preshape, nworld, str(device))
        list(engine.run(_cycle(pool, nworld)))  # warm-up: kernels, graph capture
        rate, host = timed_run(engine, _cycle(pool, args.trials_per_world * nworld))
        raw = raw_world_steps_per_second(engine, pool, args.raw_chunks)
        ceiling = raw / steps
        print(f"{nworld:>7} {rate:>10.0f} {rate / cpu_rate:>10.2f} {raw:>13.0f} "
              f"{ceiling:>10.0f} {rate / ceiling:>10.2f} {1000 * host:>13.3f} "
              f"{memory_in_use(device):>10}",
              flush=True)  # fmt: skip
        best = max(best, (rate, nworld))
        del engine
        out_of_time = time.perf_counter() - started > args.budget
        if args.nworld is None and (rate < GROWTH * previous or out_of_time):
            break
        previous = rate
    print()
    print(
        f"best: {best[0]:.0f} non-colliding trials/s at nworld {best[1]} on {device}, "
        f"{best[0] / cpu_rate:.1f}x one CPU core of this machine"
    )


if __name__ == "__main__":
    main()
