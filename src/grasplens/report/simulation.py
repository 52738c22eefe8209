"""Report sections for simulated grasp databases: success rates (Table 2 of the context-transfer
paper, :data:`~grasplens.report.papers.PAPERS` ``"seed001"``) and the successful TCP positions
per context (its Fig. 7), and the HTML file that holds them.

Reads one or several output folders of ``grasplens simulate`` (for instance one per object)
through :mod:`grasplens.database`; draws each object's mesh when
:func:`grasplens.objects.load_object` can rebuild it from the run configuration, and says so
in the report when it cannot. Not for cross-context transfer statistics (a later section).
"""

from __future__ import annotations

import datetime as _dt
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias

import pandas as pd

import grasplens
from grasplens._numbers import UNDEFINED
from grasplens.database import read, read_run_config, summary
from grasplens.database.layout import RUN_FILE, read_run_file
from grasplens.errors import MassGuessWarning
from grasplens.explain.labels import hand_label
from grasplens.report.html import (
    Section,
    escape,
    image_html,
    paragraph_html,
    table_html,
    write_report,
)
from grasplens.report.outcomes import OUTCOME_NOTE, outcome_counts_table, relabel_hands
from grasplens.report.papers import PAPERS
from grasplens.report.plots import (
    POSITION_COLUMNS,
    MeshLike,
    figure_to_png,
    grasp_positions_figure,
    success_rate_figure,
)

__all__ = [
    "context_table",
    "database_contexts",
    "load_meshes",
    "simulation_meta",
    "simulation_sections",
    "success_table",
    "write_simulation_report",
]

_KEYS = ["object", "gripper", "preshape", "context"]
_TRANSFER = PAPERS["seed001"]
_FIG7_COLUMNS = ["hypothesis_id", *_KEYS, "outcome", *POSITION_COLUMNS]

Outs: TypeAlias = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


@dataclass(frozen=True)
class _Database:
    name: str
    out: Path
    config: dict[str, Any]
    run: dict[str, Any]


def _as_list(outs: Outs) -> list[Path]:
    if isinstance(outs, (str, os.PathLike)):
        return [Path(outs)]
    return [Path(o) for o in outs]


def _open(outs: Outs) -> list[_Database]:
    paths = _as_list(outs)
    names: list[str] = []
    for p in paths:
        name = p.name or str(p)
        # Two folders with the same last component are told apart by their position.
        names.append(name if name not in names else f"{name} ({len(names) + 1})")
    databases = []
    for name, path in zip(names, paths, strict=True):
        config = read_run_config(path)  # checks the folder, raises DatabaseError
        databases.append(_Database(name, path, config, read_run_file(path / RUN_FILE)))
    return databases


def _stored_contexts(db: _Database) -> list[str]:
    """The context names a run stores trials under: its plan's (a context file's ``name``, not
    its path), else the configuration's (older run.json files)."""
    plan = db.run.get("plan")
    names = plan.get("contexts") if isinstance(plan, Mapping) else None
    return [str(c) for c in (names if isinstance(names, list) else db.config.get("contexts", []))]


def database_contexts(outs: Outs) -> list[str]:
    """The contexts the databases' runs store trials under, in run order (no trials read).

    Raises
    ------
    DatabaseError
        A folder is not a readable grasplens database.
    """
    return list(dict.fromkeys(c for db in _open(outs) for c in _stored_contexts(db)))


def _context_order(databases: Sequence[_Database], present: Sequence[str]) -> list[str]:
    """Contexts in run-configuration order, then any others found in the data, sorted."""
    order: list[str] = []
    for db in databases:
        for c in _stored_contexts(db):
            if c not in order:
                order.append(c)
    return [c for c in order if c in set(present)] + sorted(set(present) - set(order))


