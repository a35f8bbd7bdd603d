"""Ctrl-C and SIGTERM through a compiled solver call.

CasADi polls for signals while IPOPT iterates and, when Python's handler raises
(``KeyboardInterrupt``), ends the solve and turns the exception into a solver status
(``User_Requested_Stop``) or a ``RuntimeError``: the interrupt would count as a solver
failure and the run go on. :func:`interrupts_kept` installs, for the call, a handler that
notes the signal before aborting the solve, and hands the signal to the handler it replaced
once the call is over, so ``KeyboardInterrupt`` (or a deferral, or SIGTERM's handler) happens
in Python, where it belongs.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

KEPT = (signal.SIGINT, signal.SIGTERM)
"""Signals kept through a solver call (where their handler is Python's)."""


class _Abort(KeyboardInterrupt):
    """Raised inside the solver call to end it; what it ends is handled after the call."""


@contextmanager
def interrupts_kept() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM (where a Python handler is installed: never
    over ``SIG_IGN`` or ``SIG_DFL``, so a worker that ignores SIGINT still does) are
    noted and end the block's solver call; after it, each noted signal goes to the handler
    it replaced (``KeyboardInterrupt`` for SIGINT's default). Outside the main thread it
    does nothing (handlers cannot be installed there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous: dict[int, Any] = {}

    def note(signum: int, frame: Any) -> None:
        noted.append(signum)
        raise _Abort

    for sig in KEPT:
        handler = signal.getsignal(sig)
        if callable(handler):
            previous[sig] = handler
            signal.signal(sig, note)
    try:
        yield
    except _Abort:
        pass  # the solver let it through: handled below, like a swallowed one
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in dict.fromkeys(noted):  # each once, in order; over a failed status
            previous[signum](signum, None)
