"""The committed type stubs (python/psdtrace/_core.pyi, `make stubs`) cover the whole extension."""

import pathlib
import re

from psdtrace import _core

STUB = pathlib.Path(__file__).resolve().parents[2] / "python" / "psdtrace" / "_core.pyi"


def test_every_public_name_of_the_extension_has_a_stub():
    text = STUB.read_text()
    declared = set(re.findall(r"^(?:class|def) (\w+)", text, re.M)) | set(re.findall(r"^(\w+)\s*[:=]", text, re.M))
    public = {name for name in dir(_core) if not name.startswith("_")}
    missing = sorted(public - declared)
    assert not missing, f"stale stubs, run `make stubs`: missing {missing}"