def context_table(databases: Sequence[tuple[str, Mapping[str, Any]]]) -> pd.DataFrame:
    """What each context of the given run configurations holds: one row per context.

    databases : ``(label, run configuration)`` pairs. Columns ``context`` (the stored name),
    ``environment`` (gravity, placement, elements; :meth:`~grasplens.sim.contexts.Context.
    describe`) and ``source`` (the name or context file it was given as). A context that cannot
    be rebuilt (a context file since removed) is described by why.
    """
    from grasplens.sim.context_files import resolve_context
    from grasplens.sim.contexts import DEFAULT_TABLE_FRICTION

    rows: list[dict[str, str]] = []
    seen: set[str] = set()
    for _label, config in databases:
        friction = config.get("table_friction", DEFAULT_TABLE_FRICTION)
        for spec in config.get("contexts", []):
            if str(spec) in seen:
                continue
            seen.add(str(spec))
            try:
                context = resolve_context(str(spec), table_friction=friction)
            except Exception as exc:  # only this description is lost
                rows.append({"context": str(spec), "environment": f"not shown: {exc}",
                             "source": str(spec)})  # fmt: skip
                continue
            rows.append(
                {"context": context.name, "environment": context.describe(), "source": str(spec)}
            )
    return pd.DataFrame(rows, columns=["context", "environment", "source"])


def _percent(rate: float) -> str:
    return UNDEFINED if pd.isna(rate) else f"{100.0 * rate:.1f} %"


def success_table(
    summary_df: pd.DataFrame, *, contexts: Sequence[str] | None = None
) -> pd.DataFrame:
    """The context-transfer paper's Table 2 as a frame of strings: rows (object, context),
    columns (gripper, preshape, field).

    Two fields per gripper and preshape: ``"success %"`` is ``"<without collisions> /
    <with collisions>"`` (``success_rate`` / ``success_rate_all`` of
    :func:`grasplens.database.summary`), ``"counts"`` the counts behind them (successes /
    simulated / all). A ``database`` column in ``summary_df`` becomes the first row level.
    """
    rows = ["database", "object", "context"] if "database" in summary_df else ["object", "context"]
    frame = summary_df.copy()
    frame["success %"] = [
        f"{_percent(a)} / {_percent(b)}"
        for a, b in zip(frame["success_rate"], frame["success_rate_all"], strict=True)
    ]
    frame["counts"] = [
        f"{s} / {m} / {n}"
        for s, m, n in zip(frame["n_success"], frame["n_simulated"], frame["n"], strict=True)
    ]
    table = frame.set_index([*rows, "gripper", "preshape"])[["success %", "counts"]].unstack(
        ["gripper", "preshape"]
    )
    table.columns = table.columns.reorder_levels([1, 2, 0])
    table = table.sort_index(axis=1, level=[0, 1], sort_remaining=False)
    if contexts is not None:
        rank = {c: i for i, c in enumerate(contexts)}
        keys = [(*k[:-1], rank.get(k[-1], len(rank)), k[-1]) for k in table.index]
        table = table.iloc[sorted(range(len(keys)), key=lambda i: keys[i])]
    table.columns.names = ["gripper", "preshape", ""]
    return table.fillna(UNDEFINED)


def load_meshes(
    databases: Sequence[tuple[str, Mapping[str, Any]]],
) -> tuple[dict[str, MeshLike], list[str]]:
    """Meshes of the objects of the given run configurations, by object name, and notes on
    the objects that could not be loaded.

    databases : ``(label, run configuration)`` pairs; each configuration's ``"objects"`` specs
        are rebuilt with :func:`grasplens.objects.load_object`.
    """
    from grasplens.objects import load_object

    meshes: dict[str, MeshLike] = {}
    notes: list[str] = []
    seen: set[str] = set()
    for label, config in databases:
        for spec in config.get("objects", []):
            if str(spec) in seen:
                continue
            seen.add(str(spec))
            try:
                # "hull" skips the convex decomposition the simulation needed: only the surface
                # mesh is drawn, and a mesh file loads in milliseconds.
                # Only the surface is drawn: its mass does not matter, so no mass warning.
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", MassGuessWarning)
                    model = load_object(str(spec), decomposition="hull")
            except Exception as exc:  # any failure only costs the drawing of this mesh
                notes.append(f"mesh of object {spec!r} ({label}) not drawn: {exc}")
                continue
            meshes.setdefault(model.name, model.mesh)
    return meshes, notes


