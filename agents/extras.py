"""The optional packages of the ``train`` extra that agents/ can do without, each with the line
that says what is lost and what to install."""

from __future__ import annotations

import importlib.util

OPTIONAL: dict[str, tuple[tuple[str, ...], str]] = {
    "progress_bar": (("tqdm", "rich"), "no progress bar"),
    "tensorboard": (("tensorboard",), "no TensorBoard logs"),
    "mp4": (("imageio_ffmpeg",), "no mp4 writer, writing a GIF instead"),
}
"""Feature -> (modules it needs, what happens without them)."""


def has_module(name: str) -> bool:
    """Whether the top-level module ``name`` is installed (without importing it)."""
    return importlib.util.find_spec(name) is not None


def missing(feature: str) -> str | None:
    """None when ``feature``'s modules are installed, else the one line saying what is lost."""
    modules, loss = OPTIONAL[feature]
    absent = [m for m in modules if not has_module(m)]
    if not absent:
        return None
    packages = " ".join(m.replace("_", "-") for m in absent)
    return f"{loss}: pip install {packages} (or pip install -e '.[train]')"
