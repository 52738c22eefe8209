"""One voice (issue 22): no command's ``--help`` names a paper by the project's file names
("seed 001", "seed001", "shared/seeds/001_….txt"), which a user does not have and reads as a
random seed; papers are named by their short names (grasplens.report.papers.PAPERS).

Every command is walked, groups' subcommands included, so a new command is covered the day it is
added. The random seed (``--seed``, "Random seed of ...") is a different word and allowed.
"""

from __future__ import annotations

import re

import click
import pytest

from grasplens.cli.common import cli

#: "seed 001", "Seed 000", "(seed 003)", "seed001", "seed-002", "shared/seeds/...".
PAPER_FILE_NAME = re.compile(r"\bseed[\s_-]*0\d\d\b|shared/seeds", re.IGNORECASE)


def _commands(group: click.Group, ctx: click.Context) -> list[tuple[str, ...]]:
    paths: list[tuple[str, ...]] = []
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        assert command is not None, name
        paths.append((name,))
        if isinstance(command, click.Group):
            sub = click.Context(command, info_name=name, parent=ctx)
            paths += [(name, *rest) for rest in _commands(command, sub)]
    return paths


def _all_commands() -> list[tuple[str, ...]]:
    with click.Context(cli, info_name="grasplens") as ctx:
        return [(), *_commands(cli, ctx)]


def _help(path: tuple[str, ...]) -> str:
    """The full ``--help`` text of ``grasplens PATH``, hidden options' help included (a user
    never sees those, but they would be seen once made visible)."""
    ctx = click.Context(cli, info_name="grasplens")
    command: click.Command = cli
    for name in path:
        assert isinstance(command, click.Group)
        found = command.get_command(ctx, name)
        assert found is not None, path
        command = found
        ctx = click.Context(command, info_name=name, parent=ctx)
    options = " ".join(getattr(p, "help", None) or "" for p in command.params)
    return command.get_help(ctx) + "\n" + options


@pytest.mark.parametrize("path", _all_commands(), ids=lambda p: " ".join(p) or "grasplens")
def test_no_help_names_a_paper_by_its_file_name(path: tuple[str, ...]) -> None:
    text = _help(path)
    found = sorted({m.group(0) for m in PAPER_FILE_NAME.finditer(text)})
    assert not found, f"grasplens {' '.join(path)} --help says {found}; use the paper's short name"


def test_the_walk_reaches_every_command_and_subcommand() -> None:
    paths = _all_commands()
    for expected in (("report",), ("reproduce",), ("transfer",), ("demo",), ("simulate",)):
        assert expected in paths
    assert any(len(p) == 2 and p[0] == "db" for p in paths)  # a group's subcommands
    # The pattern catches the spellings that were seen, and not the random seed.
    assert PAPER_FILE_NAME.search("(seed 001, Table 2)") and PAPER_FILE_NAME.search("seed001")
    assert PAPER_FILE_NAME.search("shared/seeds/001_2fd0b248b3d1d9e3.txt")
    assert not PAPER_FILE_NAME.search("--seed 0: Random seed of every draw [default: 0]")
