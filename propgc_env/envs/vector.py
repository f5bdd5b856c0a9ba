"""``HumanoidBalance`` as a Gymnasium vector env: N worlds in one process, stepped by one compiled
call per thread.

Each world *is* a :class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv` (its own copy of
the MuJoCo model, its ``MjData``, backbone, fault chain and episode draw), so world i reproduces
the single env by construction (``tests/test_vector_env.py`` checks it to 1e-9 through
autoresets; in practice the bits agree). The scenario's per-world model differences (link
masses and inertias, joint friction) are written by each world's reset into its own model, so
no world sees another's draw; a world that falls or diverges ends its own episode only.

The step: each world's random numbers are drawn in Python (the fault chain's for every tick,
the observation noise: the single env's streams), then ``step_kernel.env_step_worlds`` steps the
worlds, a contiguous share of them per thread, each share one compiled call with the GIL
released: the whole env step of each world (its backbone ticks, its ``mj_step`` calls through
:data:`propgc_env.sim.MJ_STEP`, reward, observation) with no Python between the physics steps.
The worlds write their outputs into rows of the batch's arrays
(:meth:`HumanoidBalanceEnv.use_output_rows`), so the observations, rewards, terminations and
``info`` are read off those arrays. Which thread steps which world does not change any number:
the worlds share no mutable state. A backbone without a compiled tick (``model_only``,
``optimisation``, or an overridden ``update``) steps each world through its env's own ``step`` on
the threads instead.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium import spaces as gym_spaces
from gymnasium.vector.utils import batch_space

from .. import checks, sim
from ..controller import NOT_FINITE
from . import step_kernel as sk
from .humanoid_balance import HumanoidBalanceEnv
from .reward import REWARD_TERMS

_ROW_INFO = ("tau_gc", "tau_imp", "tau_motor", "in_contact", "implausible", "contact", "load_mass", "push_force")
"""The single env's array ``info`` entries, in its order, each an output row of the same name."""

AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
"""The autoreset modes the batched env offers (Gymnasium's semantics, https://farama.org/Vector-Autoreset-Mode)."""

Final = tuple[Any, dict[str, Any]] | None
"""A world's ``(final observation, final info)`` when its episode ended in this step and it was
reset at once (SAME_STEP), else None."""


class ClosedEnvError(ClosedEnvironmentError, ValueError):
    """A closed batched env was stepped or reset (Gymnasium's error, and a ``ValueError`` like the
    env's other bad-input errors)."""


