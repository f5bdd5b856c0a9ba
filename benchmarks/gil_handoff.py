"""Why the batched env's threads do not pay off here: the GIL handoff around ``mj_step``.

    python benchmarks/gil_handoff.py [--iterations 1500] [--python-us 0 10 30]

Two ``MjData`` of the default env's model (``HumanoidBalance-v4``, hrp4_class, one 5 ms
``implicitfast`` step each), stepped ``--iterations`` times, serially and on two threads, with
``--python-us`` microseconds of pure-Python work (a busy wait, GIL held) after each
``mj_step``, which releases the GIL. That is the shape of one world's env step: four
``mj_step`` calls with the backbone's tick and the step's Python in between. Prints the time
per iteration per world and the two-thread speed-up for each amount of Python work.

Measured on the 2-core development machine, two runs (load average 0.6-0.8; ``mj_step`` 26-37
µs): 1.43-1.78 x with no Python between the steps, 1.35-1.50 x with 10 µs, 1.04-1.05 x with
30 µs. With 30 µs of Python and about 30 µs of physics per iteration two threads could overlap
one's physics with the other's Python (ideally 2 x); they do not, so each handoff of the GIL
costs about as much as the work it frees. Threads can only help where a thread stays outside the
GIL for much longer than that: many worlds' physics in one GIL-free call, not one ``mj_step`` at
a time.
"""

from __future__ import annotations

import argparse
import threading
import time

import gymnasium as gym
import mujoco

import propgc_env  # noqa: F401  (registers the env ids)
from propgc_env.envs import HUMANOID_BALANCE_ID


def _busy(us: float) -> None:
    """Hold the GIL for ``us`` microseconds of Python."""
    end = time.perf_counter() + us * 1e-6
    while time.perf_counter() < end:
        pass


def _run(model: mujoco.MjModel, data: mujoco.MjData, iterations: int, python_us: float) -> None:
    for _ in range(iterations):
        mujoco.mj_step(model, data)
        if python_us:
            _busy(python_us)


def measure(iterations: int, python_us: float, model: mujoco.MjModel, datas: list[mujoco.MjData]) -> tuple[float, float]:
    """(serial, two threads) wall time per iteration per world, µs."""
    t = time.perf_counter()
    for d in datas:
        _run(model, d, iterations, python_us)
    serial = time.perf_counter() - t
    threads = [threading.Thread(target=_run, args=(model, d, iterations, python_us)) for d in datas]
    t = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    both = time.perf_counter() - t
    n = len(datas) * iterations
    return serial / n * 1e6, both / n * 1e6


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--iterations", type=int, default=1500, help="mj_step calls per world (default: 1500)")
    p.add_argument("--python-us", type=float, nargs="+", default=[0.0, 10.0, 30.0],
                   help="µs of Python after each mj_step (default: 0 10 30)")
    args = p.parse_args(argv)
    if args.iterations < 1 or any(us < 0 for us in args.python_us):
        p.error("--iterations must be >= 1 and --python-us >= 0")
    env = gym.make(HUMANOID_BALANCE_ID).unwrapped
    env.reset(seed=0)
    model = env.model
    datas = [mujoco.MjData(model) for _ in range(2)]
    for d in datas:
        d.qpos[:] = env.data.qpos
        mujoco.mj_forward(model, d)
    print(f"{HUMANOID_BALANCE_ID}: two MjData, {args.iterations} mj_step each, serial and on two threads")
    for us in args.python_us:
        serial, both = measure(args.iterations, us, model, datas)
        print(f"  Python after each step {us:5.1f} µs: serial {serial:6.1f} µs/iteration, two threads "
              f"{both:6.1f} µs/iteration per world, speed-up {serial / both:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
