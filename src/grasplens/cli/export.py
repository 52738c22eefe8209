"""``grasplens export``: a grasp database's trials of one context in another tool's file format.

Today the one format is ACRONYM's HDF5 grasp files (one per object), written by
:func:`grasplens.database.acronym_export.export_acronym`; this module only parses the options and
prints the files written.
"""

from __future__ import annotations

from pathlib import Path

import click

from grasplens.cli.common import Progress, cli, echo_json, progress_option, shows_database_warnings

__all__ = ["export"]

#: Export formats and what each writes (the --format choices).
FORMATS = {"acronym": "ACRONYM HDF5 grasp files, one per object"}


@cli.command()
@click.argument("out", type=click.Path(path_type=Path))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(sorted(FORMATS)),
    default="acronym",
    show_default=True,
    help="File format: " + "; ".join(f"{k}: {v}" for k, v in FORMATS.items()) + ".",
)
@click.option(
    "--context", required=True, help="The context whose trials are exported, e.g. table:0."
)
@click.option(
    "--out",
    "directory",
    required=True,
    type=click.Path(path_type=Path),
    help="Folder the files are written to (created if missing; same-named files are replaced).",
)
@click.option(
    "--collisions",
    type=click.Choice(["mark", "exclude"]),
    default="mark",
    show_default=True,
    help="Grasps that started in collision (never simulated): keep them with label 0 and their "
    "outcome in grasplens/outcome (mark), or leave them out (exclude).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the files written as a JSON list.")
@progress_option
@shows_database_warnings
def export(out: Path, fmt: str, context: str, directory: Path, collisions: str,
           as_json: bool, progress: bool) -> None:  # fmt: skip
    """Write the trials of one --context of database OUT as files of another tool.

    ACRONYM: one <object>_<context>.h5 per object (characters of an object's name other than
    letters, digits and ._-~ are percent-encoded, 'a b' -> a%20b, so every object has its own
    file; table:0 -> table-0), in ACRONYM's layout: grasps/transforms
    (N, 4, 4), the TCP pose of each grasp in the object frame (metres);
    grasps/qualities/flex/object_in_gripper, 1 where the outcome is success; object/file,
    object/scale (1.0), object/mass, object/friction; and grasplens' outcome, reason, context,
    contact count and hypothesis id per grasp in the extra group grasplens/.

    \b
    Examples:
      grasplens export mug-db --format acronym --context table:0 --out acronym/
      grasplens export mug-db --context free_float --out acronym/ --collisions exclude
    """
    from grasplens.database.acronym_export import export_acronym

    with Progress("export", enabled=progress, unit="files") as bar:
        paths = export_acronym(out, context, directory, collisions=collisions,  # type: ignore[arg-type]
                               progress=bar)  # fmt: skip
    if as_json:
        echo_json([str(p) for p in paths])
        return
    for path in paths:
        click.echo(str(path))