class HumanoidBalanceVectorEnv(VectorEnv):
    r"""``num_envs`` worlds of ``propgc_env/HumanoidBalance`` in one process, stepped on threads.

    ```python
    import gymnasium as gym, propgc_env
    envs = gym.make_vec("propgc_env/HumanoidBalance-v4", num_envs=32, vectorization_mode="vector_entry_point")
    ```

    Args:
        num_envs: the number of worlds, >= 1.
        num_threads: threads stepping them (the calling one included), >= 1; default one per
            core this process may use, at most one per world. 1 steps them in a loop on the
            calling thread. (Threads pay off only with idle cores: on a machine whose cores are
            busy with other work they can be slower than 1.)
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after a world's
            episode ends resets it, with reward 0 and its reset info) or ``SAME_STEP`` (an ended world
            is reset in the same step: its reset observation is returned, the ended episode's in
            ``info["final_obs"]`` and ``info["final_info"]``); the enum or its value string.
        render_world: the world ``render()`` draws.
        **kwargs: the single env's keywords (its manual), the same for every world.

    Observations, rewards, terminations and truncations are arrays over the worlds (observations in
    :attr:`observation_space`, ``batch_space`` of the single env's, a ``Dict`` of arrays with
    ``privileged_obs``). ``info`` is Gymnasium's vector dict of arrays: each key of the single env's
    info holds one entry per world, with a mask ``info["_key"]`` of the worlds that reported it;
    ``info["reward_terms"]`` is such a dict itself.

    ``reset(seed=s)``: world i is reset with ``s + i`` (a list: one seed or None per world), so world
    i reproduces ``gym.make(id).reset(seed=s + i)`` and the steps that follow; ``options`` go to every
    world, and ``options["reset_mask"]`` (bool, ``(num_envs,)``) resets only those worlds.
    ``render()`` returns ``render_world``'s frame (``render_mode="rgb_array"``; ``"human"`` is not
    offered: its window would be drawn from the stepping threads). ``call``, ``get_attr`` and
    ``set_attr`` reach every world's env; :attr:`envs` holds them.

    Bad input raises ``ValueError`` naming the argument: ``num_envs`` or ``num_threads`` < 1, an
    unknown ``autoreset_mode``, an action batch of the wrong shape, a non-finite action (naming the
    world; no world is stepped), stepping or resetting after ``close`` (:class:`ClosedEnvError`).
    ``step`` before every world's first ``reset`` raises ``gymnasium.error.ResetNeeded`` (naming
    the worlds; none is stepped).
    """

    def __init__(self, num_envs: int = 1, num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, render_world: int = 0,
                 **kwargs: Any):
        self.num_envs = checks.integer("num_envs", num_envs, 1)
        threads = min(self.num_envs, _cores()) if num_threads is None else num_threads
        self.num_threads = checks.integer("num_threads", threads, 1)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        render_mode = kwargs.pop("render_mode", None)
        if render_mode == "human":
            raise ValueError("render_mode: the batched env renders 'rgb_array' only (a 'human' window would be "
                             "drawn from the threads stepping the worlds); use the single env to watch one")
        if isinstance(render_world, bool) or not isinstance(render_world, (int, np.integer)) \
                or not 0 <= render_world < self.num_envs:
            raise ValueError(f"render_world must be a world index in [0, {self.num_envs}), got {render_world!r}")
        self.render_world = int(render_world)
        # every world gets render_mode (its renderer opens a context only when it draws, so the
        # others cost nothing), so that the worlds are the single env with the same keywords
        self.envs = [HumanoidBalanceEnv(**kwargs, render_mode=render_mode) for _ in range(self.num_envs)]
        first = self.envs[0]
        self.render_mode = render_mode
        self.metadata = {**first.metadata, "render_modes": ["rgb_array"], "autoreset_mode": self.autoreset_mode}
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        # every world writes its step's outputs into its row of these (HumanoidBalanceEnv.use_output_rows)
        self._batch = {k: np.zeros((self.num_envs,) + v.shape, v.dtype) for k, v in first.output_rows.items()}
        for i, env in enumerate(self.envs):
            env.use_output_rows({k: v[i] for k, v in self._batch.items()})
        self._obs = ({"policy": self._batch["obs"], "privileged": self._batch["privileged"]}
                     if isinstance(self.single_observation_space, gym_spaces.Dict) else self._batch["obs"])
        self._rewards = np.zeros(self.num_envs)
        self._terminations = np.zeros(self.num_envs, dtype=bool)
        self._truncations = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        self._finals: list[Final] = [None] * self.num_envs
        self._started = np.zeros(self.num_envs, dtype=bool)     # worlds reset at least once
        self._pool = (ThreadPoolExecutor(self.num_threads - 1, thread_name_prefix="propgc-world")
                      if self.num_threads > 1 else None)
        # the compiled step: every world's StepArrays in one typed list (made at the first step)
        self._compiled = first.compiled_ticks
        self._worlds: sk.Worlds | None = None    # made at the first compiled step
        self._status = np.zeros(self.num_envs, dtype=np.int64)
        self._reset_now = np.zeros(self.num_envs, dtype=bool)   # worlds reset in the last step

    # ------------------------------------------------------------------ Gymnasium API

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every world (or those of ``options["reset_mask"]``); see the class docstring."""
        obs, world_infos = self.reset_per_world(seed=seed, options=options)
        return obs, vector_info(world_infos)

    def reset_per_world(self, *, seed: int | Sequence[int | None] | None = None,
                        options: dict[str, Any] | None = None) -> tuple[Any, list[dict[str, Any] | None]]:
        """:meth:`reset` with each world's info as the single env gives it (None for a world the
        reset mask left out)."""
        self._check_open("reset")
        seeds = _world_seeds(seed, self.num_envs)
        options = dict(options or {})
        mask = _reset_mask(options.pop("reset_mask", None), self.num_envs)
        worlds = np.flatnonzero(mask).tolist()
        world_options = options or None

        def reset_world(i: int) -> None:
            obs, self._infos[i] = self.envs[i].reset(seed=seeds[i], options=world_options)
            _write_row(self._obs, i, obs)

        self.map_worlds(reset_world, worlds)
        self._terminations[mask] = self._truncations[mask] = self._autoreset[mask] = False
        self._started |= mask
        return _copy(self._obs), [info if reset else None for info, reset in zip(self._infos, mask)]

    def step(self, actions):
        """One env step of every world (``actions``: ``(num_envs, n_a)``), autoresetting per
        :attr:`autoreset_mode`; returns batched ``(obs, rewards, terminations, truncations, info)``.
        With the compiled step and no ``diagnostics`` the info is built key by key from the
        worlds' output rows (:meth:`_batch_info`), else world by world (:func:`vector_info`)."""
        fast = self._compiled and not self.envs[0].config.diagnostics
        self._step(actions, world_infos=not fast)
        if fast and np.isfinite(self._batch["tau_imp"]).all():
            info = self._batch_info()
        else:                                   # (a non-finite tau_imp: the world's own info raises)
            for i in np.flatnonzero(~self._reset_now):
                if fast:
                    self._infos[i] = self.envs[i].step_info()
            info = vector_info([info if final is None else {"final_obs": final[0], "final_info": final[1], **info}
                                for info, final in zip(self._infos, self._finals)])
        return _copy(self._obs), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(), info

    def step_per_world(self, actions) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]],
                                               list[Final]]:
        """:meth:`step` with each world's info as the single env gives it (a list of dicts, not
        the vector dict of arrays) and each world's :data:`Final` (SAME_STEP): what SB3's
        ``VecEnv`` API needs (``agents.vec``). The info lists are the env's own, not copies."""
        self._step(actions, world_infos=True)
        return (_copy(self._obs), self._rewards.copy(), self._terminations.copy(), self._truncations.copy(),
                list(self._infos), list(self._finals))

    def _step(self, actions, world_infos: bool) -> None:
        """Step every world, autoresetting per :attr:`autoreset_mode`, the results in the batch
        buffers; each world's info dict into ``_infos`` for the worlds reset in this step (their
        reset info) and, with ``world_infos``, for every world; ``_finals`` (SAME_STEP);
        ``_reset_now``: the worlds reset in this step."""
        self._check_open("step")
        if not self._started.all():
            raise ResetNeeded(f"call reset() before step(): worlds {np.flatnonzero(~self._started).tolist()} have "
                              f"no episode yet (no world was stepped)")
        a = self._check_actions(actions)
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        self._finals = [None] * self.num_envs
        self._reset_now = self._autoreset.copy()
        stepped = np.flatnonzero(~self._autoreset)
        for i in np.flatnonzero(self._autoreset):    # NEXT_STEP: the episode ended in the last step
            obs, self._infos[i] = self.envs[i].reset()
            self._rewards[i], self._terminations[i], self._truncations[i] = 0.0, False, False
            _write_row(self._obs, i, obs)
        if self._compiled:
            self._step_compiled(a, stepped, world_infos)
        else:
            self.map_worlds(lambda i: self._set_result(i, self.envs[i].step(a[i])), stepped)
        if same_step:
            for i in stepped:
                if self._terminations[i] or self._truncations[i]:
                    info = self._infos[i] if world_infos or not self._compiled else self.envs[i].step_info()
                    self._finals[i] = (_row(self._obs, i), info)
                    obs, self._infos[i] = self.envs[i].reset()
                    _write_row(self._obs, i, obs)
                    self._reset_now[i] = True
        else:
            np.logical_or(self._terminations, self._truncations, out=self._autoreset)

    def _step_compiled(self, a: np.ndarray, ids: np.ndarray, world_infos: bool) -> None:
        """One compiled env step of the worlds ``ids``: each world's arrays checked current
        (Python, per world: identity checks), then ``step_kernel.env_step_worlds`` over
        contiguous shares of ``ids``, one call per thread with the GIL released; the rewards and
        ends read from the batch rows (the observations are there already), and with
        ``world_infos`` each world's info dict."""
        if not len(ids):
            return
        if self._worlds is None:
            self._worlds = sk.Worlds([env.step_world() for env in self.envs])
        for i in ids:
            self._worlds.bind(i, self.envs[i].step_world())
        shares = [share for share in np.array_split(ids.astype(np.int64), min(self.num_threads, len(ids))) if len(share)]
        worlds, status = self._worlds.list, self._status

        def run(share: np.ndarray) -> None:
            sk.env_step_worlds(sim.MJ_STEP, worlds, a, share, status)

        helpers = [self._pool.submit(run, share) for share in shares[1:]] if self._pool is not None else []
        try:
            for share in shares[:1] if helpers else shares:
                run(share)
        finally:
            for h in helpers:
                h.result()
        out = self._batch["out"]
        failed = ids[status[ids] != sk.OK]
        if len(failed):
            raise ValueError(f"world {failed[0]}: {NOT_FINITE}")
        if world_infos:
            for i in ids:
                self._infos[i] = self.envs[i].step_info()
        self._rewards[ids] = out[ids, sk.REWARD]
        self._terminations[ids] = out[ids, sk.TERMINATED] > 0.0
        self._truncations[ids] = out[ids, sk.TRUNCATED] > 0.0

    def _batch_info(self) -> dict[str, Any]:
        """:func:`vector_info` of this step's world infos, built key by key from the worlds'
        output rows (which hold each world's last step, or its reset when it was reset in this
        step): every key of the single env's info for every world; ``reward_terms`` for the
        worlds stepped and not reset; ``final_obs`` and ``final_info`` for the worlds that
        ended (SAME_STEP). The same arrays, dtypes and masks (tested)."""
        b, n = self._batch, self.num_envs
        every = np.ones(n, dtype=bool)
        info: dict[str, Any] = {}

        def put(key: str, value: Any, mask: np.ndarray = every) -> None:
            info[key], info[f"_{key}"] = value, mask.copy()

        for key in _ROW_INFO:
            put(key, b[key].copy())
        faults = np.full(n, None, dtype=object)
        for i, env in enumerate(self.envs):
            faults[i] = env.fault_names
        put("faults", faults)
        put("time", b["clock"][:, sk.STEP_I] * self.envs[0].model.opt.timestep)
        for key, column in (("base_height", sk.HEIGHT), ("tilt", sk.TILT), ("posture_error", sk.POSTURE_ERROR)):
            put(key, b["out"][:, column].copy())
        stepped = ~self._reset_now
        if stepped.any():
            terms = np.where(stepped[:, None], b["reward_terms"], 0.0)
            put("reward_terms", {k: v for j, t in enumerate(REWARD_TERMS)
                                 for k, v in ((t, terms[:, j].copy()), (f"_{t}", stepped.copy()))}, stepped)
        ended = np.array([f is not None for f in self._finals])
        if ended.any():                         # as vector_info: the observations as objects, the infos merged
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = self._finals[i][0]
            put("final_obs", final_obs, ended)
            put("final_info", vector_info([None if f is None else f[1] for f in self._finals]), ended)
        return info

    def _set_result(self, i: int, result) -> None:
        obs, self._rewards[i], self._terminations[i], self._truncations[i], self._infos[i] = result
        _write_row(self._obs, i, obs)

    def render(self):
        """The frame of world :attr:`render_world` (``render_mode="rgb_array"``), None without a render mode."""
        return self.envs[self.render_world].render()

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each world env's ``name(*args, **kwargs)`` (or ``name`` itself when it is not callable), by world."""
        out = []
        for env in self.envs:
            value = getattr(env, name)
            out.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each world env's attribute ``name``, by world (methods are returned, not called)."""
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every world env: ``values`` a list or tuple (one per world) or one value for all."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values: one per world ({self.num_envs}) or a single value, got {len(values)}")
        for env, value in zip(self.envs, values):
            setattr(env, name, value)

    def close_extras(self, **kwargs: Any) -> None:
        """Stop the thread pool and close every world (their renderers)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ parts

    def _check_open(self, what: str) -> None:
        if self.closed:
            raise ClosedEnvError(f"{what}: the batched env is closed")

    def _check_actions(self, actions) -> np.ndarray:
        """``actions`` as a float64 ``(num_envs, n_a)`` array; ValueError naming the argument (and
        the first world with a non-finite action) before any world is stepped."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape} (num_envs, n_a), got {a.shape}")
        finite = np.isfinite(a).all(axis=1)
        if not finite.all():
            bad = np.flatnonzero(~finite)
            raise ValueError(f"actions must be finite: world {bad[0]} has {a[bad[0]].tolist()}"
                             + (f" (and {len(bad) - 1} more worlds)" if len(bad) > 1 else "") + "; no world was stepped")
        return a

    def map_worlds(self, work: Callable[[int], None], worlds: Iterable[int]) -> None:
        """``work(i)`` for each world index of ``worlds``, on the env's threads (the calling one and
        the pool's), each thread taking the next world as it is free (a shared iterator: its
        ``next`` is atomic under the GIL). ``reset`` and ``step`` run on it; so does the raw
        physics of ``benchmarks/bench_vector.py``."""
        worlds = list(worlds)
        if self._pool is None or len(worlds) < 2:
            for i in worlds:
                work(i)
            return
        queue = iter(worlds)

        def drain() -> None:
            for i in queue:
                work(i)

        helpers = [self._pool.submit(drain) for _ in range(min(self.num_threads, len(worlds)) - 1)]
        try:
            drain()
        finally:
            for h in helpers:                        # wait for all; an error of a world is raised here
                h.result()


