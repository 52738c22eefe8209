"""``grasplens objects``: the built-in objects and the size syntax of primitives, and what one
object is made of (mass and where it came from, extents, stable poses, convex parts)."""

from __future__ import annotations

import click

from grasplens.cli.common import cli, echo_json

__all__ = ["MASS_ORIGINS", "SIZE_SYNTAX", "objects"]

#: How ``objects show`` says where a mass came from, per ``ObjectModel.mass_source``.
MASS_ORIGINS = {
    "file": "from the object's file",
    "user": "--mass",
    "density": "a guess: density x volume; pass --mass KG",
}

SIZE_SYNTAX = {
    "box:XxYxZ": "box with full extents X, Y, Z in metres (box:0.12x0.12x0.12)",
    "cylinder:RxH": "cylinder of radius R and height H in metres (cylinder:0.03x0.10)",
    "sphere:R": "sphere of radius R in metres (sphere:0.035)",
}


@cli.group()
def objects() -> None:
    """Built-in objects, user meshes and object files (URDF/MJCF): list them, inspect one.

    \b
    Examples:
      grasplens objects list
      grasplens objects show mug
      grasplens objects show box:0.12x0.08x0.04 --json
      grasplens objects show path/to/mesh.obj --mass 0.3
      grasplens objects show ../shared/data/ycb/YcbCrackerBox/model.urdf
    """


@objects.command("list")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def objects_list(as_json: bool) -> None:
    """List the built-in objects and the size syntax of primitives.

    \b
    Example:
      grasplens objects list --json
    """
    from grasplens.objects import BUILTIN_DESCRIPTIONS

    if as_json:
        echo_json({"builtin": dict(BUILTIN_DESCRIPTIONS), "size_syntax": SIZE_SYNTAX})
        return
    click.echo("Built-in objects:")
    for name, text in BUILTIN_DESCRIPTIONS.items():
        click.echo(f"  {name:<10} {text}")
    click.echo("Sized primitives:")
    for form, text in SIZE_SYNTAX.items():
        click.echo(f"  {form:<26} {text}")
    click.echo("Or give the path of an OBJ, STL, PLY or GLB mesh, or of a URDF or MJCF (.xml)")
    click.echo("file of one rigid object (its mesh, mass, centre of mass and inertia are read).")


@objects.command("show")
@click.argument("object_spec", metavar="OBJECT")
@click.option(
    "--mass",
    type=float,
    default=None,
    help="Mass in kg (default: the URDF/MJCF file's, else density x volume).",
)
@click.option(
    "--density",
    type=float,
    default=500.0,
    show_default=True,
    help="kg/m^3, for a mass guess when neither --mass nor the object's file gives one.",
)
@click.option(
    "--decomposition",
    type=click.Choice(["coacd", "vhacd", "hull"]),
    default="coacd",
    show_default=True,
    help="Convex decomposition of mesh files for collisions.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def objects_show(
    object_spec: str, mass: float | None, density: float, decomposition: str, as_json: bool
) -> None:
    """Mass, extents, volume, stable poses with probabilities and convex parts of OBJECT.

    OBJECT is a built-in name (mug), a sized primitive (cylinder:0.03x0.10), a mesh path or a
    URDF/MJCF object file. The mass line says where the mass came from: the file, --mass, or a
    guess (density x volume).

    \b
    Examples:
      grasplens objects show mug
      grasplens objects show ../shared/data/ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj
      grasplens objects show ../shared/data/ycb/YcbTomatoSoupCan/model.urdf --json
    """
    from grasplens.objects import describe, load_object

    obj = load_object(object_spec, mass=mass, density=density, decomposition=decomposition)
    info = describe(obj)
    if as_json:
        echo_json(info)
        return
    ext = info["extents_m"]
    click.echo(f"object      {info['name']}   ({info['source']})")
    if info["mesh_file"] not in (None, info["source"]):
        click.echo(f"mesh        {info['mesh_file']}")
    click.echo(f"mass        {info['mass_kg']:.4g} kg ({MASS_ORIGINS[info['mass_source']]})")
    click.echo(f"volume      {info['volume_m3'] * 1e6:.4g} cm^3")
    click.echo(f"extents     {ext[0]:.4f} x {ext[1]:.4f} x {ext[2]:.4f} m")
    kinds = ", ".join(f"{n} {k}" for k, n in info["collision_part_kinds"].items())
    click.echo(f"collision   {info['n_collision_parts']} parts ({kinds})")
    click.echo("stable poses (context table:K uses pose K):")
    for pose in info["stable_poses"]:
        click.echo(f"  table:{pose['index']:<3} probability {pose['probability']:.3f}")
