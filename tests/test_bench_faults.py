"""``bench/bench_faults.py``: its episodes go through the executor, and ``--workers 2`` (Ray
tasks) gives the figures ``--workers 1`` (in process) gives."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from tests.helpers import ROOT

BENCH = ROOT / "bench" / "bench_faults.py"
ARGS = ["--kind", "none", "--worlds", "2", "--seed", "1000", "--max-sim-seconds", "3"]


def _can_isolate() -> bool:
    if not (shutil.which("unshare") and shutil.which("ip")):
        return False
    return (
        subprocess.run(
            ["unshare", "-n", "-p", "-f", "--mount-proc", "ip", "link", "set", "lo", "up"],
            capture_output=True,
        ).returncode
        == 0
    )


def _run(args: list[str], isolate: bool) -> dict:
    """The script as a user runs it; with ``isolate`` in network and PID namespaces of its own
    (loopback up), so a local Ray stays on 127.0.0.1."""
    cmd = " ".join([sys.executable, str(BENCH), *args])
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    argv = (
        [
            "unshare",
            "-n",
            "-p",
            "-f",
            "--mount-proc",
            "bash",
            "-c",
            f"set -e\nip link set lo up\n{cmd}",
        ]
        if isolate
        else ["bash", "-c", cmd]
    )
    proc = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


@pytest.mark.slow
@pytest.mark.skipif(not _can_isolate(), reason="needs unshare, ip and the right to make namespaces")
def test_workers_2_gives_the_figures_of_workers_1():
    one = _run([*ARGS, "--workers", "1"], isolate=False)
    two = _run([*ARGS, "--workers", "2"], isolate=True)
    p1, p2 = one.pop("provenance"), two.pop("provenance")
    assert p1["seeds"] == p2["seeds"] and sum(b - a + 1 for a, b in p1["seeds"]) == 2
    assert p1["command"].endswith("--workers 1") and p2["command"].endswith("--workers 2")
    for doc in (one, two):
        doc.pop("wall_s")
    assert one == two
    assert one["episodes"] == 2 and one["failures"] == {"SIM_TIMEOUT": 2}


def test_bad_workers_is_one_line():
    proc = subprocess.run(
        [sys.executable, str(BENCH), *ARGS, "--workers", "0"],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
    )
    assert proc.returncode == 2 and "--workers" in proc.stderr
    assert "Traceback" not in proc.stderr
