"""The CLI tests' one way to run a command in-process: ``run(capsys, argv)`` gives the exit
status and what it printed on stdout and stderr (what was printed before is dropped)."""

from __future__ import annotations

from grasplens.cli import main

__all__ = ["run"]


def run(capsys, argv: list[str]) -> tuple[int, str, str]:
    capsys.readouterr()  # drop anything printed before
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err
