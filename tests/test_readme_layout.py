"""The README's layout tree names every module of the project, each on its own line, under its
folder (issue 17: a newcomer finds each file's job there), and names nothing that is gone."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("propgc_env", "agents", "benchmarks", "scripts")


def layout_tree() -> set[str]:
    """The files the README's ``## Layout`` block lists, as paths from the checkout's root."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"^## Layout\n\n```\n(.*?)^```", text, re.S | re.M)
    assert block, "README.md has no ## Layout code block"
    listed, folders = set(), []
    for line in block.group(1).splitlines():
        name = line.split()[0] if line.strip() else ""
        if not name:
            continue
        depth = (len(line) - len(line.lstrip(" "))) // 2
        del folders[depth:]
        if name.endswith("/"):
            folders.append(name.rstrip("/"))
        else:
            listed.add("/".join([*folders, name]))
    return listed


def project_files() -> set[str]:
    files = set()
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*"):
            if path.suffix in (".py", ".sh") and "__pycache__" not in path.parts:
                files.add(path.relative_to(ROOT).as_posix())
    return files


def test_the_layout_tree_names_every_module_and_nothing_that_is_gone():
    listed, present = layout_tree(), project_files()
    assert sorted(present - listed) == [], "modules missing from the README's layout tree"
    assert sorted(listed - present) == [], "the README's layout tree names files that are not there"
