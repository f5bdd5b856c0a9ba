"""Robots: the built-in HRP-4-class humanoid and any MJCF humanoid described by a YAML file.

``load(name_or_path)`` is the one entry point: a built-in name (``"hrp4_class"``), the name of
a robot file under ``configs/robots/`` (``"jvrc1"``, ``"gym_humanoid"``, ``"booster_t1"``), or a
path to a YAML robot file (format and checks: :mod:`propgc_env.robots.loader`).
"""

from __future__ import annotations

from pathlib import Path

from .base import ContactConfig, Gains, Robot, RobotConfig
from .loader import RobotFileError, load_yaml

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "robots"
"""Where the named robot files live (the checkout's ``configs/robots``)."""


def _builtin() -> dict:
    from . import hrp4
    return {hrp4.NAME: hrp4.build}


def available() -> list[str]:
    """Names ``load`` accepts without a path."""
    return sorted(set(_builtin()) | {p.stem for p in CONFIG_DIR.glob("*.yaml")})


def load(name_or_path: str | Path) -> Robot:
    """A compiled :class:`Robot` from a built-in name, a robot-file name or a YAML path."""
    key = str(name_or_path)
    builders = _builtin()
    if key in builders:
        return builders[key]()
    path = Path(key)
    if path.suffix in (".yaml", ".yml"):
        return load_yaml(path)
    if (CONFIG_DIR / f"{key}.yaml").is_file():
        return load_yaml(CONFIG_DIR / f"{key}.yaml")
    raise ValueError(f"unknown robot {key!r}; available: {available()} or a path to a .yaml robot file")


__all__ = ["ContactConfig", "Gains", "Robot", "RobotConfig", "RobotFileError", "available", "load", "load_yaml"]
