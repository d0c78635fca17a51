"""``training.sweep --address`` on a two-node Ray cluster started on this machine as on two hosts.

The fixture starts a head node and a second node with ``ray start --block`` (so that each node's
processes end with its ``ray start`` process, and no other Ray instance of the machine is
touched), each with one CPU, its own temp dir and its own ports; the sweep then runs as a
subprocess with two one-CPU trials, which Ray can only place one per node.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from test_training_env import TOY_ID, tiny_config

REPO = Path(__file__).resolve().parents[2]
RAY = Path(sys.executable).with_name("ray")
#: The toy env as the trials import it: from the working directory the sweep ships to the nodes.
TOY_SHIPPED_ID = f"tests.training.test_training_env:{TOY_ID}"
#: The second node's own resource, as a user would label a host.
SECOND_NODE_RESOURCE = "second_node"
START_TIMEOUT_S = 90.0
STOP_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class Cluster:
    """A running cluster: its GCS address, the Ray settings a driver needs to reach it (its auth
    token), and the temp dirs of its two nodes."""

    address: str
    ray_env: dict[str, str]
    temp_dirs: tuple[Path, Path]


def free_ports(n: int) -> list[int]:
    """``n`` distinct TCP ports that are free now (held open together while they are picked)."""
    sockets = [socket.socket() for _ in range(n)]
    try:
        for s in sockets:
            s.bind(("", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def wait_for_address(temp_dir: Path, node: subprocess.Popen[bytes], log: Path) -> str:
    """The cluster address that ``ray start`` writes into the node's temp dir once the node is up."""
    address_file = temp_dir / "ray_current_cluster"
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if address_file.is_file() and (address := address_file.read_text().strip()):
            return address
        if node.poll() is not None:
            raise RuntimeError(f"ray start exited with {node.returncode}:\n{log.read_text()[-4000:]}")
        time.sleep(0.2)
    raise TimeoutError(f"no Ray node up in {temp_dir} after {START_TIMEOUT_S} s:\n{log.read_text()[-4000:]}")


