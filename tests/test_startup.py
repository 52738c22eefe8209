"""A command imports what it needs when it needs it (issue 17, "Start in a blink").

Each check runs a fresh interpreter and reads its ``sys.modules``: ``import grasplens`` loads
nothing heavy, importing the simulator's entry points and running a built-in object through
``grasplens simulate`` load none of trimesh, networkx, shapely, pandas, scikit-learn, matplotlib,
torch or Ray, and a run on a mesh file loads trimesh but not pandas, scikit-learn or matplotlib.
A failure names each module that got in and the lines that imported it. Also here: every name a
package exports still imports (the packages re-export lazily) and every subcommand still has its
help (tests/objects/test_primitives.py checks that the numpy meshes that spare built-ins trimesh
are trimesh's, bit for bit). Timings are for bench/startup.py, not for tests.
"""

from __future__ import annotations

import ast
import importlib
import json
import os
import pkgutil
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest

import grasplens
from grasplens.cli import main
from grasplens.cli.common import COMMANDS, cli

#: What a run on a built-in object must not load: mesh tools (trimesh with networkx and
#: shapely), the analysis libraries and the optional ones.
NOT_FOR_A_RUN = ("trimesh", "networkx", "shapely", "pandas", "sklearn", "matplotlib", "torch",
                 "ray")  # fmt: skip
#: What a run on a mesh file must not load (trimesh, networkx, shapely and scipy it needs).
NOT_FOR_A_MESH_RUN = ("pandas", "sklearn", "matplotlib", "torch", "ray")
#: What ``import grasplens`` must not load: anything that takes time.
HEAVY = (*NOT_FOR_A_RUN, "numpy", "scipy", "mujoco", "pyarrow", "click", "rich")
#: The subpackages of grasplens.
PACKAGES = sorted(
    info.name for info in pkgutil.iter_modules(grasplens.__path__, "grasplens.") if info.ispkg
)

# Run first in each fresh interpreter: records, for each watched top-level module, the lines
# (outside importlib) that imported it first, then prints them as JSON after the code.
_WATCH = """
import json, sys, traceback
WATCHED = set({watched!r})
FIRST = {{}}

class _Watch:
    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top in WATCHED and top not in FIRST:
            stack = [f for f in traceback.extract_stack()[:-1] if "importlib" not in f.filename]
            FIRST[top] = [f"{{f.filename}}:{{f.lineno}}: {{f.line}}" for f in stack[-8:]]
        return None

sys.meta_path.insert(0, _Watch())
"""


