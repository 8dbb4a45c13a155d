"""A real distributed build (issue 24): ``dask scheduler`` and two ``dask worker`` processes
on 127.0.0.1, one of them killed mid-build; the manifest equals the in-process build's.

The dataset is ``test_build.CONFIG`` (two tiny scenes, 4 frames of 32 x 64 each), the
config the in-process reference of ``test_build`` renders, rather than the ``tiny``
preset, to keep the test under a minute on two cores. Every file, RGB included, is
compared through the manifest's sha256: the build documents llvm renders as
bit-deterministic, so RGB must match byte for byte too.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import test_build
from test_build import manifest_bytes

reference = test_build.reference  # the in-process build of test_build.CONFIG
DASK = str(Path(sys.executable).with_name("dask"))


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

    cfg_path, ref = reference
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1]), "OMP_NUM_THREADS": "1"}
    procs = [_spawn([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard",
                     "--idle-timeout", "120"], env)]
    try:
        for _ in range(2):
            procs.append(_spawn([DASK, "worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                                 "--no-dashboard", "--death-timeout", "30"], env))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "ds"
        driver = subprocess.Popen([sys.executable, "-m", "panosuncg", "build", str(cfg_path), "--out", str(out),
                                   "--scheduler", address, "--threads", "1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                                  start_new_session=True)
        procs.append(driver)
        deadline = time.monotonic() + 90
        while not list(out.glob("scene_*/traj_*/rgb/*.png")):
            assert driver.poll() is None, driver.stderr.read()
            assert time.monotonic() < deadline, "no frame within 90 s"
            time.sleep(0.05)
        _stop(procs[1])  # one worker dies mid-build; its tasks go to the other
        assert driver.wait(timeout=max(1.0, deadline - time.monotonic())) == 0, driver.stderr.read()
        assert manifest_bytes(out) == manifest_bytes(ref)
    finally:
        for p in reversed(procs):
            _stop(p)
