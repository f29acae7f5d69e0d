"""The one safe writer: every file psdtrace writes goes through :func:`atomic_output`.

A new file is written to a temporary in the target's own directory, flushed and fsync'ed, then
renamed over the target (and the directory fsync'ed), so a reader sees either the old file or the
whole new one, never half of it. Before anything is written the target is checked:

* a directory, a device node, a FIFO or a socket as the output is refused (:class:`OutputRefused`,
  a ``ValueError``: one line, exit status 2 on the command line);
* a symlink is written *through*: its target is replaced, atomically, and the link stays;
* an output that is one of the command's inputs (``inputs=``; the same file by
  :func:`os.path.samefile`, so hard links and symlinks count) is refused.

On any failure (an exception in the caller's block, a full disk, a permission error) the old file
is left intact and the temporary is removed. A write error is re-raised as :class:`WriteError`, an
``OSError`` with one line naming the file; a full disk (``ENOSPC``/``EDQUOT``) as its subclass
:class:`DiskFullError` (exit status 1 on the command line).

HDF5: h5py's close on a full disk can crash the process, so :func:`psdtrace.recording.save`
builds the file image in memory and writes its bytes through :func:`atomic_output`.

The streamed raw logs (``.psdlog``) are not renamed into place (they must survive a crash while
they grow); they use :func:`check_output` for the same checks and are opened exclusively.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import stat
import tempfile
from typing import IO, Any, Iterable, Iterator, Mapping, Sequence

from psdtrace.errors import PsdtraceError

__all__ = [
    "OutputRefused", "WriteError", "DiskFullError", "check_output", "describe_os_error", "atomic_output",
    "write_bytes", "write_text", "write_json", "write_csv", "save_figure",
]

_DISK_FULL = {errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)}

class OutputRefused(PsdtraceError, ValueError):
    """The output path is not a place psdtrace writes to (a directory, a device, an input)."""


class WriteError(OSError):
    """Writing an output failed; the old file (if any) is intact and no temporary is left."""

    def __str__(self) -> str:
        return self.strerror or super().__str__()


class DiskFullError(WriteError):
    """No space left on the output's file system."""


