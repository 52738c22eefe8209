"""What every ``grasplens`` subcommand shares: the root group, the options used in more than one
place, the output formats (JSON, progress bar, one-line warnings) and :func:`main`, which turns
errors into one line and an exit status.

It holds no command; each command group has its own module in this package, which registers
its commands on :data:`cli` when it is imported. :data:`COMMANDS` says which module defines
which command, and :class:`LazyGroup` imports a module only when one of its commands is run or
its help is shown, so ``grasplens simulate`` never loads the code of ``grasplens plan``
(``grasplens --help``, which lists them all, loads every command module: only click).
"""

from __future__ import annotations

import functools
import importlib
import json
import signal
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO, TypeVar, cast

import click

from grasplens.errors import GraspLensError

if TYPE_CHECKING:
    from rich.progress import Progress as RichProgress
    from rich.progress import TaskID

__all__ = [
    "COMMANDS",
    "CONTEXT_HELP",
    "EXIT_ERROR",
    "EXIT_USAGE",
    "LazyGroup",
    "Progress",
    "cli",
    "context_filter_option",
    "contexts_option",
    "echo_json",
    "main",
    "one_line_warning",
    "progress_option",
    "renamed",
    "shows_database_warnings",
    "table_out",
]

EXIT_USAGE = 2
EXIT_ERROR = 1

F = TypeVar("F", bound=Callable[..., Any])

#: Every ``grasplens`` subcommand and the module of this package that defines it.
COMMANDS: dict[str, str] = {
    "best": "fnn",
    "db": "db",
    "demo": "report",
    "explain": "learn",
    "export": "export",
    "metrics": "learn",
    "objects": "objects",
    "plan": "plan",
    "plan-session": "plan_session",
    "predict": "fnn",
    "report": "report",
    "reproduce": "reproduce",
    "robustness": "simulate",
    "simulate": "simulate",
    "sweep": "sweep",
    "train": "learn",
    "train-fnn": "fnn",
    "transfer": "transfer",
}


class _Commands(dict[str, click.Command]):
    """The subcommands registered so far; looking one up that is not (``commands[name]``)
    imports its module, whose decorators register it here."""

    def __missing__(self, name: str) -> click.Command:
        if name not in COMMANDS:
            raise KeyError(name)
        importlib.import_module(f"grasplens.cli.{COMMANDS[name]}")
        return dict.__getitem__(self, name)


class LazyGroup(click.Group):
    """A click group whose subcommands (:data:`COMMANDS`) are imported when first looked up."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.commands = _Commands(self.commands)

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*COMMANDS, *self.commands})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS and cmd_name not in self.commands:
            return None
        return self.commands[cmd_name]  # imports the command's module the first time

    def resolve_command(
        self, ctx: click.Context, args: list[str]
    ) -> tuple[str | None, click.Command | None, list[str]]:
        if args and self.get_command(ctx, args[0]) is None:  # a typo: every command may be
            for name in COMMANDS:  # the "Did you mean" click suggests, so load them all
                self.get_command(ctx, name)
        return super().resolve_command(ctx, args)


@click.group(
    cls=LazyGroup,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
)
@click.version_option(package_name="grasplens")
def cli() -> None:
    """grasplens: how likely a grasp is to hold, why, and whether it transfers between contexts.

    \b
    Examples:
      grasplens demo --out demo-out
      grasplens objects list
      grasplens simulate mug --context free_float --context table:0 --hypotheses 500 --out mug-db
      grasplens db summary mug-db
      grasplens transfer mug-db --source free_float
      grasplens train soft-db --features q1,q2 --out models
    """


# --------------------------------------------------------------------------------------- options
#: Help of the contexts a run simulates; the one place that lists the context kinds.
CONTEXT_HELP = (
    "free_float, table:K (on a table), bin:K (inside an open box), shelf:K (a board above), or "
    "a context file path/to/context.toml. K: the K-th most probable stable pose. Repeatable."
)

#: ``--context`` of the commands that simulate: the contexts of a run (repeatable).
contexts_option = click.option("--context", "contexts", multiple=True, help=CONTEXT_HELP)

#: ``--progress/--no-progress`` of every command that can run for seconds: a bar on stderr.
progress_option = click.option(
    "--progress/--no-progress",
    default=True,
    show_default=True,
    help="Show a progress bar on stderr.",
)

#: ``--context`` of the commands that read stored trials: keep one context's trials.
context_filter_option = click.option(
    "--context", default=None, help="Use the trials of this context only."
)


# ---------------------------------------------------------------------------------------- output
def echo_json(data: Any) -> None:
    """Print ``data`` as indented JSON; numpy scalars and arrays become numbers and lists."""
    click.echo(json.dumps(data, indent=2, default=_json_default))


def _json_default(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


class Progress:
    """A rich progress bar with a rate (``unit``/s) and ETA, on stderr; called as
    ``bar(done, total)``; it is drawn from the first call on. Leaving it with an error erases
    it, so only the error line remains.
    Not ``enabled`` (``--no-progress``), it does nothing and rich is not imported."""

    def __init__(self, description: str, enabled: bool = True, *, unit: str = "trials") -> None:
        self._description = description
        self._unit = unit
        self._task: TaskID | None = None
        self._start = 0.0
        self._progress: RichProgress | None = _rich_progress() if enabled else None

    def __enter__(self) -> Progress:
        return self  # the bar starts at its first update: an error before it prints nothing

    def __exit__(self, *exc: Any) -> None:
        if self._progress is None or self._task is None:
            return
        if exc[0] is not None and not issubclass(exc[0], KeyboardInterrupt | click.Abort):
            # An error (e.g. a context the object has no pose for, found after the first
            # ``bar(0, total)``): erase the bar so the error line is all the user sees. After
            # a Ctrl-C the bar stays: it shows how far the run got.
            self._progress.live.transient = True
        self._progress.__exit__(*exc)

    def __call__(self, done: int, total: int) -> None:
        if self._progress is None:
            return
        if self._task is None:
            self._progress.__enter__()
            self._task = self._progress.add_task(self._description, total=total, rate="")
            self._start = time.perf_counter()
        elapsed = time.perf_counter() - self._start
        per_second = done / elapsed if elapsed > 0 and done else 0.0
        rate = f"{per_second:.{0 if per_second >= 10 else 1}f} {self._unit}/s" if done else ""
        self._progress.update(self._task, completed=done, total=total, rate=rate, refresh=True)


def _rich_progress() -> RichProgress:
    """The bar's rich Progress (rich is imported here, on use)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.progress import Progress as RichProgress

    return RichProgress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        # Redrawn on each update instead of by a refresh thread: a process without extra
        # threads can fork its workers (see grasplens.runner.local.start_method).
        auto_refresh=False,
    )