def _summary(databases: Sequence[_Database]) -> tuple[pd.DataFrame, int]:
    """The summary of every database (a ``database`` column where two hold the same keys) and
    how many grasp position figures they make (one per database, object, gripper, preshape)."""
    frames = [summary(db.out).assign(database=db.name) for db in databases]
    frame = pd.concat(frames, ignore_index=True)
    figures = len(frame.drop_duplicates(["database", *_KEYS[:3]]))
    if not frame.duplicated(_KEYS).any():
        frame = frame.drop(columns="database")
    return frame, figures


#: ``progress(done, total)``: called as a report's steps are done (the CLI's progress bar).
ProgressCallback: TypeAlias = Callable[[int, int], None]


class _Steps:
    """The steps of one report, told to a progress callback; steps found on the way (one
    figure per gripper and preshape, known once the summary is read) are added to the total."""

    def __init__(self, progress: ProgressCallback | None, total: int) -> None:
        self._progress, self.total, self.done = progress, total, 0
        self._tell()

    def _tell(self) -> None:
        if self._progress is not None:
            self._progress(self.done, self.total)

    def add(self, steps: int) -> None:
        self.total += steps
        self._tell()

    def step(self) -> None:
        self.done = min(self.done + 1, self.total)
        self._tell()


def simulation_sections(
    outs: Outs,
    *,
    meshes: Mapping[str, MeshLike] | None = None,
    load_object_meshes: bool = True,
    max_points: int = 2000,
) -> list[Section]:
    """The "Success rates" and "Successful grasp positions" sections of one or several
    database folders.

    Parameters
    ----------
    outs : one output folder of a simulation run, or several (e.g. one per object).
    meshes : object meshes by object name (a trimesh or ``(vertices, faces)``, object frame);
        they take precedence over the ones rebuilt from the run configuration.
    load_object_meshes : rebuild the other meshes with :func:`grasplens.objects.load_object`;
        objects it cannot rebuild are drawn without a mesh and listed in a note.
    max_points : the most points per panel of a grasp positions figure.

    Raises
    ------
    DatabaseError
        A folder is not a readable grasplens database.
    """
    return _sections(outs, meshes, load_object_meshes, max_points, _Steps(None, 2))


