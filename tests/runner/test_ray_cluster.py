"""A real two-node Ray cluster on this machine, and a worker killed mid-episode.

The cluster (``ray start --head`` with one CPU and a second ``ray start --address`` with one
CPU: two raylets) and the sweep sent to it run inside network and PID namespaces of their own
(``unshare -n -p -f --mount-proc``, loopback up): every connection stays on 127.0.0.1, and
``ray stop`` (or the namespace's end) stops only this cluster's processes.
"""

from __future__ import annotations

import json
import secrets
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from test_executor import SCENARIO, isolated, needs_netns

pytestmark = [pytest.mark.slow, needs_netns]


def _cluster_script(tmp: Path, body: str, port: int = 6390) -> str:
    """Start a two-node cluster (token authentication with a token of this test), run
    ``body``, stop the cluster whatever happens."""
    token = tmp / "token"
    token.write_text(secrets.token_hex(32))
    ray_tmp = tmp / "ray"  # short: Ray's socket paths must fit 107 bytes
    return f"""
export RAY_AUTH_MODE=token RAY_AUTH_TOKEN_PATH={token}
trap 'ray stop --force >/dev/null 2>&1 || true' EXIT
ray start --head --num-cpus 1 --port {port} --node-ip-address 127.0.0.1 \\
    --temp-dir {ray_tmp} --include-dashboard false --disable-usage-stats >/dev/null
ray start --address 127.0.0.1:{port} --num-cpus 1 --node-ip-address 127.0.0.1 \\
    --disable-usage-stats >/dev/null
ray status --address 127.0.0.1:{port} | grep -c node_ > {tmp}/nodes.txt || true
{body}
"""


@pytest.fixture
def short_tmp():
    """A temporary folder with a short path (Ray's socket paths must fit 107 bytes)."""
    path = Path(tempfile.mkdtemp(prefix="hnray", dir="/tmp"))
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)


def test_two_node_cluster_runs_a_sweep_on_both_nodes(tmp_path: Path, short_tmp: Path):
    scen = tmp_path / "short.yaml"
    scen.write_text(SCENARIO.replace("max_sim_seconds: 4", "max_sim_seconds: 3"))
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        f"scenario: {scen}\ngrid:\n  world.robot.noise.image: [0, 4]\n"
        f"seeds: [0, 1, 2]\nepisodes: 1\n"
    )
    out = tmp_path / "out"
    script = _cluster_script(
        short_tmp,
        f"{sys.executable} -m hybrid_nav.cli sweep {spec} "
        f"--address 127.0.0.1:6390 --workers 2 --out {out} "
        f"--quiet",
    )
    proc = isolated(script, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["backend"] == "ray" and doc["workers"] == 2 and doc["complete"]
    eps = [e for c in doc["cells"] for e in c["episodes"]]
    assert len(eps) == 6 and all(e["failure"] == "SIM_TIMEOUT" for e in eps)
    assert {e["node_ip"] for e in eps} == {"127.0.0.1"}
    nodes = doc["nodes"]
    print(f"episodes per node: {nodes}")
    assert len(nodes) == 2 and all(n > 0 for n in nodes.values()) and sum(nodes.values()) == 6


KILLER = """
import json, os, signal, sys, threading, time
import psutil
from hybrid_nav.runner.executor import EpisodeJob, RayExecutor
from hybrid_nav.runner.episode import episode_seeds
from hybrid_nav.scenario import load_scenario

scenario = load_scenario(sys.argv[1])
kills = []

def killer():  # kill the worker running the first episode, then its retry
    while len(kills) < 2:
        for p in psutil.process_iter(["pid", "cmdline"]):
            cmd = " ".join(p.info["cmdline"] or [])
            if cmd.startswith("ray::_run_job") and p.info["pid"] not in kills:
                time.sleep(1.0)  # mid-episode
                os.kill(p.info["pid"], signal.SIGKILL)
                kills.append(p.info["pid"])
                break
        time.sleep(0.1)

threading.Thread(target=killer, daemon=True).start()
seeds = episode_seeds(5, 2)
jobs = [EpisodeJob(scenario, s, i) for i, s in enumerate(seeds)]
with RayExecutor(1) as ex:
    first = next(ex.imap(jobs))
    while len(kills) < 2:
        time.sleep(0.1)
    rest = list(ex.imap(jobs[1:]))
print(json.dumps({"kills": len(kills), "outcomes": [
    {"index": o.job.index, "ran": o.ran, "failure": o.result.failure,
     "detail": o.result.failure_detail, "sim": o.result.sim_seconds} for o in [first, *rest]]}))
"""


def test_a_worker_killed_twice_records_worker_died_and_the_run_goes_on(tmp_path: Path):
    scen = tmp_path / "short.yaml"
    scen.write_text(SCENARIO.replace("max_sim_seconds: 4", "max_sim_seconds: 30"))
    script = tmp_path / "killer.py"
    script.write_text(KILLER)
    proc = isolated(f"{sys.executable} {script} {scen}", timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    assert doc["kills"] == 2
    first, second = doc["outcomes"]
    assert first["index"] == 0 and not first["ran"] and first["failure"] == "WORKER_DIED"
    assert "died twice" in first["detail"]
    assert second["index"] == 1 and second["ran"] and second["sim"] > 0