def session_members(session: int) -> list[int]:
    """The ids of the live processes of a session (Linux ``/proc``; field 6 of ``stat``)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rpartition(")")[2].split()
        except (FileNotFoundError, ProcessLookupError):
            continue  # it has just exited
        if int(fields[3]) == session and fields[0] != "Z":
            members.append(int(entry.name))
    return members


def stop_node(node: subprocess.Popen[bytes]) -> None:
    """SIGTERM to ``ray start --block`` stops that node's processes; SIGKILL for what outlives it.

    ``ray start`` was started in a session of its own, and every process of the node (GCS,
    raylet, agents, and the workers, which take process groups of their own) stays in that
    session, which holds nothing else; it must be empty afterwards.
    """
    session = node.pid
    node.send_signal(signal.SIGTERM)
    try:
        node.wait(timeout=STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        node.kill()
        node.wait(timeout=STOP_TIMEOUT_S)
    deadline = time.monotonic() + STOP_TIMEOUT_S
    while members := session_members(session):
        if time.monotonic() > deadline:
            for pid in members:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            raise RuntimeError(f"processes {members} of the Ray node {session} outlived it; killed")
        time.sleep(0.2)


@pytest.fixture
def two_node_cluster() -> Iterator[Cluster]:
    """A head node and a second node (1 CPU each, the second with its own resource); stopped after."""
    # Ray's unix socket paths live under the temp dir and must stay under 108 bytes: a short root.
    root = Path(tempfile.mkdtemp(prefix="wbcray", dir="/tmp"))
    ray_env = {
        "RAY_AUTH_MODE": "token",  # as a multi-host cluster should run, with a token of this cluster only
        "RAY_AUTH_TOKEN": secrets.token_hex(32),
        "RAY_USAGE_STATS_ENABLED": "0",
        "RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S": "0",  # stop at once, nothing to drain
    }
    # a node has only its install: not the checkout on PYTHONPATH
    env = {**{k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, **ray_env}
    gcs_port, client_port, api_port, head_agent_port, second_agent_port = free_ports(5)
    # Two raylets on one host: their own temp dirs and dashboard-agent ports (and the head's
    # fixed-by-default ports free ones); the other ports (node and object manager, agents' gRPC,
    # metrics) and the workers' ports (0 = none fixed) are chosen at random by each process.
    common = ["--block", "--num-cpus=1", "--min-worker-port=0", "--max-worker-port=0"]
    common += ["--object-store-memory=100000000", "--disable-usage-stats"]
    nodes: list[subprocess.Popen[bytes]] = []
    try:
        head_log = root / "head.log"
        with head_log.open("wb") as log:
            nodes.append(
                subprocess.Popen(
                    [str(RAY), "start", "--head", f"--port={gcs_port}", "--include-dashboard=false"]
                    + [f"--ray-client-server-port={client_port}", f"--dashboard-port={api_port}"]
                    + [f"--dashboard-agent-listen-port={head_agent_port}"]
                    + [f"--temp-dir={root / 'head'}", *common],
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    env=env,
                    start_new_session=True,
                )
            )
        address = wait_for_address(root / "head", nodes[0], head_log)
        second_log = root / "second.log"
        with second_log.open("wb") as log:
            nodes.append(
                subprocess.Popen(
                    [str(RAY), "start", f"--address={address}", f'--resources={{"{SECOND_NODE_RESOURCE}": 1}}']
                    + [f"--dashboard-agent-listen-port={second_agent_port}", f"--temp-dir={root / 'second'}", *common],
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    env=env,
                    start_new_session=True,
                )
            )
        wait_for_address(root / "second", nodes[1], second_log)
        yield Cluster(address=address, ray_env=ray_env, temp_dirs=(root / "head", root / "second"))
    finally:
        errors = []
        for node in reversed(nodes):  # every node, whatever happens to one
            try:
                stop_node(node)
            except Exception as err:  # raised below, once the other nodes are stopped too
                errors.append(err)
        shutil.rmtree(root, ignore_errors=True)
        if errors:
            raise errors[0]


def test_sweep_places_its_trials_on_both_nodes(two_node_cluster: Cluster, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "training.sweep", "--address", two_node_cluster.address]
    command += ["--env", TOY_SHIPPED_ID, "--algo", "sac", "--seeds", "0", "1", "--steps", "200"]
    command += ["--config", str(tiny_config(tmp_path, "sac")), "--episodes", "2", "--cpus-per-trial", "1"]
    command += ["--out", str(out)]
    # the driver runs in the checkout, as a user's would; the trials get the shipped copy
    driver_env = {**os.environ, **two_node_cluster.ray_env}
    done = subprocess.run(command, cwd=REPO, env=driver_env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]

    report = json.loads((out / "sweep.json").read_text())
    nodes = {n["node_id"]: n for n in report["nodes"]}
    assert len(nodes) == 2 and all(n["alive"] for n in nodes.values())
    second = [i for i, n in nodes.items() if n["resources"].get(SECOND_NODE_RESOURCE) == 1.0]
    assert len(second) == 1 and all(n["resources"]["CPU"] == 1.0 for n in nodes.values())
    trials = report["trials"]
    assert sorted(t["seed"] for t in trials) == [0, 1]
    # one trial per node: the head's and the second node's, each by Ray's own id of the node
    assert sorted(t["node_id"] for t in trials) == sorted(nodes)
    # Tune's records of the same trials (written by the driver) name the same nodes
    tune_results = [json.loads(p.read_text().splitlines()[-1]) for p in (out / "ray" / "sweep").glob("*/result.json")]
    assert sorted(r["node_id"] for r in tune_results) == sorted(nodes)
    assert {r["node_ip"] for r in tune_results} == {n["node_ip"] for n in nodes.values()}
    table = (out / "sweep.md").read_text()
    for t in trials:
        assert (Path(t["run_dir"]) / "metrics.json").is_file()
        assert f"| {t['node_ip']} ({t['node_id'][:8]}) |" in table
    # each node ran the checkout's code as Ray shipped and unpacked it there (the job's working dir)
    for temp_dir in two_node_cluster.temp_dirs:
        shipped = list(temp_dir.glob("session_latest/runtime_resources/working_dir_files/*/training/sweep.py"))
        assert [p.read_bytes() for p in shipped] == [(REPO / "training" / "sweep.py").read_bytes()]
