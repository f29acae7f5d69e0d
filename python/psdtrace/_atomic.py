"""Output files written whole or not at all: a temporary file in the target's directory, fsync,
rename over the target. (Stand-in until the project's shared safe writer lands; one place to
swap.)"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator


@contextlib.contextmanager
def output_path(path: str | os.PathLike) -> Iterator[str]:
    """Yields a temporary path beside ``path`` (same extension) to write to; on success it is
    fsynced and renamed onto ``path``; on an exception it is removed and ``path`` is untouched."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise FileNotFoundError(f"{path}: the directory {directory} does not exist")
    root, ext = os.path.splitext(os.path.basename(path))
    temporary = os.path.join(directory, f".{root}.partial-{os.getpid()}{ext}")
    try:
        yield temporary
        with open(temporary, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(temporary)
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    """``text`` (UTF-8) to ``path`` through :func:`output_path`."""
    with output_path(path) as temporary:
        with open(temporary, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
