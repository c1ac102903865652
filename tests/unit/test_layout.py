"""The README's layout block names the folders and modules that exist, and every one there is."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"<!-- layout -->\n```text\n(.*?)```\n<!-- /layout -->", re.S)


def _listed() -> set[str]:
    """The paths the block names: a top-level entry, or ``parent/child`` for an indented one."""
    block = BLOCK.search((ROOT / "README.md").read_text())
    assert block, "README.md has no layout block"
    paths, parent = set(), ""
    for line in block.group(1).splitlines():
        name = line.split()[0]
        if line.startswith("  "):
            paths.add(parent + name)
        else:
            parent = name if name.endswith("/") else ""
            paths.add(name)
    return paths


def _tracked_top_level() -> set[str]:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    tops = {f.split("/")[0] + ("/" if "/" in f else "") for f in files}
    return {t for t in tops if not t.startswith(".") and t.endswith("/")}


def test_every_listed_path_exists():
    for path in _listed():
        assert (ROOT / path).exists(), f"README layout names {path}, which does not exist"


def test_every_folder_and_engine_module_is_listed():
    listed = _listed()
    expected = set(_tracked_top_level()) | {"pyproject.toml"}
    for package in ("spiking_obs", "analysis"):
        for child in (ROOT / package).iterdir():
            if child.is_dir() and (child / "__init__.py").exists():
                expected.add(f"{package}/{child.name}/")
    expected |= {f"spiking_obs/{p.name}" for p in (ROOT / "spiking_obs").glob("*.py")
                 if not p.name.startswith("_")}
    missing = sorted(expected - listed)
    assert not missing, f"README layout does not list {missing}"