def vector_info(infos: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
    """Gymnasium's vector info of the worlds' ``infos`` (None: a world without one), the dict that
    ``VectorEnv._add_info`` builds world by world, built key by key (one array per key, not one
    assignment per world and key): each key, in order of first appearance, holds an array over
    the worlds (the first reporting world's type: a number's dtype, an array's shape and dtype,
    else objects; ``final_obs``: objects) and ``_key`` the mask of the worlds that reported it; a
    dict value is such a vector info itself."""
    n = len(infos)
    keys = dict.fromkeys(k for info in infos if info is not None for k in info)
    full = all(info is not None for info in infos)
    out: dict[str, Any] = {}
    for key in keys:
        every = full and all(key in info for info in infos)     # the common case
        worlds = range(n) if every else [i for i, info in enumerate(infos) if info is not None and key in info]
        index = slice(None) if every else worlds                 # a slice: numpy's fast assignment
        values = [infos[i][key] for i in worlds]
        first = values[0]
        if isinstance(first, dict) and key != "final_obs":
            array = vector_info([info.get(key) if info is not None else None for info in infos])
        elif key != "final_obs" and (type(first) in (int, float, bool) or isinstance(first, (np.number, np.ndarray))):
            shape, dtype = (first.shape, first.dtype) if isinstance(first, np.ndarray) else ((), type(first))
            array = np.zeros((n, *shape), dtype=dtype)
            array[index] = values
        else:
            array = np.full(n, None, dtype=object)
            for i, v in zip(worlds, values):
                array[i] = v
        mask = np.zeros(n, dtype=bool)
        mask[index] = True
        out[key], out[f"_{key}"] = array, mask
    return out


def _cores() -> int:
    """The CPU cores this process may run on (its affinity where the OS tells it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    try:
        mode = AutoresetMode(mode)
    except ValueError:
        mode = None
    if mode not in AUTORESET_MODES:
        raise ValueError(f"autoreset_mode must be one of {[m.value for m in AUTORESET_MODES]} "
                         f"(gymnasium.vector.AutoresetMode), got {mode!r}")
    return mode


def _world_seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """Per-world reset seeds: None for all, ``seed + i`` for an int, or a list of ``n`` ints / Nones."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    if isinstance(seed, (str, bytes)) or not isinstance(seed, Sequence) or len(seed) != n:
        raise ValueError(f"seed must be None, an int or a list of {n} ints or Nones (one per world), got {seed!r}")
    return list(seed)


def _reset_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked: a bool ``(n,)`` array with a True; all worlds when None."""
    if mask is None:
        return np.ones(n, dtype=bool)
    if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,) and mask.any()):
        raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},) with at least one "
                         f"True, got {mask!r}")
    return mask


def _write_row(out, i: int, obs) -> None:
    """World ``i``'s observation into row ``i`` of the batch ``out`` (an array, or a dict of them)."""
    if isinstance(out, dict):
        for key, value in obs.items():
            out[key][i] = value
    else:
        out[i] = obs


def _row(obs, i: int):
    """Row ``i`` of a batched observation, a copy (an array, or a dict of them)."""
    return {k: v[i].copy() for k, v in obs.items()} if isinstance(obs, dict) else obs[i].copy()


def _copy(obs):
    return {k: v.copy() for k, v in obs.items()} if isinstance(obs, dict) else obs.copy()


__all__ = ["AUTORESET_MODES", "ClosedEnvError", "HumanoidBalanceVectorEnv"]
