"""Lines for the person running a study, on stderr, that do not break a progress bar."""

from __future__ import annotations

import sys


def say(msg: str) -> None:
    """A line on stderr that does not break the progress bar."""
    from tqdm import tqdm

    tqdm.write(msg, file=sys.stderr)