def renamed(
    old: str,
    new: str,
    old_value: Any,
    new_value: Any,
    default: Any = None,
    notes: list[str] | None = None,
) -> Any:
    """The value of an option given under its old spelling ``old`` (hidden, kept working) or
    its new one ``new``; both at once is a usage error. The line that tells the new name goes
    to ``notes`` when given (for the command to print once its checks passed, so a refused
    command prints its error alone), else to stderr at once."""
    if old_value is None:
        return new_value
    if new_value != default:
        raise click.UsageError(f"{old} and {new} are one option; give {new} only")
    if notes is None:
        click.echo(f"note: {old} is now {new}", err=True)
    else:
        notes.append(f"note: {old} is now {new}")
    return old_value


def table_out(out: Path | None, suffixes: tuple[str, ...], default_name: str) -> Path | None:
    """Where a command's ``--out`` table goes: a file with one of ``suffixes`` (".csv", ...) as
    given, else ``out/default_name`` in a folder (made by the writer); an existing file of
    another kind is a usage error. None (no ``--out``) stays None."""
    if out is None or out.suffix.lower() in suffixes:
        return out
    if out.exists() and not out.is_dir():
        kinds = " or ".join(suffixes)
        raise click.BadParameter(
            f"'{out}' is a file that is not {kinds}; expected a {kinds} file or a folder "
            f"(created; it gets {default_name})",
            param_hint="--out",
        )
    return out / default_name


def shows_database_warnings(func: F) -> F:
    """Run a command that reads databases so that each IncompleteDatabaseWarning of its reads
    is one ``warning:`` line on stderr, printed once however often the database is read."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from grasplens.errors import IncompleteDatabaseWarning

        shown: set[str] = set()
        with warnings.catch_warnings():
            previous = warnings.showwarning

            def show(
                message: Warning | str,
                category: type[Warning],
                filename: str,
                lineno: int,
                file: TextIO | None = None,
                line: str | None = None,
            ) -> None:
                if not issubclass(category, IncompleteDatabaseWarning):
                    previous(message, category, filename, lineno, file, line)
                elif str(message) not in shown:
                    shown.add(str(message))
                    click.echo(f"warning: {message}", err=True)

            warnings.showwarning = show
            warnings.simplefilter("always", IncompleteDatabaseWarning)
            return func(*args, **kwargs)

    return cast(F, wrapper)


def one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    """A warning as ``warning: MESSAGE``, for :data:`warnings.formatwarning`."""
    return f"warning: {message}\n"


# ------------------------------------------------------------------------------------------ main
def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    # A warning is one line for a person, not Python's file:line and source excerpt.
    warnings.formatwarning = one_line_warning
    # SIGTERM (a cluster's scheduler, `kill`) ends a run as Ctrl-C does: what was committed
    # stays, and the user is told how to go on. Python lets only the main thread set a handler;
    # called from another (a program embedding the CLI), the process keeps its own.
    if threading.current_thread() is not threading.main_thread():
        return _run(argv)
    previous_sigterm = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _run(argv)
    finally:
        signal.signal(signal.SIGTERM, previous_sigterm)


def _interrupt(signum: int, frame: object) -> None:
    """Turn SIGTERM into the KeyboardInterrupt a Ctrl-C raises."""
    raise KeyboardInterrupt


def _run(argv: list[str] | None) -> int:
    try:
        # A command ending with ctx.exit(code) (db verify's statuses) returns the code here.
        status = cli.main(args=argv, prog_name="grasplens", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.ClickException as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except GraspLensError as exc:
        click.echo(f"error: {exc}", err=True)
        return EXIT_ERROR
    except (KeyboardInterrupt, click.Abort):  # click turns a Ctrl-C into Abort; SIGTERM too
        click.echo("interrupted; rerun the same command to resume", err=True)
        return 130
    return status if type(status) is int else 0
