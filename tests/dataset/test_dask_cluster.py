"""A real distributed build (issue 24): ``dask scheduler`` and two ``dask worker`` processes
on 127.0.0.1, one of them killed mid-build; the manifest equals the in-process build's.

The dataset is the ``tiny`` preset (3 scenes, 8 frames of 64 x 128 each), built once in
process as the reference. Every file, RGB included, is compared through the manifest's
sha256: the build documents llvm renders as bit-deterministic, so RGB must match byte for
byte too.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from panosuncg.dataset.build import build
from panosuncg.dataset.config import load_build_config

DASK = str(Path(sys.executable).with_name("dask"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """One uninterrupted in-process build of the ``tiny`` preset."""
    out = tmp_path_factory.mktemp("ref") / "ds"
    build(load_build_config("tiny"), out, workers=0)
    return out


def manifest_bytes(ds: Path) -> bytes:
    return (ds / "dataset.json").read_bytes()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _spawn(args: list[str], env: dict) -> subprocess.Popen:
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)  # its own session: the process and any children
    proc.wait(timeout=10)


def test_cluster_build_with_a_killed_worker_matches_in_process(reference, tmp_path):
    from distributed import Client

    ref = reference
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[2]), "OMP_NUM_THREADS": "1"}
    procs = [_spawn([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard",
                     "--idle-timeout", "120"], env)]
    try:
        for _ in range(2):
            procs.append(_spawn([DASK, "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                                 "--no-dashboard", "--death-timeout", "30"], env))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "ds"
        driver = subprocess.Popen([sys.executable, "-m", "panosuncg", "build", "tiny", "--out", str(out),
                                   "--scheduler", address, "--threads", "1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                                  start_new_session=True)
        procs.append(driver)
        deadline = time.monotonic() + 300  # a hang guard, generous for a loaded 2-core CI machine
        while not list(out.glob("scene_*/traj_*/rgb/*.png")):
            assert driver.poll() is None, driver.stderr.read()
            assert time.monotonic() < deadline, "no frame within 300 s"
            time.sleep(0.05)
        _stop(procs[1])  # one worker dies mid-build; its tasks go to the other
        assert driver.wait(timeout=max(1.0, deadline - time.monotonic())) == 0, driver.stderr.read()
        assert manifest_bytes(out) == manifest_bytes(ref)
    finally:
        for p in reversed(procs):
            _stop(p)