def _imports(code: str, watched: tuple[str, ...], tmp_path: Path) -> dict[str, list[str]]:
    """{watched module: the lines that imported it} after ``code`` runs in a fresh process."""
    script = _WATCH.format(watched=sorted(watched)) + textwrap.dedent(code)
    script += "\nprint(json.dumps(FIRST))\n"
    env = {**os.environ, "GRASPLENS_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def _report(found: dict[str, list[str]]) -> str:
    """Each module that got in, with the lines that imported it."""
    return "\n".join(f"{name} imported by:\n  " + "\n  ".join(lines)
                     for name, lines in found.items())  # fmt: skip


def _simulate(*argv: str) -> str:
    """Code that runs ``grasplens simulate ARGV`` in-process and fails on a non-zero status."""
    return f"""
    from grasplens.cli import main
    status = main(["simulate", *{list(argv)!r}])
    assert status == 0, status
    """


# ----------------------------------------------------------------------------- fresh processes
def test_import_grasplens_loads_nothing_heavy(tmp_path):
    found = _imports("import grasplens", HEAVY, tmp_path)
    assert not found, _report(found)


def test_grasplens_help_loads_no_numerical_library(tmp_path):
    code = """
    from grasplens.cli import main
    assert main(["--help"]) == 0
    """
    found = _imports(code, tuple(m for m in HEAVY if m not in ("click", "rich")), tmp_path)
    assert not found, _report(found)


def test_the_simulator_packages_load_nothing_heavy(tmp_path):
    found = _imports("import grasplens.runner, grasplens.sim", HEAVY, tmp_path)
    assert not found, _report(found)


def test_no_package_loads_an_optional_library_when_imported(tmp_path):
    # objects, database and quality bind the names that are also submodules' at once (numpy,
    # pyarrow); the rest load nothing until a name is used.
    code = "\n".join(f"import {name}" for name in PACKAGES)
    found = _imports(code, NOT_FOR_A_RUN, tmp_path)
    assert not found, _report(found)


def test_the_simulator_entry_points_load_no_optional_library(tmp_path):
    code = """
    from grasplens.runner import RunConfig, simulate
    from grasplens.sim import run_batch, build_scene, SurfaceSampler
    from grasplens.objects import load_object
    """
    found = _imports(code, NOT_FOR_A_RUN, tmp_path)
    assert not found, _report(found)


def test_a_run_on_built_in_primitives_loads_no_optional_library(tmp_path):
    argv = ("box", "sphere:0.03", "cylinder", "--hypotheses", "3", "--out", str(tmp_path / "db"))
    found = _imports(_simulate(*argv), NOT_FOR_A_RUN, tmp_path)
    assert not found, _report(found)


def test_a_run_on_the_mug_or_on_a_table_needs_trimesh_only_the_first_time(tmp_path):
    # The mug's mesh (booleans) and the stable poses are made by trimesh once, then cached.
    argv = ("mug", "box", "--context", "table:0", "--hypotheses", "3", "--out")
    first = _imports(_simulate(*argv, str(tmp_path / "first")), NOT_FOR_A_RUN, tmp_path)
    assert "trimesh" in first  # the cache was empty
    found = _imports(_simulate(*argv, str(tmp_path / "again")), NOT_FOR_A_RUN, tmp_path)
    assert not found, _report(found)


def _prism(path: Path) -> Path:
    """A closed hexagonal prism (3 cm radius, 10 cm tall) as an OBJ file."""
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    lines = [f"v {0.03 * np.cos(a):.6f} {0.03 * np.sin(a):.6f} {z}" for z in (-0.05, 0.05)
             for a in angles]  # fmt: skip
    lines += ["v 0 0 -0.05", "v 0 0 0.05"]
    for k in range(6):
        a, b = k + 1, (k + 1) % 6 + 1
        lines += [f"f {a} {b} {b + 6}", f"f {a} {b + 6} {a + 6}", f"f 13 {b} {a}",
                  f"f 14 {a + 6} {b + 6}"]  # fmt: skip
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_mesh_run_loads_trimesh_but_not_pandas_sklearn_or_matplotlib(tmp_path):
    mesh = _prism(tmp_path / "prism.obj")
    argv = (str(mesh), "--mass", "0.2", "--hypotheses", "3", "--out", str(tmp_path / "db"))
    found = _imports(_simulate(*argv), (*NOT_FOR_A_MESH_RUN, "trimesh"), tmp_path)
    assert "trimesh" in found  # it reads and repairs the file
    unwanted = {name: lines for name, lines in found.items() if name != "trimesh"}
    assert not unwanted, _report(unwanted)


# --------------------------------------------------------------------- lazy re-exports and CLI
@pytest.mark.parametrize("name", PACKAGES)
def test_every_exported_name_imports_as_the_object_its_module_defines(name):
    package = importlib.import_module(name)
    exports = getattr(package, "_EXPORTS", {})
    # A submodule named like an export sets the package attribute to itself when first
    # imported: import those first, so a name bound to the wrong thing shows.
    for info in pkgutil.iter_modules(package.__path__):
        if info.name in package.__all__:
            importlib.import_module(f"{name}.{info.name}")
    for export in package.__all__:
        value = getattr(package, export)
        assert not isinstance(value, types.ModuleType), f"{name}.{export} is a module"
        if export in exports:
            assert value is getattr(importlib.import_module(exports[export]), export)
    namespace: dict[str, object] = {}
    exec(f"from {name} import *", namespace)  # every name of __all__
    assert set(package.__all__) <= set(namespace)


@pytest.mark.parametrize("name", PACKAGES)
def test_the_lazy_table_and_the_type_checking_imports_agree(name):
    package = importlib.import_module(name)
    exports = getattr(package, "_EXPORTS", None)
    if exports is None:
        pytest.skip(f"{name} imports its names eagerly")
    tree = ast.parse(Path(package.__file__).read_text(encoding="utf-8"))
    typed: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for stmt in node.body:
                if isinstance(stmt, ast.ImportFrom) and stmt.module:
                    typed.update({alias.name: stmt.module for alias in stmt.names})
    assert typed == exports
    eager = set(package.__all__) - set(exports)
    assert all(package.__dict__.get(n) is not None for n in eager), eager


def test_the_command_table_names_every_command_the_modules_define():
    for module in set(COMMANDS.values()):
        importlib.import_module(f"grasplens.cli.{module}")
    assert set(dict.keys(cli.commands)) == set(COMMANDS)


def test_grasplens_help_lists_every_command_with_its_short_help(capsys):
    assert main(["--help"]) == 0
    listed = {}
    for line in capsys.readouterr().out.split("Commands:")[1].splitlines():
        if line.strip():
            name, _, text = line.strip().partition(" ")
            listed[name] = text.strip()
    assert sorted(listed) == sorted(COMMANDS)
    for name, text in listed.items():  # the first sentence of the docstring, maybe cut
        full = cli.commands[name].get_short_help_str(limit=1000)
        assert text and full.startswith(text.removesuffix("...")), (name, text, full)


def _subcommands() -> list[tuple[str, ...]]:
    paths = []
    for name in sorted(COMMANDS):
        command = cli.commands[name]
        paths.append((name,))
        if hasattr(command, "commands"):
            paths += [(name, sub) for sub in sorted(command.commands)]
    return paths


@pytest.mark.parametrize("path", _subcommands(), ids=" ".join)
def test_every_subcommand_has_its_help(path, capsys):
    assert main([*path, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"Usage: grasplens {' '.join(path)} ")
