"""The context-transfer paper's experiment rerun here, its Tables 2-4 laid out beside the
paper's own numbers (``grasplens reproduce context-transfer``).

:func:`reproduce_seed001` (the paper's internal key is ``seed001``) runs the paper's protocol
(§5-6) on the objects a user names as the
paper's ``corny``, ``cup`` and ``tomato``: every object with the parallel jaw (the PG 70, preshape
``c0``) and with the SDH-2-like hand in its four preshapes (``cpar``, ``cparsmall``, ``cball``,
``ccyl``), the same hypotheses (the paper's eq. 2, object frame) free-floating and on a table in
two stable poses, ``side`` and ``upright``. It simulates through :func:`grasplens.runner.simulate`
(one database per object and gripper, ``OUT/<object>-<gripper>``, so a rerun resumes and skips
what is stored), builds our Tables 2-4 with :func:`grasplens.analysis.transfer_tables` and joins
them cell by cell with the paper's (:mod:`grasplens.analysis.paper_seed001`), and writes
``OUT/context-transfer.json`` (:data:`JSON_NAME`) and ``OUT/report.html``. Not for new analyses
(see :mod:`grasplens.analysis`).

How the two table poses are chosen is :mod:`grasplens.table_poses`'s rule (the choice is
printed); the ``--object`` / ``--mass`` parsing is :mod:`grasplens.paper_objects`; the text and
HTML layouts are :mod:`grasplens.report.reproduction_text` and :mod:`grasplens.report.reproduction`.
The names they took from here (``ObjectSpec``, ``parse_object``, ``parse_mass``, ``PoseChoice``,
``choose_poses``, ``AXIS_TOLERANCE``, ``comparison_text``) are still importable from here.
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
from grasplens.paper_objects import ObjectSpec, parse_mass, parse_object
from grasplens.report.papers import PAPERS
from grasplens.report.reproduction_text import comparison_text, findings_lines
from grasplens.runner import RunConfig, simulate
from grasplens.table_poses import AXIS_TOLERANCE, PoseChoice, choose_poses

__all__ = [
    "AXIS_TOLERANCE",
    "GRIPPER_RUNS",
    "JSON_NAME",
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

#: The file of the results in OUT: the paper's slug (grasplens.report.papers.PAPERS), which a
#: user reads, not its internal key.
JSON_NAME = "context-transfer.json"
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


# --- the objects as one set ------------------------------------------------------------------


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
        lines = [f"Reproduction of {paper.PAPER}", ""]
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
        lines += findings_lines(self.patterns)
        return "\n".join(lines) + "\n"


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
        sources[obj.name] = model.mass_source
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
    """Run the context-transfer paper's protocol on ``objects`` into ``out`` and compare with
    the paper.

    objects : the paper's objects as :func:`parse_object` gives them (at least one, each once).
    hypotheses : hypotheses per object, context and preshape (the paper: 100,000 free-floating).
    masses : the paper's object name -> kg, overriding each object's mass.
    progress_factory : called with a label per database; returns a context manager yielding a
        ``progress(done, total)`` callback (e.g. the CLI's progress bar).
    on_poses : called with each pose choice before any simulation starts.

    Writes ``out/<object>-<gripper>`` (databases; rerunning resumes), ``out/``
    :data:`JSON_NAME` and ``out/report.html``.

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
        out / JSON_NAME, json.dumps(result.to_json_dict(), indent=2) + "\n"
    )
    sections = reproduction_sections(
        comparison, result.patterns, _setup_table(result), notes=notes, hypotheses=hypotheses
    )
    folders = [r.folder for r in runs]
    title = f"grasplens: {PAPERS['seed001'].short}, reproduced"
    meta = simulation_meta(folders)
    result.report_path = write_report(out / "report.html", title, sections, meta)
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