def _sections(
    outs: Outs,
    meshes: Mapping[str, MeshLike] | None,
    load_object_meshes: bool,
    max_points: int,
    steps: _Steps,
) -> list[Section]:
    databases = _open(outs)
    table, figures = _summary(databases)
    steps.add(figures)
    steps.step()
    if table.empty:
        empty = paragraph_html("The database holds no trials.", note=True)
        steps.step()
        return [Section("Success rates", empty), Section("Successful grasp positions", empty)]
    contexts = _context_order(databases, table["context"].unique())

    rates = [
        table_html(
            context_table([(db.name, db.config) for db in databases]),
            caption="Contexts: the world each grasp was tried in",
        ),
        paragraph_html(
            "Success rate without colliding grasps (successes / simulated, collisions never "
            "simulated) / with colliding grasps (successes / all trials), as in "
            f"{_TRANSFER.ref('Table 2')}; counts are successes / simulated / all trials."
        ),
        table_html(
            relabel_hands(success_table(table, contexts=contexts)),
            index=True,
            caption="Success rates",
        ),
        image_html(
            figure_to_png(success_rate_figure(table, contexts=contexts)),
            alt="Success rate per context",
            caption="Success rate per context, without (left) and with (right) colliding "
            "grasps; each panel has its own axis.",
        ),
    ]
    rates.append(table_html(outcome_counts_table(table), caption="Outcome counts"))
    rates.append(paragraph_html(OUTCOME_NOTE))

    all_meshes: dict[str, MeshLike] = {}
    notes: list[str] = []
    if load_object_meshes:
        all_meshes, notes = load_meshes([(db.name, db.config) for db in databases])
    all_meshes.update(meshes or {})
    steps.step()
    positions: list[str] = [
        paragraph_html(
            "TCP positions (object frame) of the successful grasps; the same hypotheses in "
            f"every context, side by side, as in {_TRANSFER.ref('Fig. 7')}."
        )
    ]
    positions.extend(paragraph_html(n, note=True) for n in notes)
    many = len(databases) > 1
    missing_mesh: set[str] = set()
    for db in databases:
        trials = read(db.out, columns=_FIG7_COLUMNS)
        groups = trials[["object", "gripper", "preshape"]].drop_duplicates()
        for obj, gripper, preshape in groups.itertuples(index=False, name=None):
            mesh = all_meshes.get(obj)
            if mesh is None:
                missing_mesh.add(obj)
            fig = grasp_positions_figure(
                trials,
                object_name=obj,
                gripper=gripper,
                preshape=preshape,
                contexts=[c for c in contexts if c in set(trials["context"])],
                mesh=mesh,
                max_points=max_points,
            )
            label = f"{obj} · {hand_label(gripper, preshape)}" + (f" ({db.name})" if many else "")
            positions.append(f"<h3>{escape(label)}</h3>")
            positions.append(
                image_html(
                    figure_to_png(fig),
                    alt=f"Successful grasp positions of {label}",
                    caption="Green: TCP positions of successful grasps; grey: the object mesh."
                    if mesh is not None
                    else "Green: TCP positions of successful grasps (object mesh unavailable).",
                )
            )
            steps.step()
    if missing_mesh and load_object_meshes:
        names = ", ".join(sorted(missing_mesh))
        positions.insert(1, paragraph_html(f"drawn without a mesh: {names}", note=True))
    return [
        Section("Success rates", "".join(rates)),
        Section("Successful grasp positions", "".join(positions)),
    ]


def simulation_meta(outs: Outs) -> dict[str, Any]:
    """Report metadata: grasplens version, generation time and each run's configuration."""
    meta: dict[str, Any] = {
        "grasplens version": grasplens.__version__,
        "generated": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    for db in _open(outs):
        c = db.config
        gripper = c.get("gripper")
        gripper = gripper.get("name", gripper) if isinstance(gripper, Mapping) else gripper
        meta[f"run {db.name}"] = (
            f"{db.out} · random seed {c.get('seed', '?')} · "
            f"{c.get('hypotheses', '?')} hypotheses · "
            f"contexts {', '.join(map(str, c.get('contexts', []))) or '?'} · gripper "
            f"{gripper or '?'} · objects {', '.join(map(str, c.get('objects', []))) or '?'} · "
            f"created {db.run.get('created', '?')}"
        )
        meta[f"configuration {db.name}"] = {"config": c, "versions": db.run.get("versions", {})}
    return meta


def write_simulation_report(
    outs: Outs,
    path: str | os.PathLike[str],
    title: str = "grasplens report",
    *,
    meshes: Mapping[str, MeshLike] | None = None,
    load_object_meshes: bool = True,
    max_points: int = 2000,
    source: str = "free_float",
    progress: ProgressCallback | None = None,
) -> Path:
    """Write the HTML report of one or several database folders to ``path``; its path.

    Sections: success rates and grasp positions (see :func:`simulation_sections` for the
    arguments), then the transfer from the ``source`` context to the others
    (:func:`grasplens.report.transfer.transfer_sections`). ``progress(done, total)`` is called
    as each step is done (the summary, the meshes, each figure, the transfer, the file).

    Raises
    ------
    DatabaseError
        A folder is not a readable grasplens database.
    ReportError
        The file cannot be written.
    """
    from grasplens.report.transfer import transfer_sections

    steps = _Steps(progress, 4)
    sections = _sections(outs, meshes, load_object_meshes, max_points, steps)
    sections += transfer_sections(outs, source)
    steps.step()
    written = write_report(path, title, sections, simulation_meta(outs))
    steps.step()
    return written
