"""The study on a Ray cluster (``agents.study --address``): a two-node cluster on this machine
(``ray start --head``, then a second ``ray start --address``, each with one CPU, its own
temporary folder and its own ports), the smoke study run against it, and the worker node killed
(SIGKILL to every process of that node) while its trial trains, after its first checkpoint. The
study must still finish by itself (exit 0, no ``--resume``): Tune runs the lost trial again
(``FailureConfig(max_failures=1)``) on the node left, from the trial's checkpoint, and the report
holds both trials' scores. Both nodes are stopped at the end, whatever happened."""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ray.tune")

from test_study import ENV, check_report, study_cmd  # noqa: E402

RAY = [sys.executable, "-c", "import sys; from ray.scripts.scripts import main; sys.exit(main())"]
"""The ``ray`` CLI of this interpreter."""


def free_ports(n: int) -> list[int]:
    """``n`` distinct TCP ports free now (bound to port 0, then released)."""
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def processes() -> dict[int, tuple[int, bytes]]:
    """Every live process (zombies left out): pid -> (parent pid, environment)."""
    table = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
                environ = (d / "environ").read_bytes()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2:].split()       # after the command name
            if fields[0] != "Z":
                table[int(d.name)] = (int(fields[1]), environ)
    return table


def tree(root: int) -> list[int]:
    """``root`` and its live descendants (Ray's workers run in sessions of their own, under the raylet)."""
    table, pids = processes(), [root]
    for pid in pids:
        pids += [p for p, (ppid, _) in table.items() if ppid == pid]
    return [p for p in pids if p in table]


def marked(marker: str) -> list[int]:
    """The live processes whose environment holds ``marker``: every process this test's cluster
    and study started, wherever Ray reparented it."""
    return [pid for pid, (_, environ) in processes().items() if marker.encode() in environ]


def kill_all(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def open_runs(pids: list[int], runs: Path) -> set[str]:
    """Names of the run folders under ``runs`` that any of ``pids`` has a file open in."""
    names = set()
    for pid in pids:
        try:
            fds = list(Path(f"/proc/{pid}/fd").iterdir())
        except OSError:
            continue
        for fd in fds:
            try:
                target = Path(os.readlink(fd))
            except OSError:
                continue
            if target.is_relative_to(runs) and target != runs:
                names.add(target.relative_to(runs).parts[0])
    return names


def status(run: Path) -> str | None:
    """The run's ``run.json`` status (None while it has none)."""
    try:
        return json.loads((run / "run.json").read_text()).get("status")
    except (OSError, ValueError):
        return None


class Node:
    """One ``ray start --block`` in a session of its own: stopping it kills the whole node."""

    def __init__(self, log: Path, env: dict[str, str], *args: str):
        self.log = log
        with open(log, "w") as f:
            self.proc = subprocess.Popen([*RAY, "start", "--block", "--disable-usage-stats", *args], env=env,
                                         stdout=f, stderr=subprocess.STDOUT, start_new_session=True)

    def wait_started(self, timeout: float = 120) -> str:
        deadline = time.monotonic() + timeout
        while "Ray runtime started" not in (text := self.log.read_text()):
            assert self.proc.poll() is None, f"ray start exited {self.proc.returncode}:\n{text[-3000:]}"
            assert time.monotonic() < deadline, f"ray start: not started in {timeout} s:\n{text[-3000:]}"
            time.sleep(0.2)
        return text

    def kill(self) -> None:
        """SIGKILL every process of the node at once (``ray start``, its raylet, agents and workers)."""
        pids = tree(self.proc.pid)                # before the kill: the raylet's orphans are reparented
        kill_all(pids)
        self.proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while alive := [p for p in pids if p in processes()]:
            assert time.monotonic() < deadline, f"processes {alive} of the node outlived SIGKILL"
            time.sleep(0.1)


def node_ports(head: bool) -> list[str]:
    """Every port a node binds that would otherwise default to a fixed one (two nodes on one machine)."""
    names = ["--node-manager-port", "--object-manager-port", "--dashboard-agent-listen-port",
             "--dashboard-agent-grpc-port", "--runtime-env-agent-port", "--metrics-export-port"]
    if head:
        names += ["--port", "--ray-client-server-port", "--dashboard-port"]
    return [f"{name}={port}" for name, port in zip(names, free_ports(len(names)))]


@pytest.mark.slow
def test_the_study_on_a_two_node_cluster_finishes_when_a_node_dies(tmp_path):
    out, runs = tmp_path / "cluster", tmp_path / "cluster" / "runs"
    temp = Path("/tmp") / f"rt-{secrets.token_hex(3)}"       # short: Ray's socket paths have a length limit
    token = tmp_path / "auth_token"                           # a token of this cluster's own
    token.write_text(secrets.token_hex(32))
    env = {**ENV, "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
    nodes: list[Node] = []
    study = None
    t0 = time.perf_counter()
    try:
        head = Node(tmp_path / "head.log", env, "--head", "--num-cpus=1", "--include-dashboard=false",
                    f"--temp-dir={temp}/head", *node_ports(head=True))
        nodes.append(head)
        address = re.search(r"ray start --address='([^']+)'", head.wait_started()).group(1)
        worker = Node(tmp_path / "worker.log", env, f"--address={address}", "--num-cpus=1",
                      f"--temp-dir={temp}/worker", *node_ports(head=False))
        nodes.append(worker)
        worker.wait_started()
        print(f"cluster up at {address}: {time.perf_counter() - t0:.0f} s")

        study_log = tmp_path / "study.log"
        with open(study_log, "w") as f:
            study = subprocess.Popen(study_cmd(out, "--address", address), cwd=ENV["PYTHONPATH"], env=env,
                                     stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        # The worker node's trial: the run folder its processes have files open in, once it has a checkpoint.
        deadline, lost = time.monotonic() + 300, None
        while lost is None:
            assert study.poll() is None, f"the study ended before the kill:\n{study_log.read_text()[-3000:]}"
            assert time.monotonic() < deadline, "the worker node's trial saved no checkpoint within 300 s"
            for name in open_runs(tree(worker.proc.pid), runs):
                if list((runs / name / "checkpoints").glob("step_*")) and status(runs / name) == "running":
                    lost = name
            time.sleep(0.1)
        worker.kill()
        print(f"killed the worker node while {lost} trained: {time.perf_counter() - t0:.0f} s")
        assert study.wait(timeout=400) == 0, study_log.read_text()[-5000:]
        print(f"study done: {time.perf_counter() - t0:.0f} s")
    finally:
        if study is not None and study.poll() is None:
            os.killpg(study.pid, signal.SIGKILL)
            study.wait()
        for node in reversed(nodes):              # both nodes, then anything of this cluster still about
            kill_all(tree(node.proc.pid))
            node.proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while (left := marked(str(token))) and time.monotonic() < deadline:
            kill_all(left)
            time.sleep(0.2)
        shutil.rmtree(temp, ignore_errors=True)
    assert not left, f"processes {left} outlived their node"
    results = check_report(out)
    record = json.loads((runs / lost / "run.json").read_text())
    assert record["status"] == "finished" and record.get("resumes"), \
        "the lost trial did not continue from its checkpoint"
    assert {r["name"] for r in results} == {"none_s0", "proportional_blend_s0"}
    print(f"two-node test: {time.perf_counter() - t0:.0f} s")
