"""The README is a guide (<= 250 lines), the site builds strictly (no broken link), and the
generated references (configuration, recording format) match the code."""

import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from psdtrace import config

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def test_readme_is_a_short_guide():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    for heading in ("## Quick start", "## Trace your own contour", "## Describing your robot", "## The data path",
                    "## Commands"):
        assert heading in text
    assert "make demo" in text and "make test" in text and "docs/robot.md" in text
    for link in re.findall(r"\]\((docs/[^)#]+)", text):  # pages of other sessions may come later
        if not link.endswith(("robot.md", "calibration.md", "fusion.md", "deburring.md", "sweeps.md", "firmware.md")):
            assert (ROOT / link).exists(), f"README links to a missing {link}"
    assert (ROOT / "docs" / "images" / "fig6_step.png").exists()


def test_every_command_in_the_readme_table_exists():
    import argparse

    from psdtrace.commands import build_parser

    # the subcommands as typed (a module sweep_plot registers "sweep-plot")
    subparsers = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    table = [line for line in text.splitlines() if line.startswith("| `psdtrace ")]
    named = {line.split("`psdtrace ")[1].split()[0].rstrip("`") for line in table}
    assert named == set(subparsers.choices)


def test_mkdocs_strict_build(tmp_path):
    mkdocs = shutil.which("mkdocs", path=os.path.dirname(sys.executable)) or shutil.which("mkdocs")
    if mkdocs is None:
        pytest.fail("mkdocs is not installed (it is in the test dependencies: mkdocs-material)")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    result = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "site" / "index.html").exists()
    home = (tmp_path / "site" / "index.html").read_text(encoding="utf-8")
    assert "Trace your own contour" in home  # the README is the home page


def test_every_docs_page_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for page in DOCS.rglob("*.md"):
        name = page.relative_to(DOCS).as_posix()
        assert name in nav, f"{name} is not in mkdocs.yml's nav"


def test_every_config_key_is_in_the_configuration_reference():
    page = (DOCS / "reference" / "configuration.md").read_text(encoding="utf-8")
    for section, key, _ in config.defaults_table():
        assert f"| `{key}` |" in page, f"[{section}] {key} missing from docs/reference/configuration.md"


def test_recording_inventory_is_current():
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import recording_table
    finally:
        sys.path.pop(0)
    page = (DOCS / "reference" / "recording.md").read_text(encoding="utf-8")
    generated = recording_table.inventory()
    assert generated in page, "docs/reference/recording.md is stale: run tools/recording_table.py --write"


@pytest.mark.slow
def test_the_readme_python_walkthrough_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    printed = []
    namespace = {"print": lambda *args: printed.append(args)}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    rms, unreachable = printed[-1]
    assert rms < 0.002 and len(unreachable) == 2  # the pocket's two concave corners
    assert (tmp_path / "pocket.h5").exists()
