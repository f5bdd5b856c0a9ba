"""SB3 training and evaluation of residual balance policies (reads ``configs/agents/``).

- :mod:`agents.config`      typed configs from rl-baselines3-zoo style YAML (``TrainConfig``)
- :mod:`agents.train`       ``python -m agents.train``: CleanRL-style script, writes a run folder;
  checkpoints, ``--resume``, Ctrl-C safe
- :mod:`agents.evaluate`    ``python -m agents.evaluate RUN_DIR``: policy vs zero-action backbone,
  results to ``--out`` (never into the run folder)
- :mod:`agents.study`       ``python -m agents.study STUDY.yml``: the backbone x policy study on Ray Tune;
  :mod:`agents.study_report` its report
- :mod:`agents.ship`        ``python -m agents.ship STUDY_DIR TRIAL --out models/NAME``: a study trial as a
  shipped policy folder with its card
- :mod:`agents.runs`        the run folder: layout, every save and load of its files (pickles: trusted sources only)
- :mod:`agents.envs`        checked env construction, the vectorised / normalised env stack
- :mod:`agents.fingerprint` behavioural env fingerprint (hash of a seeded zero-action rollout)
- :mod:`agents.callbacks`   SB3 callbacks of a run: checkpoints, signals, evaluation, episode logs
- :mod:`agents.episodes`    falls and per-episode reward terms, for evaluation and training logs
- :mod:`agents.logs`        progress.csv and TensorBoard logs that continue across a resume
- :mod:`agents.extras`      optional packages (progress bar, TensorBoard, mp4) and what is lost without them
- :mod:`agents.cli`         dataclass -> argparse, field docstrings as ``--help``
- :mod:`agents.jsonio`      strict JSON output

Imports go one way: ``train`` -> ``evaluate`` -> (``fingerprint``, ``envs``, ``runs``, ...); no
module imports ``train``.
"""
