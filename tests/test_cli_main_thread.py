"""``grasplens.cli.main`` called from a thread other than the main one (a program embedding the
CLI): Python refuses signal handlers there, so main must not try to turn SIGTERM into Ctrl-C."""

from __future__ import annotations

import signal
import threading

from grasplens.cli import main


def test_main_runs_in_a_thread_and_leaves_the_sigterm_handler_alone(capsys):
    before = signal.getsignal(signal.SIGTERM)
    codes: list[int] = []
    errors: list[BaseException] = []

    def call() -> None:
        try:
            codes.append(main(["reproduce", "--help"]))
        except BaseException as exc:  # noqa: BLE001 - the thread must report what it raised
            errors.append(exc)

    thread = threading.Thread(target=call)
    thread.start()
    thread.join(timeout=60)
    assert not errors, errors
    assert codes == [0]
    assert "context-transfer" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGTERM) is before
