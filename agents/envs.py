"""The envs of training and evaluation: one checked ``gym.make``, and the vectorised, normalised
stack built from a :class:`~agents.config.TrainConfig`.

Env kwargs come from the command line, so a typo must fail fast and clearly:
:func:`check_env_kwargs` compares their names with the env constructor's parameters (with a
suggestion), and :func:`build_env` turns the env's own construction errors into one-line
:class:`~agents.runs.RunError`\\ s. agents.train builds one env in the main process this way
before it starts any worker process.
"""

from __future__ import annotations

import contextlib
import difflib
import inspect
import signal
import threading
from pathlib import Path
from typing import Any, Callable, Iterator

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from agents.config import TrainConfig
from agents.runs import RunError, load_vecnormalize

MAKE_KWARGS = ("max_episode_steps", "disable_env_checker")
"""Keyword arguments ``gym.make`` itself takes beside the env constructor's."""


def _register() -> None:
    import propgc_env  # noqa: F401  registers propgc_env/* ids (cheap: the entry point is a string)


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> None:
    """``RunError`` naming the first kwarg that ``env_id``'s constructor does not take (with the
    closest name it does take), or naming the id if it is not registered. Constructors taking
    ``**kwargs`` accept every name."""
    _register()
    try:
        spec = gym.spec(env_id)
    except gym.error.Error as e:
        raise RunError(f"env id {env_id!r}: {e}") from None
    creator = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    params = inspect.signature(creator).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    known = sorted({*params, *MAKE_KWARGS} - {"self"})
    for key in env_kwargs:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise RunError(f"env kwarg {key!r}: {env_id} takes no such argument{hint} (it takes: {', '.join(known)})")


def build_env(env_id: str, env_kwargs: dict[str, Any], render_mode: str | None = None) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)`` after :func:`check_env_kwargs`; an error of the env's
    constructor (a bad value, a missing file) becomes a one-line ``RunError`` naming the env id
    and the kwargs."""
    kwargs = dict(env_kwargs)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    return _checked_build(env_id, env_kwargs, lambda: gym.make(env_id, **kwargs))


def _checked_build(env_id: str, env_kwargs: dict[str, Any], build: Callable[[], Any]) -> Any:
    """``build()`` after :func:`check_env_kwargs`, its construction errors as one-line ``RunError``\\ s."""
    check_env_kwargs(env_id, env_kwargs)
    try:
        return build()
    except (TypeError, ValueError, LookupError, OSError, gym.error.Error) as e:
        message = " ".join(str(e).split()) or type(e).__name__
        raise RunError(f"cannot build {env_id} with env kwargs {env_kwargs}: {message}") from e


VEC_KINDS = ("auto", "batched", "subproc", "dummy")
"""How :func:`make_vec_env` vectorises: ``batched`` (:class:`agents.vec.BatchedVecEnv`, every env a
world of one batched env in this process, stepped on threads), ``subproc`` (SubprocVecEnv, one
process per env), ``dummy`` (DummyVecEnv, a loop in this process), or ``auto``: batched when
there are more than 2 envs and the env id has the batched env, else subproc."""


def resolve_vec(vec: str, env_id: str, n_envs: int) -> str:
    """The VecEnv kind ``vec`` (one of :data:`VEC_KINDS`) stands for with ``n_envs`` envs of ``env_id``."""
    if vec not in VEC_KINDS:
        raise RunError(f"vec: one of {VEC_KINDS}, got {vec!r}")
    if vec != "auto":
        return vec
    from agents.vec import has_batched_env

    return "batched" if n_envs > 2 and has_batched_env(env_id) else "subproc"


def make_env(env_id: str, rank: int, seed: int, env_kwargs: dict[str, Any],
             render_mode: str | None = None) -> Callable[[], gym.Env]:
    """A thunk building env number ``rank``: :func:`build_env` -> ``Monitor``.

    ``Monitor`` sits directly on the env so ``info["episode"]`` holds the raw return and length
    (before ``VecNormalize`` scales rewards). The env itself is seeded at its first reset through
    ``VecEnv.seed``; its action space is seeded here.
    """

    def thunk() -> gym.Env:
        env = Monitor(build_env(env_id, env_kwargs, render_mode))
        env.action_space.seed(seed + rank)
        return env

    return thunk


def _in_worker(thunk: Callable[[], gym.Env]) -> Callable[[], gym.Env]:
    """``thunk`` for a SubprocVecEnv worker: the worker ignores SIGINT and SIGTERM first, so Ctrl-C
    (sent to the whole process group) reaches only the main process, which stops the run and
    closes the workers itself; a worker of a killed main process ends when its pipe closes."""

    def worker_thunk() -> gym.Env:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        return thunk()

    return worker_thunk


@contextlib.contextmanager
def _signals_ignored() -> Iterator[None]:
    """SIGINT and SIGTERM ignored while SubprocVecEnv starts its workers (issue 17's audit: a
    Ctrl-C during a resume's start-up killed half-started workers, and the main process printed
    BrokenPipe tracebacks). A worker started by "spawn" inherits the ignored disposition, so it
    never sees a Ctrl-C meant for the main process, not even before its thunk ignores it. A Ctrl-C
    in those seconds is ignored by the main process too (a signal blocked in the main thread alone
    is taken by another thread); the next one stops the run as usual."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)


def make_vec_env(config: TrainConfig, n_envs: int, seed: int, vec: str = "dummy", training: bool = True,
                 stats_path: Path | None = None, render_mode: str | None = None,
                 vec_threads: int | None = None) -> VecEnv:
    """``n_envs`` copies of the config's env vectorised as ``vec`` says (:data:`VEC_KINDS`), wrapped
    in VecNormalize when the config normalises; ``vec_threads``: the batched env's threads (None:
    one per core, at most one per world).

    ``training=False`` freezes the statistics and returns raw rewards (``norm_reward=False``), as an
    evaluation env must. ``stats_path`` loads saved statistics (``vecnormalize.pkl``, through
    :func:`~agents.runs.load_vecnormalize`); the workers are closed again if that fails.
    """
    kind = resolve_vec(vec, config.env_id, n_envs)
    venv: VecEnv
    if kind == "batched":
        from agents.vec import BatchedVecEnv

        venv = _checked_build(config.env_id, config.env_kwargs,
                              lambda: BatchedVecEnv(config.env_id, n_envs, config.env_kwargs, num_threads=vec_threads,
                                                    render_mode=render_mode))
    else:
        fns = [make_env(config.env_id, i, seed, config.env_kwargs, render_mode) for i in range(n_envs)]
        if kind == "subproc" and n_envs > 1:
            with _signals_ignored():                 # "spawn": the workers keep the ignored signals (forkserver resets them)
                venv = SubprocVecEnv([_in_worker(f) for f in fns], start_method="spawn")
        else:
            venv = DummyVecEnv(fns)
    if config.normalize is None:
        return venv
    try:
        if stats_path is not None:
            venv = load_vecnormalize(stats_path, venv)
        else:
            n = config.normalize
            venv = VecNormalize(venv, norm_obs=n.norm_obs, norm_reward=n.norm_reward, clip_obs=n.clip_obs,
                                clip_reward=n.clip_reward, gamma=config.hyperparams.gamma)
    except BaseException:
        venv.close()
        raise
    if not training:
        venv.training = False
        venv.norm_reward = False
    return venv
