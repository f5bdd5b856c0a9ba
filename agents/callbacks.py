"""The SB3 callbacks and the signal handling of a training run (agents.train).

- :class:`GracefulStop`: SIGINT / SIGTERM set a flag instead of killing the process;
  :class:`StopOnSignal` ends ``learn`` at the next env step once it is set.
- :class:`Checkpoints`: a checkpoint (``RUN/checkpoints/step_<k>/``) every ``every`` env steps,
  taken at the start of a rollout, i.e. right after an update, when the model has learned from
  every step it counts.
- :class:`RunEvalCallback`: SB3's EvalCallback whose files are written atomically, whose best
  policy is saved with its own statistics the moment it is found (``RUN/best/step_<k>/``), and
  which continues a resumed run's evaluation history and best score.
- :class:`EpisodeLog`: logs the env's reward terms and the fall rate of training episodes.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections import deque
from pathlib import Path
from types import FrameType

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.episodes import EpisodeTracker
from agents.runs import BEST, EVALUATIONS, RunError, best_policy, policy_info, save_best, save_checkpoint


class Clock:
    """Training wall time, continued from ``offset_s`` (the time of the attempts before a resume)."""

    def __init__(self, offset_s: float = 0.0):
        self.offset_s = offset_s
        self._start = time.perf_counter()

    def elapsed(self) -> float:
        """Seconds of training so far, all attempts together."""
        return self.offset_s + time.perf_counter() - self._start

    def this_attempt(self) -> float:
        """Seconds since this attempt started."""
        return time.perf_counter() - self._start


class GracefulStop:
    """While active, the first SIGINT (Ctrl-C) or SIGTERM only records the signal's name in
    :attr:`signal`; a second SIGINT interrupts as usual (``KeyboardInterrupt``). Handlers can only
    be installed in the main thread; elsewhere this does nothing."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signal: str | None = None
        self._old: dict[int, object] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.signal = signal.Signals(signum).name
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def __enter__(self) -> GracefulStop:
        if threading.current_thread() is threading.main_thread():
            self._old = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        return self

    def __exit__(self, *exc: object) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)


class StopOnSignal(BaseCallback):
    """Ends training at the next env step once ``stop`` has caught a signal."""

    def __init__(self, stop: GracefulStop):
        super().__init__()
        self.stop = stop

    def _on_step(self) -> bool:
        return self.stop.signal is None


class Checkpoints(BaseCallback):
    """A checkpoint every ``every`` env steps (0: none) in ``run_dir/checkpoints/``; the last one
    saved (or resumed from) is at step :attr:`last_step`."""

    def __init__(self, run_dir: Path, every: int, clock: Clock, last_step: int):
        super().__init__()
        self.run_dir, self.every, self.clock, self.last_step = run_dir, every, clock, last_step

    def save(self) -> Path:
        """A checkpoint of the model as it is now."""
        path = save_checkpoint(self.run_dir, self.model, self.clock.elapsed())
        self.last_step = self.model.num_timesteps
        return path

    def _on_rollout_start(self) -> None:
        if self.every > 0 and self.model.num_timesteps - self.last_step >= self.every:
            self.save()

    def _on_step(self) -> bool:
        return True


class RunEvalCallback(EvalCallback):
    """EvalCallback for a run folder.

    SB3's EvalCallback rewrites ``evaluations.npz`` in place and saves only the best model (not
    its VecNormalize statistics). Here its file goes to a temporary folder and is moved onto
    ``RUN/evaluations.npz`` after each evaluation; a new best policy is saved with its statistics
    and score at once (:func:`~agents.runs.save_best`). With ``resume_step``, the evaluations up
    to that step are read back from ``evaluations.npz`` and the best score from ``best/``, so a
    resumed run keeps one history and never replaces a better policy by a worse one.
    """

    def __init__(self, eval_env, run_dir: Path, resume_step: int | None = None, **kwargs):
        super().__init__(eval_env, log_path=str(run_dir / ".evaluations.tmp"), best_model_save_path=None, **kwargs)
        self.run_dir = run_dir
        self.resume_step = resume_step

    def _init_callback(self) -> None:
        super()._init_callback()
        if self.resume_step is None:
            return
        self.n_calls = self.resume_step // self.training_env.num_envs  # evaluate on the same schedule as before
        saved = self.run_dir / EVALUATIONS
        if saved.is_file():
            with np.load(saved) as data:
                keep = data["timesteps"] <= self.resume_step
                self.evaluations_timesteps = data["timesteps"][keep].tolist()
                self.evaluations_results = data["results"][keep].tolist()
                self.evaluations_length = data["ep_lengths"][keep].tolist()
        if (self.run_dir / BEST).is_dir():
            try:
                self.best_mean_reward = float(policy_info(best_policy(self.run_dir))["mean_reward"])
            except (RunError, KeyError, TypeError, ValueError):
                pass  # no usable score: the next evaluation sets a new best

    def _on_step(self) -> bool:
        n_evals, best = len(self.evaluations_timesteps), self.best_mean_reward
        continue_training = super()._on_step()
        if len(self.evaluations_timesteps) > n_evals:
            os.replace(f"{self.log_path}.npz", self.run_dir / EVALUATIONS)  # np.savez wrote the whole file there
        if self.best_mean_reward > best:
            save_best(self.run_dir, self.model, self.best_mean_reward)
        return continue_training


class EpisodeLog(BaseCallback):
    """Logs, over the last ``window`` training episodes: ``rollout/fall_rate`` (the fraction that
    ended by termination: a fall) and ``reward_terms/<name>``, the mean per-episode sum of each
    term of ``info["reward_terms"]`` (raw, before VecNormalize). Recorded at the end of each
    rollout, so SB3 writes them with its own rollout statistics (stdout, CSV, TensorBoard)."""

    def __init__(self, window: int = 100):
        super().__init__()
        self.episodes: deque[tuple[dict[str, float], bool]] = deque(maxlen=window)
        self.tracker: EpisodeTracker | None = None
        self._new = False

    def _init_callback(self) -> None:
        self.tracker = EpisodeTracker(self.training_env.num_envs)

    def _on_step(self) -> bool:
        ended = self.tracker.step(self.locals["infos"], self.locals["dones"])
        self.episodes.extend(ended)
        self._new = self._new or bool(ended)
        return True

    def _on_rollout_end(self) -> None:
        if not self._new:  # the recorded values stand until new episodes end
            return
        self._new = False
        self.logger.record("rollout/fall_rate", float(np.mean([f for _, f in self.episodes])))
        names = sorted(set().union(*(t for t, _ in self.episodes)))
        for name in names:
            self.logger.record(f"reward_terms/{name}", float(np.mean([t.get(name, 0.0) for t, _ in self.episodes])))
