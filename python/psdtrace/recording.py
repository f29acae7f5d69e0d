"""Recordings: HDF5 files readable without psdtrace (h5py, MATLAB's h5read).

A recording is a set of groups of equal-length datasets (``telemetry``, ``psd``, ``follower``,
``truth``, ...) plus root attributes (``format``, ``format_version``, ``psdtrace_version``) and
text datasets (``config`` — the TOML used, ``calibration`` — the calibration map as JSON). The
layout is documented in the README.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping

import numpy as np

from psdtrace.errors import InputError, deprecated

FORMAT = "psdtrace-recording"
#: 2: the tool centre is named ``tool_centre`` everywhere (``telemetry/encoder_tool_centre``,
#: ``truth/tool_centre``; format 1 said ``encoder_tip`` and ``tip``). :func:`load` reads 1 and 2.
FORMAT_VERSION = 2
#: datasets renamed since an older format: version -> {group: {old name: new name}}; a recording
#: of that version is read under the new names, and the old names still answer (deprecated)
RENAMED = {1: {"telemetry": {"encoder_tip": "encoder_tool_centre"}, "truth": {"tip": "tool_centre"}}}
_OLD_NAMES = {group: {old: new for renames in RENAMED.values() for old, new in renames.get(group, {}).items()}
              for group in {group for renames in RENAMED.values() for group in renames}}


class MissingGroupError(InputError, KeyError):
    """A recording without a group a command needs (a hardware run has no ``truth`` or
    ``contour``): a KeyError for code that looks groups up, and a ValueError (one line, exit
    status 2) on the command line."""

    def __str__(self) -> str:  # KeyError's own would quote the message
        return str(self.args[0]) if self.args else ""


class Group(dict):
    """One group's datasets by name (a dict). A dataset's name from an older format (``tip``)
    still answers, with a one-line deprecation message, for one release."""

    def __init__(self, name: str, arrays: Mapping[str, np.ndarray] | None = None):
        super().__init__(arrays or {})
        self.name = name

    def _new_name(self, key):
        new = _OLD_NAMES.get(self.name, {}).get(key) if isinstance(key, str) else None
        if new is None or not super().__contains__(new):
            return None
        deprecated(f"recording dataset {self.name}/{key} is now {self.name}/{new}", once=True)
        return new

    def __missing__(self, key):
        new = self._new_name(key)
        if new is None:
            raise KeyError(key)
        return self[new]

    def get(self, key, default=None):
        if key in self:
            return super().get(key)
        new = self._new_name(key)
        return self[new] if new is not None else default


class Recording:
    """Groups of arrays and root attributes of a run; ``recording["truth"]["tool_centre"]``."""

    def __init__(self, groups: Dict[str, Dict[str, np.ndarray]] | None = None,
                 attrs: Dict[str, Any] | None = None, texts: Dict[str, str] | None = None):
        self.groups: Dict[str, Dict[str, np.ndarray]] = {
            name: arrays if isinstance(arrays, Group) else Group(name, arrays) for name, arrays in (groups or {}).items()}
        self.attrs: Dict[str, Any] = attrs or {}
        self.texts: Dict[str, str] = texts or {}
        self.source = "the recording"  #: the file it was loaded from (for messages)

    def __getitem__(self, group: str) -> Dict[str, np.ndarray]:
        try:
            arrays = self.groups[group]
        except KeyError:
            where = "" if self.source == "the recording" else f"{self.source}: "
            raise MissingGroupError(f"{where}the recording has no group {group!r} "
                                    f"(groups: {', '.join(self.groups)})") from None
        if not isinstance(arrays, Group):  # a group set after construction
            arrays = self.groups[group] = Group(group, arrays)
        return arrays

    def __contains__(self, group: str) -> bool:
        return group in self.groups


def save(path: str | os.PathLike, recording: Recording, inputs=()) -> None:
    """Write ``recording`` to ``path`` (HDF5) through the safe writer: the file image is built in
    memory (so h5py never closes a file on a full disk) and renamed into place atomically;
    ``inputs``: the command's input files, which the output must not be."""
    import io

    import h5py

    from psdtrace import __version__, safe_write

    path = os.fspath(path)
    safe_write.check_output(path, inputs, "recording")
    image = io.BytesIO()
    with h5py.File(image, "w") as handle:
        handle.attrs["format"] = FORMAT
        handle.attrs["format_version"] = FORMAT_VERSION
        handle.attrs["psdtrace_version"] = __version__
        for key, value in recording.attrs.items():
            if key not in ("format", "format_version", "psdtrace_version"):  # this file's, written above
                handle.attrs[key] = value
        for name, text in recording.texts.items():
            handle.create_dataset(name, data=text, dtype=h5py.string_dtype("utf-8"))
        for group_name, arrays in recording.groups.items():
            group = handle.create_group(group_name)
            for name, array in arrays.items():
                array = np.asarray(array)
                if array.dtype == bool:
                    array = array.astype(np.uint8)
                compression = "gzip" if array.size > 4096 else None
                group.create_dataset(name, data=array, compression=compression, compression_opts=1 if compression else None)
    safe_write.write_bytes(path, image.getbuffer(), inputs=inputs, what="recording")


def load(path: str | os.PathLike) -> Recording:
    """Read a recording written by :func:`save` (this format or an older one: its datasets are
    read under their current names, see :data:`RENAMED`)."""
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such recording")
    if os.path.isdir(path):
        raise ValueError(f"{path}: is a directory, not a recording")
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        detail = " ".join(str(error).split())  # HDF5's messages hold newlines: one line
        raise ValueError(f"{path}: not an HDF5 recording ({detail})") from None
    with handle:
        if handle.attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a psdtrace recording (format attribute missing)")
        version = int(handle.attrs.get("format_version", 0))
        if version > FORMAT_VERSION:
            raise ValueError(f"{path}: recording format {version} is newer than this psdtrace reads ({FORMAT_VERSION})")
        recording = Recording(attrs={key: _plain(value) for key, value in handle.attrs.items()})
        recording.source = path
        for name, item in handle.items():
            if isinstance(item, h5py.Group):
                renames = _renames_since(version).get(name, {})
                recording.groups[name] = Group(name, {renames.get(key, key): item[key][()] for key in item})
            else:
                value = item[()]
                recording.texts[name] = value.decode("utf-8") if isinstance(value, bytes) else str(value)
    return recording


def _renames_since(version: int) -> Dict[str, Dict[str, str]]:
    """{group: {old: new}} for a recording of ``version`` (every rename after it, in order)."""
    out: Dict[str, Dict[str, str]] = {}
    for since in sorted(v for v in RENAMED if v >= version):
        for group, names in RENAMED[since].items():
            out.setdefault(group, {}).update(names)
    return out


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return value


def groups_equal(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray]) -> bool:
    """True when two groups hold the same datasets with identical values."""
    return a.keys() == b.keys() and all(np.array_equal(a[key], b[key]) for key in a)
