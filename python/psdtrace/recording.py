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

FORMAT = "psdtrace-recording"
FORMAT_VERSION = 1


class Recording:
    """Groups of arrays and root attributes of a run; ``recording["truth"]["tip"]``."""

    def __init__(self, groups: Dict[str, Dict[str, np.ndarray]] | None = None,
                 attrs: Dict[str, Any] | None = None, texts: Dict[str, str] | None = None):
        self.groups: Dict[str, Dict[str, np.ndarray]] = groups or {}
        self.attrs: Dict[str, Any] = attrs or {}
        self.texts: Dict[str, str] = texts or {}
        self.source = "the recording"  #: the file it was loaded from (for messages)

    def __getitem__(self, group: str) -> Dict[str, np.ndarray]:
        try:
            return self.groups[group]
        except KeyError:
            raise KeyError(f"the recording has no group {group!r} (groups: {', '.join(self.groups)})") from None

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
    """Read a recording written by :func:`save`."""
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such recording")
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise ValueError(f"{path}: not an HDF5 recording ({error})") from None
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
                recording.groups[name] = {key: item[key][()] for key in item}
            else:
                value = item[()]
                recording.texts[name] = value.decode("utf-8") if isinstance(value, bytes) else str(value)
    return recording


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return value


def groups_equal(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray]) -> bool:
    """True when two groups hold the same datasets with identical values."""
    return a.keys() == b.keys() and all(np.array_equal(a[key], b[key]) for key in a)