def _describe(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_output(path: str | os.PathLike[str], inputs: Iterable[Any] = (), what: str = "output") -> str:
    """The path to write for ``path`` (a symlink resolved to its target), after refusing a
    directory, a device node, a missing directory or one of ``inputs`` (``None`` entries are
    skipped) with one :class:`OutputRefused` line."""
    shown = os.fspath(path)
    if not shown:
        raise OutputRefused(f"the {what} path is empty")
    target = os.path.realpath(shown) if os.path.islink(shown) else os.path.abspath(shown)
    if shown.endswith(os.sep) or (os.path.lexists(target) and os.path.isdir(target)):
        raise OutputRefused(f"{shown}: is a directory; give a file name for the {what}")
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise OutputRefused(f"{shown}: cannot use as the {what} ({error.strerror or error})") from None
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputRefused(f"{shown}: is {_describe(mode)}; psdtrace writes only regular files")
    directory = os.path.dirname(target)
    if not os.path.isdir(directory):
        raise OutputRefused(f"{shown}: directory {os.path.dirname(shown) or directory} does not exist")
    for given in inputs:
        if given is None:
            continue
        given = os.fspath(given)
        if mode is not None and os.path.exists(given) and _same_file(given, target):
            raise OutputRefused(f"{shown}: the {what} is the input {given}; give another output path")
        if mode is None and os.path.abspath(given) == target:
            raise OutputRefused(f"{shown}: the {what} is the input {given}; give another output path")
    return target


def _wrap(error: OSError, shown: str) -> WriteError:
    if isinstance(error, WriteError):
        return error
    reason = error.strerror or str(error) or type(error).__name__
    kind = DiskFullError if error.errno in _DISK_FULL else WriteError
    wrapped = kind(error.errno, f"{shown}: cannot write ({reason}); the previous file, if any, is unchanged")
    return wrapped


def describe_os_error(error: OSError) -> str:
    """One line for an OSError: the message of psdtrace's own errors, else ``PATH: reason``."""
    if isinstance(error, WriteError) or not error.strerror:
        return str(error).splitlines()[0] if str(error) else type(error).__name__
    where = error.filename if error.filename is not None else ""
    if error.filename2 is not None:
        where = f"{where} -> {error.filename2}"
    return f"{where}: {error.strerror}" if where else error.strerror


def _fsync_directory(directory: str) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], *, inputs: Iterable[Any] = (), binary: bool = True,
                  as_path: bool = False, what: str = "output") -> Iterator[Any]:
    """Write ``path`` atomically. Yields a file object (``binary`` or UTF-8 text with ``\\n``
    newlines) or, with ``as_path=True``, the path of the temporary (same directory and suffix as
    the target) for libraries that open files themselves. On leaving the block normally the
    temporary is fsync'ed and renamed over the target; on any exception it is removed, the
    target is untouched and the error re-raised (an OSError as :class:`WriteError`)."""
    shown = os.fspath(path)
    target = check_output(shown, inputs, what)
    directory, name = os.path.split(target)
    suffix = os.path.splitext(name)[1]
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=f".tmp{suffix}", dir=directory)
    except OSError as error:
        raise _wrap(error, shown) from None
    handle: IO[Any] | None = None
    try:
        try:
            existing = os.stat(target).st_mode & 0o7777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            existing = 0o666 & ~umask
        os.fchmod(fd, existing)
        if as_path:
            os.close(fd)
            fd = -1
            yield temporary
            fd = os.open(temporary, os.O_RDONLY)
            os.fsync(fd)
            os.close(fd)
            fd = -1
        else:
            handle = os.fdopen(fd, "wb") if binary else open(fd, "w", encoding="utf-8", newline="")
            fd = -1
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
            handle.close()
        os.replace(temporary, target)
        temporary = ""
        _fsync_directory(directory)
    except OSError as error:
        raise _wrap(error, shown) from None
    finally:
        if handle is not None and not handle.closed:
            try:
                handle.close()
            except OSError:  # the close of a file on a full disk: the temporary goes anyway
                pass
        if fd >= 0:
            os.close(fd)
        if temporary:
            try:
                os.unlink(temporary)
            except OSError:
                pass


def write_bytes(path, data: bytes | bytearray | memoryview, *, inputs: Iterable[Any] = (), what: str = "output") -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path, inputs=inputs, what=what) as handle:
        handle.write(data)


def write_text(path, text: str, *, inputs: Iterable[Any] = (), what: str = "output") -> None:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path, inputs=inputs, binary=False, what=what) as handle:
        handle.write(text)


def json_number(value) -> float | None:
    """A number for JSON: a float, or None (null) where it is not finite (JSON has no NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None, recursively (mappings, lists)."""
    if isinstance(value, float):
        return json_number(value)
    if isinstance(value, Mapping):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    return value


def write_json(path, document: Any, *, inputs: Iterable[Any] = (), what: str = "output", indent: int = 2,
               allow_nan: bool = False) -> None:
    """Write ``document`` as JSON (a trailing newline; NaN refused unless ``allow_nan``)."""
    text = json.dumps(document, indent=indent, allow_nan=allow_nan) + "\n"
    write_text(path, text, inputs=inputs, what=what)


def write_csv(path, header: Sequence[str], rows: Iterable[Sequence[Any]], *, inputs: Iterable[Any] = (),
              what: str = "output", float_format: str = ".9g") -> None:
    """Write a CSV with ``header`` and ``rows`` (floats as ``float_format``) atomically."""
    def cell(value: Any) -> str:
        if isinstance(value, float) or hasattr(value, "dtype") and getattr(value.dtype, "kind", "") == "f":
            return format(float(value), float_format)
        return str(value)

    lines = [",".join(header)]
    lines.extend(",".join(cell(value) for value in row) for row in rows)
    write_text(path, "\n".join(lines) + "\n", inputs=inputs, what=what)


def save_figure(figure, path, *, inputs: Iterable[Any] = (), dpi: float | None = None, what: str = "figure", **kwargs) -> None:
    """``figure.savefig`` through :func:`atomic_output` (format from the target's suffix)."""
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    with atomic_output(path, inputs=inputs, what=what) as handle:
        figure.savefig(handle, format=fmt, dpi=dpi, **kwargs)
