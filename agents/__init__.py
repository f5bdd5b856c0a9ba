"""SB3 training and evaluation of residual balance policies (reads ``configs/agents/``).

- :mod:`agents.config`   typed configs from rl-baselines3-zoo style YAML (``TrainConfig``)
- :mod:`agents.train`    ``python -m agents.train``: CleanRL-style script, writes a run directory
- :mod:`agents.evaluate` ``python -m agents.evaluate RUN_DIR``: policy vs zero-action backbone
- :mod:`agents.cli`      dataclass -> argparse, field docstrings as ``--help``
"""
