"""Where a Rerun recording goes: the ``--rerun`` modes (``off | spawn | save:PATH |
connect[:URL]``) parsed, and whether a viewer window can open here. Without importing Rerun, so
that a sweep checks its mode before any compute and ``off`` never loads it.
"""

from __future__ import annotations

import os
import sys

MODES = "off | spawn | save:PATH | connect[:URL]"


class ViewerUnavailable(RuntimeError):
    """No viewer can be spawned here (no display, or no viewer executable); the message says
    what to use instead."""


def display_missing() -> str | None:
    """Why a native viewer window cannot open on this machine (None: it may). Linux needs an X11
    or Wayland display; other systems are assumed to have one."""
    if sys.platform.startswith("linux") and not any(
            os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")):
        return "no display here (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    return None


def parse_mode(mode: str) -> tuple[str, str | None]:
    """``off | spawn | save:PATH | connect[:URL]`` -> (kind, argument). Raises ValueError."""
    if not isinstance(mode, str):
        raise ValueError(f"rerun mode must be a string ({MODES}), got {mode!r}")
    kind, sep, arg = mode.partition(":")
    if kind in ("off", "spawn") and not sep:
        return kind, None
    if kind == "save":
        if not arg:
            raise ValueError(f"rerun mode 'save' needs a file: save:PATH (e.g. save:run.rrd); "
                             f"allowed: {MODES}")
        return kind, arg
    if kind == "connect":
        if sep and not arg.startswith(("rerun://", "rerun+http://", "rerun+https://")):
            raise ValueError(f"rerun mode connect:URL needs a rerun://, rerun+http:// or "
                             f"rerun+https:// URL ending in /proxy, got {arg!r}")
        return kind, arg or None
    raise ValueError(f"unknown rerun mode {mode!r}; allowed: {MODES}")
