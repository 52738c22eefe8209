"""Many grasp trials at once: the trial protocol on MuJoCo Warp, in ``nworld`` parallel worlds.

Every world is a copy of one scene (object, context, gripper) with its own TCP pose; all worlds
step together, a few steps at a time (a *chunk*). Between chunks the host reads each world's
state and runs the same protocol as :mod:`grasplens.sim.trial` (close until the fingers stop,
lift on the minimum-jerk profile, hold, shake, judge; :mod:`grasplens.sim.protocol` holds what
the two share). A world whose trial has ended is reset and refilled with the next hypothesis,
so the batch stays full until the hypotheses run out.

What differs from the CPU engine is the numerics (MuJoCo Warp computes in single precision and
solves contacts in parallel), so outcomes agree in the large majority of trials, not bit for
bit; ``bench/warp_agreement.py`` measures how often. Collisions of the open gripper are judged on
the CPU, exactly as there (the pre-filter and MuJoCo's own check): only trials that reach the
dynamics come here. MuJoCo Warp is imported when an engine is made (the optional extra
``grasplens[gpu]``); it runs on a CUDA GPU, or on Warp's CPU device (slowly, for tests).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator
from typing import Any, Generic, TypeVar

import numpy as np

from grasplens.errors import ConfigError, SimulationError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.sim.contacts import (
    ContactArrays,
    FingerContacts,
    finger_contacts_of,
    fingers_sank_through_of,
    trial_views,
)
from grasplens.sim.protocol import (
    CHECK_EVERY,
    DIVERGED_SPEED,
    STOP_SPEED,
    TrialResult,
    closing_measures,
    dropped_result,
    failure_result,
    hold_verdict,
    initial_qpos,
    left_behind,
    missed_result,
    sank_reason,
    shaken_off,
    trial_plan,
)
from grasplens.sim.scene import Scene
from grasplens.sim.warp_import import import_warp, warp_versions

__all__ = ["CPU_NWORLD", "WarpTrials", "default_nworld", "import_warp", "warp_versions"]

CPU_NWORLD = 256  # worlds on Warp's CPU device (2 cores here: 16 trials/s with 64, 35 with 256)
MAX_NWORLD = 32768  # the default's ceiling on a GPU: beyond it a chunk's host work dominates
_IDLE_HEIGHT = 10.0  # m: how far above its start pose an idle world's gripper waits
_MEMORY_SHARE = 0.5  # of the GPU's free memory the default nworld may take
# A trial's phases, per world.
_IDLE, _CLOSE, _LIFT, _HOLD, _SHAKE = range(5)


def _put_model(scene: Scene, nworld: int) -> Any:
    """The scene's model on the Warp device, with one TCP pose per world; a SimulationError
    naming what MuJoCo Warp does not support, before any work."""
    _, mjw = import_warp()
    try:
        model = mjw.put_model(scene.model, batch_sizes={"body_pos": nworld, "body_quat": nworld})
    except NotImplementedError as exc:
        raise SimulationError(
            f"MuJoCo Warp cannot simulate the scene of {scene.context.name!r} with gripper "
            f"{scene.gripper.name!r}: {exc} (use the CPU backend, --backend local)"
        ) from exc
    model.opt.deterministic = int(mjw.DeterminismType.ALL)  # no dependence on thread timing
    model.opt.warn_overflow = 0  # overflows are checked after each chunk, and raised
    return model


def _capacity(scene: Scene) -> tuple[int, int]:
    """(nconmax, njmax) per world: room for every finger geom against a few object contacts."""
    fingers = int((scene.geom_finger >= 0).sum())
    nconmax = max(64, 8 * fingers)
    return nconmax, 4 * nconmax + 64


def _per_world_bytes(scene: Scene, device: Any) -> int:
    """Device memory one more world takes (its state, contacts and constraints)."""
    wp, mjw = import_warp()
    nconmax, njmax = _capacity(scene)
    sizes = []
    for nworld in (1, 2):
        with wp.ScopedDevice(device):
            data = mjw.make_data(scene.model, nworld=nworld, nconmax=nconmax, njmax=njmax)
        sizes.append(_array_bytes(data, wp))
    return max(1, sizes[1] - sizes[0])


def _array_bytes(obj: Any, wp: Any) -> int:
    """Bytes of every Warp array in a (nested) MuJoCo Warp dataclass."""
    total = 0
    for value in vars(obj).values():
        if isinstance(value, wp.array):
            total += value.capacity
        elif hasattr(value, "__dataclass_fields__"):
            total += _array_bytes(value, wp)
    return total


def default_nworld(scene: Scene, device: str | None = None) -> int:
    """Worlds per batch: :data:`CPU_NWORLD` on the CPU; on a GPU a power of two that fills
    half its free memory (at most :data:`MAX_NWORLD`)."""
    wp, _ = import_warp()
    dev = wp.get_device(device)
    if not dev.is_cuda:
        return CPU_NWORLD
    fits = int(_MEMORY_SHARE * dev.free_memory // _per_world_bytes(scene, dev))
    return int(min(MAX_NWORLD, 2 ** max(8, int(math.log2(max(fits, 1))))))


K = TypeVar("K")  # what identifies a hypothesis to the caller


class WarpTrials(Generic[K]):
    """The trials of one (scene, preshape) in ``nworld`` MuJoCo Warp worlds on ``device``
    (a Warp device name: "cpu", "cuda:0"; None: Warp's default, a GPU if there is one).

    :meth:`run` takes hypotheses as they are needed and gives each result when its trial ends.
    """

    def __init__(self, scene: Scene, preshape: str, nworld: int, device: str | None = None):
        if isinstance(nworld, bool) or not isinstance(nworld, int) or nworld < 1:
            raise ConfigError(f"nworld={nworld!r}; expected a whole number of worlds >= 1")
        wp, mjw = import_warp()
        self.scene, self.preshape, self.nworld = scene, preshape, nworld
        self._wp, self._mjw = wp, mjw
        self.device = wp.get_device(device)
        self.plan = trial_plan(scene, preshape)
        self.views = trial_views(scene)
        # Steps per chunk: every phase is a whole number of chunks (the hold need not be a
        # whole number of checks).
        self.chunk = math.gcd(CHECK_EVERY, self.plan.hold_steps) or CHECK_EVERY
        nconmax, njmax = _capacity(scene)
        with wp.ScopedDevice(self.device):
            self.model = _put_model(scene, nworld)
            self.data = mjw.make_data(scene.model, nworld=nworld, nconmax=nconmax, njmax=njmax)
        self._graph: Any = None
        # Overflows that make results wrong; not the solver using all its iterations (CPU
        # MuJoCo stops there too, without a warning).
        kind = mjw.OverflowType
        self._overflows = int(kind.ALL & ~(kind.ITERATIONS | kind.LS_ITERATIONS))
        self._qpos0 = np.asarray(initial_qpos(scene, preshape), dtype=np.float32)
        self._body_pos = self.model.body_pos.numpy()
        self._body_quat = self.model.body_quat.numpy()
        self._ctrl = np.zeros((nworld, scene.model.nu), dtype=np.float32)

    # -- stepping ---------------------------------------------------------------------------

    def _step_chunk(self) -> None:
        """Step every world ``chunk`` times (one CUDA graph on a GPU, captured at first use)."""
        wp, mjw = self._wp, self._mjw
        with wp.ScopedDevice(self.device):
            if not self.device.is_cuda:
                for _ in range(self.chunk):
                    mjw.step(self.model, self.data)
                return
            if self._graph is None:
                with wp.ScopedCapture() as capture:
                    for _ in range(self.chunk):
                        mjw.step(self.model, self.data)
                self._graph = capture.graph
            wp.capture_launch(self._graph)

    def _check_overflow(self) -> None:
        """A SimulationError if any world ran out of room for contacts or constraints (their
        forces would be wrong): the capacities are sized from the scene, so this is a bug."""
        bad = self.data.overflow.numpy() & self._overflows
        if bad.any():
            names = self._mjw.OverflowType(int(np.bitwise_or.reduce(bad))).name
            raise SimulationError(
                f"MuJoCo Warp overflow ({names}) with nconmax={self.data.naconmax // self.nworld}"
                f", njmax={self.data.njmax}: the scene needs more contacts than grasplens "
                "allotted; please report it with the object and gripper"
            )

    def _contacts(self, worlds: list[int], forces: bool) -> dict[int, ContactArrays]:
        """The contacts of ``worlds`` now, per world (normal forces if ``forces``). Only the
        contacts in use are copied from the device."""
        wp, mjw, d = self._wp, self._mjw, self.data
        n = min(int(d.nacon.numpy()[0]), d.naconmax)
        c = d.contact
        world = c.worldid[:n].numpy()
        rows = np.flatnonzero(np.isin(world, worlds))
        rows = rows[np.argsort(world[rows], kind="stable")]  # grouped by world, in order
        geom = c.geom[:n].numpy()[rows].astype(int)
        dist = c.dist[:n].numpy()[rows].astype(float)
        pos = c.pos[:n].numpy()[rows].astype(float)
        normal = c.frame[:n].numpy()[rows, 0, :].astype(float)
        force = np.zeros(len(rows))
        if forces and len(rows):
            with wp.ScopedDevice(self.device):
                ids = wp.array(rows.astype(np.int32), dtype=int)
                out = wp.zeros(len(rows), dtype=wp.spatial_vector)
                mjw.contact_force(self.model, d, ids, False, out)
            force = out.numpy()[:, 0].astype(float)
        bounds = (
            np.searchsorted(world[rows], worlds, side="left"),
            np.searchsorted(world[rows], worlds, side="right"),
        )
        return {
            w: ContactArrays(geom[a:b], dist[a:b], pos[a:b], normal[a:b], force[a:b])
            for w, a, b in zip(worlds, bounds[0].tolist(), bounds[1].tolist(), strict=True)
        }

    # -- the protocol -----------------------------------------------------------------------

    def run(
        self, hypotheses: Iterable[tuple[K, np.ndarray, np.ndarray]]
    ) -> Iterator[tuple[K, TrialResult]]:
        """Simulate ``hypotheses`` = (key, TCP position (3,) m, quaternion (4,) wxyz, world
        frame) and yield (key, result) as each trial ends, in the order they end.

        Every hypothesis must have passed the open-gripper collision check. Hypotheses are taken
        from the iterable only as worlds become free.
        """
        pending = iter(hypotheses)
        n = self.nworld
        self._phase = np.full(n, _IDLE, dtype=np.int8)
        self._phase_steps = np.zeros(n, dtype=np.int64)
        self._keys: list[Any] = [None] * n
        self._wall = np.zeros(n)
        self._rel0 = np.zeros((n, 3))
        # After closing, per world: its finger contacts and what was measured.
        self._closed: dict[int, tuple[FingerContacts, dict[str, Any]]] = {}
        self._close_steps = np.zeros(n, dtype=np.int64)
        self._fill(list(range(n)), pending)
        while (self._phase != _IDLE).any():
            start = time.perf_counter()
            self._set_ctrl()
            self._step_chunk()
            state = self._read()
            active = np.flatnonzero(self._phase != _IDLE)
            self._check_overflow()
            self._phase_steps[active] += self.chunk
            ended = self._advance(active, state)
            # A trial's wall time: its share of each chunk it took part in, checks included.
            self._wall[active] += (time.perf_counter() - start) / len(active)
            for w, result in ended:
                result.wall_time = float(self._wall[w])
                self._closed.pop(w, None)
                yield self._keys[w], result
            if ended:
                self._fill([w for w, _ in ended], pending)

    def _read(self) -> dict[str, np.ndarray]:
        """What the protocol reads of every world after a chunk (only the bodies it needs)."""
        d, tcp = self.data, self.scene.tcp_body
        return {
            "qpos": d.qpos.numpy().astype(float),
            "qvel": d.qvel.numpy().astype(float),
            "xpos": d.xpos[:, tcp].numpy().astype(float),
            "xmat": d.xmat[:, tcp].numpy().astype(float),
        }

    def _set_ctrl(self) -> None:
        """Each world's controls for the next chunk, from its phase."""
        scene, plan, ctrl = self.scene, self.plan, self._ctrl
        phase, chunk_index = self._phase, self._phase_steps // CHECK_EVERY
        ctrl[:, scene.lift_actuator] = 0.0
        lifting = np.flatnonzero(phase == _LIFT)
        ctrl[lifting, scene.lift_actuator] = plan.lift_speeds[chunk_index[lifting]]
        shaking = np.flatnonzero(phase == _SHAKE)
        ctrl[shaking, scene.lift_actuator] = plan.shake_speeds[chunk_index[shaking]]
        self.data.ctrl.assign(ctrl)

    def _fill(self, worlds: list[int], pending: Iterator[Any]) -> None:
        """Reset ``worlds`` and start the next hypotheses in them. A world left without one
        idles: the object in its start pose, the open gripper far above it (no contacts)."""
        wp, mjw, scene = self._wp, self._mjw, self.scene
        reset = np.zeros(self.nworld, dtype=bool)
        reset[worlds] = True
        with wp.ScopedDevice(self.device):
            mjw.reset_data(self.model, self.data, reset=wp.array(reset, dtype=bool))
        qpos = self.data.qpos.numpy()
        tcp = scene.tcp_body
        for w in worlds:
            item = next(pending, None)
            self._phase_steps[w] = 0
            self._wall[w] = 0.0
            qpos[w] = self._qpos0
            self._ctrl[w] = 0.0
            if item is None:
                self._phase[w] = _IDLE
                self._body_pos[w, tcp] = scene.model.body_pos[tcp] + (0.0, 0.0, _IDLE_HEIGHT)
                continue
            self._phase[w] = _CLOSE
            self._keys[w], pos, quat = item
            self._body_pos[w, tcp] = pos
            self._body_quat[w, tcp] = quat
            self._ctrl[w, scene.actuators] = self.plan.close_ctrl
        self.data.qpos.assign(qpos)
        self.model.body_pos.assign(self._body_pos)
        self.model.body_quat.assign(self._body_quat)

    def _advance(self, active: np.ndarray, s: dict[str, np.ndarray]) -> list[tuple[int, Any]]:
        """Run the protocol's checks on the worlds that reached one; the trials that ended."""
        scene, plan, opts = self.scene, self.plan, self.scene.options
        phase, steps = self._phase, self._phase_steps
        at_check = np.where(
            phase[active] == _HOLD,
            steps[active] == plan.hold_steps,  # the hold is checked at its end only
            steps[active] % CHECK_EVERY == 0,
        )
        checked = active[at_check]
        # The speed check of every chunk (and the physics check at the end of the hold).
        speed = np.abs(s["qvel"][checked])
        finite = np.isfinite(s["qpos"][checked]).all(axis=1) & np.isfinite(speed).all(axis=1)
        top = np.where(finite, speed.max(axis=1, initial=0.0), np.inf)
        bad = ~finite | (top > DIVERGED_SPEED)
        ended: list[tuple[int, TrialResult]] = [
            (w, self._failure(w, _failure_reason(fastest)))
            for w, fastest in zip(checked[bad].tolist(), top[bad].tolist(), strict=True)
        ]
        ok = checked[~bad]
        rel = self._object_in_tcp(s)
        # Closing ends once the fingers have stopped (after the minimum time), or at its limit.
        closing = ok[phase[ok] == _CLOSE]
        fingers = np.abs(s["qvel"][closing][:, scene.joint_dof]).max(axis=1, initial=0.0)
        done = (steps[closing] >= plan.max_close) | (
            (steps[closing] >= plan.min_close) & (fingers < STOP_SPEED)
        )
        stopped = closing[done].tolist()
        if stopped:  # their contacts with normal forces, and the centres of mass (Q2)
            contacts = self._contacts(stopped, forces=True)
            s["xipos"] = self.data.xipos[:, scene.object_body].numpy().astype(float)
        for w in stopped:
            result = self._end_close(w, contacts[w], s, rel[w])
            if result is not None:
                ended.append((w, result))
        # The lift and the shake watch the object every check; the hold ends at its length.
        drift = np.linalg.norm(rel - self._rel0, axis=1)
        judge: list[int] = []
        for kind, speeds, limit, reason in (
            (_LIFT, plan.lift_speeds, 2 * opts.drop_tolerance, left_behind),
            (_SHAKE, plan.shake_speeds, opts.drop_tolerance, shaken_off),
        ):
            moving = ok[phase[ok] == kind]
            for w in moving[drift[moving] > limit].tolist():
                result = dropped_result(
                    reason(float(drift[w])), self._sim_time(w), self._total_steps(w),
                    float(drift[w]), self._closed[w][1],
                )  # fmt: skip
                ended.append((w, result))
            for w in moving[
                (drift[moving] <= limit) & (steps[moving] == len(speeds) * CHECK_EVERY)
            ]:
                if kind == _LIFT and plan.hold_steps:
                    self._enter(int(w), _HOLD)
                elif kind == _LIFT and len(plan.shake_speeds):
                    self._enter(int(w), _SHAKE)
                else:
                    judge.append(int(w))
        held = ok[(phase[ok] == _HOLD) & (steps[ok] == plan.hold_steps)]
        for w in held.tolist():
            if len(plan.shake_speeds):
                self._enter(w, _SHAKE)
            else:
                judge.append(w)
        if judge:
            touching = self._contacts(judge, forces=False)
            for w in judge:
                ended.append((w, self._judge(w, touching[w], s, rel[w])))
        return ended

    def _enter(self, w: int, phase: int) -> None:
        self._phase[w] = phase
        self._phase_steps[w] = 0

    def _total_steps(self, w: int) -> int:
        """Steps world ``w`` has taken since its reset."""
        plan, phase = self.plan, self._phase[w]
        if phase == _CLOSE:
            return int(self._phase_steps[w])
        before = int(self._close_steps[w])
        if phase in (_HOLD, _SHAKE):
            before += len(plan.lift_speeds) * CHECK_EVERY
        if phase == _SHAKE:
            before += plan.hold_steps
        return before + int(self._phase_steps[w])

    def _sim_time(self, w: int) -> float:
        """Seconds since world ``w``'s reset (counted in double precision: Warp's clock is
        single)."""
        return self._total_steps(w) * self.scene.options.timestep

    def _object_in_tcp(self, s: dict[str, np.ndarray]) -> np.ndarray:
        """(nworld, 3): each world's object centre of mass in its TCP frame (m)."""
        oq = self.scene.object_qpos
        diff = s["qpos"][:, oq : oq + 3] - s["xpos"]
        return np.einsum("wi,wij->wj", diff, s["xmat"].reshape(-1, 3, 3))

    def _object_pose(self, w: int, s: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """World ``w``'s object frame: position (3,) and rotation matrix (3, 3)."""
        oq = self.scene.object_qpos
        q = s["qpos"][w, oq : oq + 7]
        rot = quat_to_matrix(q[3:] / np.linalg.norm(q[3:]))
        return q[:3] - rot @ self.scene.com_obj, rot

    def _failure(self, w: int, reason: str) -> TrialResult:
        return failure_result(self.scene, reason, self._sim_time(w))

    def _end_close(
        self, w: int, contacts: ContactArrays, s: dict[str, np.ndarray], rel: np.ndarray
    ) -> TrialResult | None:
        """Closing has ended in world ``w``: measure as the CPU engine does, and start the
        lift (None) or end the trial (its result)."""
        scene, plan, v = self.scene, self.plan, self.views
        steps = int(self._phase_steps[w])
        sank = fingers_sank_through_of(v, contacts)
        if sank is not None:
            return self._failure(w, sank_reason(sank))
        oq = scene.object_qpos
        disp_close = float(np.linalg.norm(s["qpos"][w, oq : oq + 3] - self._qpos0[oq : oq + 3]))
        pos_now, rot_now = self._object_pose(w, s)
        touching = finger_contacts_of(v, contacts, pos_now, rot_now)
        opening = scene.gripper.opening(s["qpos"][w, scene.joint_qpos])
        measured = closing_measures(
            scene, plan, touching, pos_now, rot_now, opening, disp_close, s["xipos"][w]
        )
        if len(touching.finger) == 0:
            return missed_result(measured, self._sim_time(w), steps)
        self._closed[w] = (touching, measured)
        self._close_steps[w] = steps
        self._rel0[w] = rel
        self._enter(w, _LIFT)
        return None

    def _judge(
        self, w: int, contacts: ContactArrays, s: dict[str, np.ndarray], rel: np.ndarray
    ) -> TrialResult:
        """The verdict of world ``w`` after its hold (and shake)."""
        closed, measured = self._closed[w]
        pos_now, rot_now = self._object_pose(w, s)
        held = finger_contacts_of(self.views, contacts, pos_now, rot_now).finger
        disp_lift = float(np.linalg.norm(rel - self._rel0[w]))
        plan = self.plan
        return hold_verdict(
            self.scene, plan, closed, held, disp_lift, measured, self._sim_time(w),
            self._total_steps(w),
        )  # fmt: skip


def _failure_reason(fastest: float) -> str:
    """The sim_failure reason of a world whose fastest joint moves at ``fastest`` (inf: NaN)."""
    if not math.isfinite(fastest):
        return "NaN or infinite state"
    return f"diverged: speed {fastest:.3g} > {DIVERGED_SPEED}"
