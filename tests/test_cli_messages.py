"""The CLI as a person reads it (issue 15, section 3): ``--gripper`` help names the built-in
grippers, the unknown-object error names every built-in, a configuration error is the only line
printed (no progress bar before it), and errors are spelled ``error: `` throughout."""

from __future__ import annotations

import click
import pytest

from grasplens.grippers import GRIPPERS
from grasplens.objects.builtin import BUILTIN_OBJECTS, PLANAR_OBJECTS
from tests.cli_run import run


def only_error_line(capsys, argv: list[str]) -> str:
    code, out, err = run(capsys, argv)
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    return lines[0]


def test_gripper_help_lists_every_builtin_gripper(capsys):
    code, out, _ = run(capsys, ["simulate", "--help"])
    assert code == 0
    options = out[out.index("Options:") :]
    section = options[options.index("--gripper") :].split("\n  --")[0]
    for name in GRIPPERS:
        assert name in section, name
    assert "MJCF/URDF" in section


def test_unknown_object_error_lists_solid_and_flat_builtins(capsys, tmp_path):
    line = only_error_line(capsys, ["simulate", "teapot", "--out", str(tmp_path / "o")])
    assert "'teapot'" in line
    for name in (*BUILTIN_OBJECTS, *PLANAR_OBJECTS):
        assert name in line, name
    assert {"triangle", "star", "blob", "zigzag"} <= set(PLANAR_OBJECTS)


@pytest.mark.parametrize(
    "context",
    [
        "nope",  # refused before the run starts
        "table:99",  # found once the run has started and drawn its 0/N bar
    ],
)
def test_a_configuration_error_prints_only_the_error_line(capsys, tmp_path, context):
    argv = ["simulate", "mug", "--context", context, "--hypotheses", "10", "--workers", "1",
            "--out", str(tmp_path / "o")]  # fmt: skip
    line = only_error_line(capsys, argv)  # --progress is the default
    assert context in line
    assert "0/10" not in line


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "mug", "--hypotheses", "0", "--out", "x"],  # a click error
        ["transfer"],  # a missing argument
        ["nosuch"],  # an unknown command
    ],
)
def test_every_error_is_spelled_lower_case(capsys, argv):
    only_error_line(capsys, argv)


def test_a_bar_left_by_an_error_before_its_first_update_prints_nothing(capsys):
    from grasplens.cli.common import Progress

    with pytest.raises(ValueError), Progress("work"):
        raise ValueError("refused before any work")
    assert capsys.readouterr().err == ""  # the error line will be all the user sees


def test_an_old_option_spelling_gives_its_value_and_a_note(capsys):
    from grasplens.cli.common import renamed

    assert renamed("--k", "--neighbours", 5, 10, default=10) == 5
    assert capsys.readouterr().err == "note: --k is now --neighbours\n"
    notes: list[str] = []
    assert renamed("--k", "--neighbours", None, 7, default=10, notes=notes) == 7
    assert notes == []
    assert renamed("--k", "--neighbours", 5, 10, default=10, notes=notes) == 5
    assert notes == ["note: --k is now --neighbours"]
    with pytest.raises(click.UsageError, match="--k and --neighbours are one option"):
        renamed("--k", "--neighbours", 5, 7, default=10)
