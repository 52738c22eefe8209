"""The ``grasplens`` command: one subcommand per step, each with --help and examples.

Errors a user can cause (a wrong name, path or value) end the command with one line naming the
problem and a non-zero exit status, never a traceback. The work is done by the library; this
package only parses options, shows progress and prints results.

:mod:`~grasplens.cli.common` holds the root group :data:`cli`, the shared options and output
formats and :func:`main`; each command group has its own module, imported when one of its
commands is run or listed (``grasplens.cli.common.COMMANDS``): :mod:`~grasplens.cli.objects`
(``objects``), :mod:`~grasplens.cli.simulate` (``simulate``, ``robustness``),
:mod:`~grasplens.cli.db` (``db``), :mod:`~grasplens.cli.transfer` (``transfer``),
:mod:`~grasplens.cli.learn` (``metrics``, ``train``, ``explain``), :mod:`~grasplens.cli.sweep`
(``sweep``), :mod:`~grasplens.cli.fnn` (``train-fnn``, ``predict``, ``best``),
:mod:`~grasplens.cli.export` (``export``), :mod:`~grasplens.cli.plan` (``plan``),
:mod:`~grasplens.cli.plan_session` (``plan-session``), :mod:`~grasplens.cli.reproduce`
(``reproduce``) and :mod:`~grasplens.cli.report` (``report``, ``demo``).
"""

from grasplens.cli.common import cli, main

__all__ = ["main", "cli"]
