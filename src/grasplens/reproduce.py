"""Seed 001's experiment rerun here, its Tables 2-4 laid out beside the paper's own numbers.

:func:`reproduce_seed001` runs the paper's protocol (§5-6) on the objects a user names as the
paper's ``corny``, ``cup`` and ``tomato``: every object with the parallel jaw (the PG 70, preshape
``c0``) and with the SDH-2-like hand in its four preshapes (``cpar``, ``cparsmall``, ``cball``,
``ccyl``), the same hypotheses (seed 001 eq. 2, object frame) free-floating and on a table in
two stable poses, ``side`` and ``upright``. It simulates through :func:`grasplens.runner.simulate`
(one database per object and gripper, ``OUT/<object>-<gripper>``, so a rerun resumes and skips
what is stored), builds our Tables 2-4 with :func:`grasplens.analysis.transfer_tables` and joins
them cell by cell with the paper's (:mod:`grasplens.analysis.paper_seed001`), and writes
``OUT/seed001.json`` and ``OUT/report.html``. Not for new analyses (see :mod:`grasplens.analysis`).

How the two table poses are chosen (the paper shows them in Fig. 6 but gives no rule): among the
stable poses a ``table:K`` context can name (the 8 most probable), **upright** is the most
probable pose whose object +z axis is within :data:`AXIS_TOLERANCE` degrees of world +z (the
object stands on its base: the cereal box on its small end, the can on its bottom, the cup on
its foot), and **side** is the most probable pose whose object z axis is within
:data:`AXIS_TOLERANCE` degrees of horizontal (lying on its side: the box on its largest face,
the can on its curved side, the cup on its wall). This needs meshes whose +z is the object's
up, as for the built-ins (cylinder and mug stand along +z) and the YCB models. When no pose is
within the tolerance (a sphere), the pose nearest to it is taken and marked ``nearest``; when
both labels choose the same pose, both are that one context. The choice is printed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grasplens._files import write_atomic
from grasplens.analysis import paper_seed001 as paper
from grasplens.errors import ConfigError, GraspLensError
from grasplens.runner import RunConfig, simulate

__all__ = [
    "AXIS_TOLERANCE",
    "GRIPPER_RUNS",
    "MASS_SOURCE_TEXT",
    "ObjectSpec",
    "PoseChoice",
    "Reproduction",
    "choose_poses",
    "comparison_text",
    "parse_mass",
    "parse_object",
    "reproduce_seed001",
]

#: Degrees: how far the object's z axis may be from vertical (upright) or horizontal (side).
AXIS_TOLERANCE = 30.0
#: (our gripper, its preshapes) of the protocol: the PG 70's one preshape, the SDH-2's four.
GRIPPER_RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("parallel_jaw", ()),
    ("sdh", ("all",)),
)
#: Where an object's mass came from (ObjectModel.mass_source) -> how the output says it.
MASS_SOURCE_TEXT = {"user": "given", "file": "from the object's file", "density": "density guess"}
#: The paper's float context, and which of our context kinds stands for it.
SOURCE = "float"
_FREE = "free_float"
_COLUMNS = ["object", "gripper", "preshape", "context", "hypothesis_id", "outcome"]


# --- the user's objects ----------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectSpec:
    """One object of the reproduction.

    name : the paper's name it stands for (``corny``, ``cup`` or ``tomato``).
    spec : a built-in (``mug``, ``box:0.07x0.19x0.28``) or a mesh path (made absolute).
    mass : kg; None: the density guess of :func:`grasplens.objects.load_object`.
    """

    name: str
    spec: str
    mass: float | None = None


def parse_object(text: str) -> ObjectSpec:
    """``NAME=SPEC`` of ``--object`` as an :class:`ObjectSpec` (a mesh path made absolute).

    Raises
    ------
    ConfigError
        No ``=``, an empty side, or a name that is not one of the paper's objects.
    """
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    choices = ", ".join(paper.OBJECTS)
    if not sep or not name or not spec:
        raise ConfigError(
            f"--object {text!r}; expected NAME=SPEC with NAME one of {choices}, e.g. cup=mug or "
            "tomato=path/to/can.obj"
        )
    if name not in paper.OBJECTS:
        raise ConfigError(
            f"--object {text!r}: {name!r} is not an object of seed 001; expected one of {choices}"
        )
    path = Path(spec).expanduser()
    if path.suffix and path.exists():
        spec = str(path.resolve())
    return ObjectSpec(name, spec)


def parse_mass(text: str) -> tuple[str, float]:
    """``NAME=KG`` of ``--mass``.

    Raises
    ------
    ConfigError
        Not of that form, or the mass is not a positive number.
    """
    name, sep, value = text.partition("=")
    name = name.strip()
    try:
        kg = float(value)
    except ValueError:
        kg = math.nan
    if not sep or not name or not (math.isfinite(kg) and kg > 0):
        raise ConfigError(
            f"--mass {text!r}; expected NAME=KG with a positive mass in kg, e.g. corny=0.411"
        )
    return name, kg


def _with_masses(objects: Sequence[ObjectSpec], masses: Mapping[str, float]) -> list[ObjectSpec]:
    names = [o.name for o in objects]
    if not objects:
        raise ConfigError(
            f"no --object given; expected at least one of {', '.join(paper.OBJECTS)} as NAME=SPEC"
        )
    for name in names:
        if names.count(name) > 1:
            raise ConfigError(f"--object {name}=... is given twice; give each object once")
    unknown = sorted(set(masses) - set(names))
    if unknown:
        raise ConfigError(
            f"--mass for {unknown[0]!r}, which no --object names; expected one of {names}"
        )
    order = {name: i for i, name in enumerate(paper.OBJECTS)}
    chosen = [
        ObjectSpec(o.name, o.spec, masses.get(o.name, o.mass))
        for o in sorted(objects, key=lambda o: order[o.name])
    ]
    return chosen


# --- the two table poses ---------------------------------------------------------------------


@dataclass(frozen=True)
class PoseChoice:
    """The stable pose chosen for one of the paper's table contexts.

    object : the paper's object name.
    label : ``side`` or ``upright``.
    index : the stable pose's rank (0 = most probable): the context is ``table:<index>``.
    probability : its share of random drops, 0-1.
    z_angle : degrees between the object's +z axis and world +z in this pose.
    down : (3,) float, object frame: the object direction that points down onto the table.
    nearest : no pose was within :data:`AXIS_TOLERANCE`; this is the closest.
    """

    object: str
    label: str
    index: int
    probability: float
    z_angle: float
    down: tuple[float, float, float]
    nearest: bool = False

    @property
    def context(self) -> str:
        return f"table:{self.index}"

    def describe(self) -> str:
        down = ", ".join(f"{v:+.2f}" for v in self.down)
        rule = " (nearest: none within the tolerance)" if self.nearest else ""
        return (
            f"{self.object} {self.label}: {self.context}, probability {self.probability:.3f}, "
            f"object z {self.z_angle:.0f} deg from up, object ({down}) down{rule}"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "label": self.label,
            "context": self.context,
            "index": self.index,
            "probability": self.probability,
            "z_angle_deg": self.z_angle,
            "down_object_frame": list(self.down),
            "nearest": self.nearest,
        }


def choose_poses(model: Any, name: str) -> tuple[PoseChoice, PoseChoice]:
    """(side, upright) of ``model`` (an ObjectModel) by the rule in the module docstring.

    name : the paper's object name the choices are labelled with.
    """
    from grasplens.objects import stable_poses

    poses = stable_poses(model)  # the ones table:K can name
    cosines = np.array([p.transform.rotation[2, 2] for p in poses])  # object z . world z
    limit = math.cos(math.radians(AXIS_TOLERANCE))
    # Upright: +z up; side: z horizontal (|cos| small). Scores: larger is better.
    scores = {"upright": cosines, "side": -np.abs(cosines)}
    within = {
        "upright": cosines >= limit,
        "side": np.abs(cosines) <= math.sin(math.radians(AXIS_TOLERANCE)),
    }
    chosen = []
    for label in ("side", "upright"):
        ok = np.flatnonzero(within[label])
        nearest = not len(ok)
        if nearest:  # the best score; ties go to the more probable (lower index)
            best = scores[label].max()
            ok = np.flatnonzero(scores[label] >= best - 1e-9)
        i = int(ok[0])  # poses are sorted by probability
        rotation = poses[i].transform.rotation
        down = rotation.T @ np.array([0.0, 0.0, -1.0])
        chosen.append(
            PoseChoice(
                object=name,
                label=label,
                index=poses[i].index,
                probability=float(poses[i].probability),
                z_angle=float(np.degrees(np.arccos(np.clip(cosines[i], -1.0, 1.0)))),
                down=(float(down[0]), float(down[1]), float(down[2])),
                nearest=nearest,
            )
        )
    return chosen[0], chosen[1]


# --- the runs --------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Run:
    obj: ObjectSpec
    gripper: str
    config: RunConfig
    folder: Path
    #: the paper's context label -> our stored context name
    labels: dict[str, str]


@dataclass
class Reproduction:
    """What :func:`reproduce_seed001` did and found.

    objects : the objects, in the paper's order, with their masses.
    stored_names : the paper's object name -> the name its trials are stored under.
    masses, mass_sources : the paper's object name -> kg, and where that mass came from
        (:data:`MASS_SOURCE_TEXT`'s keys: ``user``, ``file`` or ``density``).
    poses : the side and upright choice of every object.
    folders : (object, gripper) -> the database folder.
    comparison : :func:`grasplens.analysis.paper_seed001.compare` of our tables.
    patterns : :func:`grasplens.analysis.paper_seed001.pattern_table`.
    simulated, stored : trials simulated by this call, and found already stored.
    """

    hypotheses: int
    seed: int
    objects: list[ObjectSpec]
    stored_names: dict[str, str]
    masses: dict[str, float]
    mass_sources: dict[str, str]
    poses: list[PoseChoice]
    folders: dict[tuple[str, str], Path]
    comparison: dict[str, Any]
    patterns: Any
    simulated: int = 0
    stored: int = 0
    json_path: Path | None = None
    report_path: Path | None = None
    notes: list[str] = field(default_factory=list)

    def to_json_dict(self) -> dict[str, Any]:
        """Everything, JSON-ready: every paper cell with ours and the difference (null where
        ours is missing or undefined)."""
        return {
            "paper": paper.PAPER,
            "hypotheses": self.hypotheses,
            "seed": self.seed,
            "objects": [
                {
                    "name": o.name,
                    "spec": o.spec,
                    "stored_name": self.stored_names.get(o.name),
                    "mass_kg": self.masses.get(o.name),
                    "mass_source": self.mass_sources.get(o.name),
                    "databases": {
                        g: str(f) for (name, g), f in self.folders.items() if name == o.name
                    },
                }
                for o in self.objects
            ],
            "poses": [p.to_dict() for p in self.poses],
            "tables": {k: _records(v, counts=k == "table3") for k, v in self.comparison.items()},
            "patterns": _records(self.patterns),
            "notes": list(self.notes),
            "simulated": self.simulated,
            "already_stored": self.stored,
        }

    def text(self) -> str:
        """The poses, Tables 2-4 beside the paper's and the findings, for a terminal."""
        lines = ["Seed 001 reproduction: " + paper.PAPER, ""]
        for o in self.objects:
            mass = self.masses.get(o.name)
            source = MASS_SOURCE_TEXT.get(self.mass_sources.get(o.name, ""), "?")
            lines.append(
                f"{o.name} = {o.spec} (stored as {self.stored_names.get(o.name)}), "
                f"{mass:.3f} kg ({source})"
            )
        lines += [p.describe() for p in self.poses]
        lines += [f"note: {n}" for n in self.notes]
        lines += ["", comparison_text(self.comparison), "The paper's findings, tested"]
        for row in self.patterns.itertuples(index=False):
            lines.append(
                f"- {row.pattern}: paper {_verdict(row.paper_holds)} ({row.paper_evidence}); "
                f"ours {_verdict(row.ours_holds)} ({row.ours_evidence})"
            )
        return "\n".join(lines) + "\n"


def _verdict(value: Any) -> str:
    return {True: "holds", False: "does not hold"}.get(value, "undecided")


def _plain(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return None if math.isnan(value) else float(value)
    return value


def _records(frame: Any, *, counts: bool = False) -> list[dict[str, Any]]:
    """JSON records; with ``counts``, paper, ours and difference are integers (Table 3)."""
    rows = [{k: _plain(v) for k, v in row.items()} for row in frame.to_dict(orient="records")]
    if counts:
        for row in rows:
            for key in ("paper", "ours", "difference"):
                if row.get(key) is not None:
                    row[key] = int(row[key])
    return rows


def _load(obj: ObjectSpec) -> Any:
    """The object as the runs load it (mass, density, decomposition of a RunConfig)."""
    from grasplens.runner.config import load_run_objects

    try:
        return load_run_objects(RunConfig(objects=(obj.spec,), mass=obj.mass))[0]
    except GraspLensError as exc:  # the same family, naming the option that caused it
        raise type(exc)(f"--object {obj.name}={obj.spec}: {exc}") from exc


def _plan(
    objects: Sequence[ObjectSpec], out: Path, hypotheses: int, seed: int
) -> tuple[
    list[_Run], list[PoseChoice], dict[str, str], dict[str, float], dict[str, str], list[str]
]:
    runs, poses, names, masses, sources, notes = [], [], {}, {}, {}, []
    for obj in objects:
        model = _load(obj)
        names[obj.name], masses[obj.name] = model.name, float(model.mass)
        # Objects loaded before mass_source existed: a mass given, or else the density guess.
        sources[obj.name] = getattr(
            model, "mass_source", "user" if obj.mass is not None else "density"
        )
        side, upright = choose_poses(model, obj.name)
        poses += [side, upright]
        labels = {SOURCE: _FREE, "side": side.context, "upright": upright.context}
        if side.index == upright.index:
            notes.append(
                f"{obj.name}: side and upright are the same stable pose ({side.context}); "
                "both rows show that one context"
            )
        contexts = tuple(dict.fromkeys(labels.values()))
        for gripper, preshapes in GRIPPER_RUNS:
            config = RunConfig(
                objects=(obj.spec,), contexts=contexts, hypotheses=hypotheses, seed=seed,
                gripper=gripper, preshapes=preshapes, mass=obj.mass,
            )  # fmt: skip
            runs.append(_Run(obj, gripper, config, out / f"{obj.name}-{gripper}", labels))
    return runs, poses, names, masses, sources, notes


def _trials(runs: Sequence[_Run]) -> Any:
    """Every run's trials, objects named as the paper's and contexts float / side / upright
    (a context that stands for two labels appears under each)."""
    import pandas as pd

    from grasplens.database import read

    frames = []
    for run in runs:
        df = read(run.folder, columns=_COLUMNS)
        df["object"] = run.obj.name
        for label, context in run.labels.items():
            frames.append(df[df["context"] == context].assign(context=label))
    return pd.concat(frames, ignore_index=True)


def reproduce_seed001(
    objects: Sequence[ObjectSpec],
    out: str | Path,
    *,
    hypotheses: int = 2000,
    seed: int = 0,
    workers: int | None = None,
    masses: Mapping[str, float] | None = None,
    progress_factory: Callable[[str], Any] | None = None,
    on_poses: Callable[[PoseChoice], None] | None = None,
) -> Reproduction:
    """Run seed 001's protocol on ``objects`` into ``out`` and compare with the paper.

    objects : the paper's objects as :func:`parse_object` gives them (at least one, each once).
    hypotheses : hypotheses per object, context and preshape (the paper: 100,000 free-floating).
    masses : the paper's object name -> kg, overriding each object's mass.
    progress_factory : called with a label per database; returns a context manager yielding a
        ``progress(done, total)`` callback (e.g. the CLI's progress bar).
    on_poses : called with each pose choice before any simulation starts.

    Writes ``out/<object>-<gripper>`` (databases; rerunning resumes), ``out/seed001.json`` and
    ``out/report.html``.

    Raises
    ------
    ConfigError
        No object, one given twice, a mass for an object not given, or a run that cannot be
        configured; MeshError when an object cannot be loaded (the message names its option).
    """
    from grasplens.analysis import transfer_tables
    from grasplens.report import simulation_meta, write_report
    from grasplens.report.reproduction import reproduction_sections

    chosen = _with_masses(objects, masses or {})
    out = Path(out)
    runs, poses, names, weights, sources, notes = _plan(chosen, out, hypotheses, seed)
    for pose in poses:
        if on_poses is not None:
            on_poses(pose)
    simulated = stored = 0
    for run in runs:
        label = f"{run.obj.name} {run.gripper}"
        bar = progress_factory(label) if progress_factory else nullcontext()
        with bar as callback:
            stats = simulate(run.config, run.folder, workers=workers, progress=callback)
        simulated += stats.done
        stored += stats.skipped
    tables = transfer_tables(_trials(runs), SOURCE, list(paper.TABLE_CONTEXTS))
    comparison = paper.compare(paper.our_cells(tables))
    result = Reproduction(
        hypotheses=hypotheses,
        seed=seed,
        objects=chosen,
        stored_names=names,
        masses=weights,
        mass_sources=sources,
        poses=poses,
        folders={(r.obj.name, r.gripper): r.folder for r in runs},
        comparison=comparison,
        patterns=paper.pattern_table(comparison),
        simulated=simulated,
        stored=stored,
        notes=notes,
    )
    result.json_path = write_atomic(
        out / "seed001.json", json.dumps(result.to_json_dict(), indent=2) + "\n"
    )
    sections = reproduction_sections(
        comparison, result.patterns, _setup_table(result), notes=notes, hypotheses=hypotheses
    )
    folders = [r.folder for r in runs]
    result.report_path = write_report(
        out / "report.html", "grasplens: seed 001 reproduced", sections, simulation_meta(folders)
    )
    return result


def _setup_table(result: Reproduction) -> Any:
    import pandas as pd

    by = {(p.object, p.label): p for p in result.poses}
    rows = []
    for o in result.objects:
        row = {
            "object": o.name,
            "ours": o.spec,
            "stored as": result.stored_names.get(o.name),
            "mass (kg)": f"{result.masses[o.name]:.3f} "
            f"({MASS_SOURCE_TEXT.get(result.mass_sources.get(o.name, ''), '?')})",
        }
        for label in paper.TABLE_CONTEXTS:
            p = by[(o.name, label)]
            row[label] = (
                f"{p.context} (p {p.probability:.3f}, z {p.z_angle:.0f}°"
                + (", nearest" if p.nearest else "")
                + ")"
            )
        rows.append(row)
    return pd.DataFrame(rows)


# --- text ------------------------------------------------------------------------------------

_TITLES = {
    "table2": "Table 2: success %, ours beside the paper's (diff = ours - paper, percentage "
    "points)",
    "table3": "Table 3: confusion matrices (TP FN / FP TN; rows table success / failure, columns "
    "float success / failure), counts; diff = ours - paper as a share of the matrix, points (the "
    "JSON also has the count difference)",
    "table4": "Table 4: MCC float -> table, ours beside the paper's (diff = ours - paper)",
}
_SHORT = {"without collisions": "without coll.", "with collisions": "with coll."}


def _format(value: Any, spec: str, scale: float = 1.0) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return spec.format(float(value) * scale)


def comparison_text(comparison: Mapping[str, Any]) -> str:
    """Tables 2-4 of :func:`grasplens.analysis.paper_seed001.compare` as fixed-width text, one
    column group per gripper and preshape as in the paper; ``-`` where a value is undefined."""
    blocks = []
    for name, title in _TITLES.items():
        values, headers, formats = paper.DISPLAY[name]
        wide = paper.side_by_side(comparison[name], values)
        keys = list(wide.index.names)
        groups = [f"{g} {p}" for g, p in paper.COLUMNS]
        body = []
        previous: tuple[Any, ...] = ()
        for key, row in zip(wide.index, wide.itertuples(index=False), strict=True):
            shown = [
                "" if previous[: i + 1] == key[: i + 1] else _SHORT.get(str(k), str(k))
                for i, k in enumerate(key)
            ]
            previous = key
            cells = []
            for j, value in enumerate(row):
                column = values[j % len(values)]
                scale = 100.0 if column == "share_difference" else 1.0
                cells.append(_format(value, formats[j % len(values)], scale))
            body.append(shown + cells)
        head = keys + [h for _ in groups for h in headers]
        widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
        n = len(keys)
        group_widths = [
            sum(widths[n + g * len(values) : n + (g + 1) * len(values)]) + 2 * (len(values) - 1)
            for g in range(len(groups))
        ]

        def line(cells: list[str], n: int = n, widths: list[int] = widths) -> str:
            return "  ".join(
                c.ljust(w) if i < n else c.rjust(w)
                for i, (c, w) in enumerate(zip(cells, widths, strict=True))
            ).rstrip()

        top = "  ".join(
            [" " * w for w in widths[:n]]
            + [g.center(w) for g, w in zip(groups, group_widths, strict=True)]
        ).rstrip()
        rule = "  ".join("-" * w for w in widths)
        blocks.append("\n".join([title, top, line(head), rule, *(line(r) for r in body)]))
    return "\n\n".join(blocks) + "\n"
