"""Stop a long computation on SIGINT, SIGTERM or SIGHUP without losing work, from a program's first
line on.

The first signal sets a flag that the computation polls (:func:`requested`) and says so in one
line; the computation finishes what it must to keep its work (a generation and its checkpoint)
and returns. A second signal runs the abort callbacks (:func:`on_abort`: release the run
folder's lock, say) and exits at once with status 130, without a traceback: every file is
written atomically, so what is on disk is what the last checkpoint wrote.

SIGHUP (the terminal was closed) stops the same way. Writes to a terminal that hung up fail (EIO),
so after SIGHUP each standard stream that was a terminal when the handlers were installed and is
one no longer goes to /dev/null; a SIGHUP ignored when the program starts (``nohup``) stays
ignored.

Python's default handler raises KeyboardInterrupt in whatever Python code runs when the signal
arrives; while JAX starts, that is often one of its garbage-collector callbacks, whose exceptions
are printed and dropped, and the program goes on as if no signal came. So a program installs
these handlers before it imports JAX (:func:`install`), and never relies on KeyboardInterrupt.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

_STOP = threading.Event()
_ABORT: list = []
_state = {"installed": False, "message": "stopping", "say": None, "ttys": ()}
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
EXIT_STATUS = 130


def requested() -> bool:
    return _STOP.is_set()


def request() -> None:
    """Ask the computation to stop at its next safe point (what the first signal does)."""
    _STOP.set()


def clear() -> None:
    _STOP.clear()


def _say(line: str) -> None:
    say = _state["say"]
    if say is not None:
        try:
            say(line)
            return
        except Exception:  # noqa: BLE001 - a progress bar that cannot write must not eat the line
            pass
    try:
        sys.stderr.write(line + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed or hung-up stream: the stop goes on regardless
        pass


def _ttys() -> tuple[int, ...]:
    return tuple(fd for fd in (0, 1, 2) if os.isatty(fd))


def _leave_terminal() -> None:
    """Point the standard streams whose terminal hung up at /dev/null (a hung-up terminal is no
    longer a tty to isatty; one that is still there, as after ``kill -HUP``, is kept)."""
    gone = [fd for fd in _state["ttys"] if not os.isatty(fd)]
    if not gone:
        return
    null = os.open(os.devnull, os.O_RDWR)
    try:
        for fd in gone:
            try:
                os.dup2(null, fd)
            except OSError:
                pass
    finally:
        os.close(null)


def _handle(signum, frame) -> None:
    name = signal.Signals(signum).name
    if _STOP.is_set():
        _say(f"{name} again: exiting now (the same command resumes from the last checkpoint)")
        for fn in reversed(list(_ABORT)):
            try:
                fn()
            except Exception:  # noqa: BLE001 - exiting anyway
                pass
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os._exit(EXIT_STATUS)
    _STOP.set()
    if signum == signal.SIGHUP:
        _leave_terminal()
    _say(f"{name}: {_state['message']}; send it again to exit at once")


def install(message: str | None = None, say=None) -> bool:
    """Handle SIGINT, SIGTERM and SIGHUP as above, for the rest of the process. ``message``: what the
    first signal's line says is happening; ``say``: how lines are written (default stderr).
    Only the main thread can install handlers: elsewhere this does nothing and returns False."""
    if message is not None:
        _state["message"] = message
    if say is not None:
        _state["say"] = say
    if threading.current_thread() is not threading.main_thread():
        return False
    if not _state["installed"]:
        _state["ttys"] = _ttys()
        for sig in SIGNALS:
            if not (sig == signal.SIGHUP and signal.getsignal(sig) == signal.SIG_IGN):
                signal.signal(sig, _handle)
        _state["installed"] = True
    return True


@contextmanager
def handling(message: str | None = None, say=None):
    """:func:`install` for the duration of a block, unless already installed for the process
    (then only the message and writer change). On leaving, handlers installed here are
    restored and the request is cleared."""
    old = {sig: signal.getsignal(sig) for sig in SIGNALS}
    mine = not _state["installed"]
    previous = dict(_state)
    installed = install(message, say)
    try:
        yield installed
    finally:
        _state.update(message=previous["message"], say=previous["say"])
        if mine and installed:
            for sig, handler in old.items():
                signal.signal(sig, handler)
            _state["installed"] = False
            _STOP.clear()


def on_abort(fn):
    """Call ``fn()`` if a second signal aborts the process; returns a function that unregisters it."""
    _ABORT.append(fn)
    return lambda: _ABORT.remove(fn) if fn in _ABORT else None
