"""``panosuncg build``: scenes -> trajectories -> frames -> ``dataset.json``, on Dask.

Work is cut into idempotent tasks that each skip what is already on disk and return the
sha256 of the files they own:

1. ``scene``: generate scene ``seed`` and save it into ``scenes/<scene>/`` (staged in
   ``.staging/`` and renamed into place, so the folder exists only when complete);
2. ``plan``: plan the scene's trajectories into ``<scene>/<traj>/`` (staged the same way);
3. ``frames``: render a chunk of a trajectory's frames (each file written atomically).

The driver submits a scene's plan when its scene is done and its frame chunks when the
plan is done, retries failed tasks (``compute.retries``), keeps going with the rest, and
writes ``splits/`` and ``dataset.json`` (:mod:`panosuncg.dataset.manifest`) at the end.
``--resume`` reruns the same graph: finished files are kept, missing ones are made, and
the manifest is identical to an uninterrupted build because every output is a pure
function of the config (llvm_ad_rgb renders are bit-deterministic). Before it starts, a
resume keeps only the files a previous run recorded (the previous ``dataset.json`` and
the journal of finished tasks, ``.build.journal``) whose sha256 still matches: a changed,
missing or unrecorded frame is deleted and rendered again, a changed scene or trajectory
file makes its folder be made again, so a resume never re-signs altered data.

Guards (:func:`estimate`, :func:`check_resources`, :func:`build_lock`, :func:`stop_on_signals`):
the config's memory and disk needs are estimated and refused before anything is
written; one build holds an exclusive lock on the output folder (a second build or
``--resume`` into it is refused); SIGINT and SIGTERM stop the build within a frame,
leaving only complete files (every write is atomic), and ``--resume`` finishes it.

Execution: ``workers=0`` runs the tasks in this process (no Dask); otherwise an embedded
``LocalCluster`` of ``workers`` single-task processes whose Dr.Jit pools share the cores
(``cores // workers`` threads each), or an existing cluster at ``scheduler`` (every
worker must see ``out`` at the same path).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import resource
import shutil
import signal
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from panosuncg.dataset.config import BuildConfig
from panosuncg.dataset.manifest import MANIFEST, make_manifest
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_json, sha256_file, write_json, write_text

STATE = ".build.json"
STAGING = ".staging"
JOURNAL = ".build.journal"  # one JSON object {path: sha256} per finished task, appended by the driver


# ---------------------------------------------------------------- worker side


def configure_threads(threads: int | None) -> None:
    """Size this process's Dr.Jit thread pool (None: leave Dr.Jit's default, all cores)."""
    if threads:
        import drjit as dr

        if dr.thread_count() != threads:
            dr.set_thread_count(int(threads))


def _hash_tree(root: Path, rel_to: Path) -> dict[str, str]:
    return {p.relative_to(rel_to).as_posix(): sha256_file(p) for p in sorted(root.rglob("*")) if p.is_file()}


def _publish(staged: Path, final: Path) -> None:
    """Rename a completed staging folder into place (a concurrent twin may have won)."""
    final.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.replace(staged, final)
    except OSError:
        if not final.is_dir():
            raise
        shutil.rmtree(staged, ignore_errors=True)


def _stage(out: Path, name: str) -> Path:
    p = out / STAGING / f"{name}-{uuid.uuid4().hex[:8]}"
    p.mkdir(parents=True)
    return p


def peak_rss_mib() -> float:
    """Peak resident memory of this process (MiB). Linux's VmHWM belongs to the address
    space, unlike ``ru_maxrss``, which a spawned worker inherits from its parent."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def task_scene(out: str, scene_id: str, seed: int, config: dict) -> dict:
    """Generate and save one scene unless ``scenes/<scene_id>`` exists; returns its file hashes."""
    from panosuncg.scenes import generate_scene, save_scene

    out_p = Path(out)
    final = out_p / "scenes" / scene_id
    if not final.is_dir():
        cfg = BuildConfig.model_validate(config)
        staged = _stage(out_p, scene_id)
        if cfg.scenes.files:
            _user_scene(Path(cfg.scenes.files[seed - cfg.scenes.seed]), cfg.scenes.import_params.model_dump(), staged)
        else:
            save_scene(generate_scene(seed, cfg.scene_config()), staged)
        _publish(staged, final)
    return {"files": _hash_tree(final, out_p), "rss_mib": peak_rss_mib(), "pid": os.getpid()}


def _user_scene(src: Path, params: dict, staged: Path) -> None:
    """A user's scene into ``staged``: an imported folder copied as it is, a mesh file imported."""
    from panosuncg.scenes import import_mesh
    from panosuncg.scenes.importer import save_imported

    if src.is_dir():
        staged.mkdir(parents=True, exist_ok=True)
        for name in ("scene.json", "scene.glb"):
            shutil.copy2(src / name, staged / name)
    else:
        save_imported(import_mesh(src, **params), staged)


def task_plan(out: str, scene_id: str, seed: int, config: dict) -> dict:
    """Plan the trajectories of one scene unless ``<scene_id>/`` exists.

    Returns ``{"trajectories": {traj id: frame count}, "files": {...}}`` (trajectory files only).
    """
    from panosuncg.scenes import load_scene
    from panosuncg.trajectories import plan_trajectories, save_trajectory

    out_p = Path(out)
    final = out_p / scene_id
    if not final.is_dir():
        cfg = BuildConfig.model_validate(config)
        scene = load_scene(out_p / "scenes" / scene_id)
        trajs = plan_trajectories(scene, cfg.trajectories.count, seed, config=cfg.trajectory_config())
        staged = _stage(out_p, f"{scene_id}-plan")
        for k, traj in enumerate(trajs):
            save_trajectory(traj, staged / f"traj_{k:02d}")
        _publish(staged, final)
    trajs = {}
    files = {}
    for d in sorted(p for p in final.iterdir() if p.is_dir() and p.name.startswith("traj_")):
        trajs[d.name] = _frame_count(d)
        for p in sorted(d.iterdir()):
            if p.is_file():
                files[p.relative_to(out_p).as_posix()] = sha256_file(p)
    return {"trajectories": trajs, "files": files, "rss_mib": peak_rss_mib(), "pid": os.getpid()}


def _frame_count(traj_dir: Path) -> int:
    from panosuncg.trajectories import load_trajectory

    return len(load_trajectory(traj_dir))


def task_frames(out: str, scene_id: str, traj_id: str, start: int, stop: int, base_seed: int,
                config: dict, threads: int | None) -> dict:
    """Render frames ``start .. stop-1`` of one trajectory (skipping finished frames)."""
    from panosuncg.render.trajectory import get_renderer, render_frames
    from panosuncg.trajectories import load_trajectory

    configure_threads(threads)
    out_p = Path(out)
    cfg = BuildConfig.model_validate(config)
    traj_dir = out_p / scene_id / traj_id
    poses = load_trajectory(traj_dir).T_wc
    renderer = get_renderer(out_p / "scenes" / scene_id, cfg.render, threads=threads)
    t0 = time.perf_counter()
    hashes = render_frames(renderer, poses, traj_dir, range(start, stop), base_seed, on_frame=lambda i: check_stop())
    prefix = f"{scene_id}/{traj_id}/"
    return {
        "files": {prefix + k: v for k, v in hashes.items()},
        "frames": stop - start,
        "seconds": time.perf_counter() - t0,
        "rss_mib": peak_rss_mib(),
        "pid": os.getpid(),
    }


# ---------------------------------------------------------------- executors


class _SerialRunner:
    """Runs tasks in this process, in submission order, with retries (no Dask)."""

    def __init__(self, retries: int, threads: int | None):
        self.retries, self.threads = retries, threads
        self.queue: deque = deque()

    def submit(self, key: str, fn: Callable, *args):
        self.queue.append((key, fn, args))

    def __bool__(self) -> bool:
        return bool(self.queue)

    def next_done(self) -> tuple[str, object, BaseException | None]:
        key, fn, args = self.queue.popleft()
        err: BaseException | None = None
        for _ in range(self.retries + 1):
            check_stop()  # not a retry of a task that a stop signal broke
            try:
                return key, fn(*args), None
            except Exception as exc:  # noqa: BLE001 - a failed task is reported, not fatal
                err = exc
        check_stop()
        return key, None, err

    def memory_limits(self) -> list[int]:
        return []

    def close(self) -> None:
        pass


class _DaskRunner:
    """Submits tasks to a Dask distributed client; yields them as they finish."""

    def __init__(self, client, retries: int, cluster=None):
        from distributed import as_completed

        self.client, self.cluster, self.retries = client, cluster, retries
        self.done = as_completed([])
        self.n = 0

    def submit(self, key: str, fn: Callable, *args):
        self.done.add(self.client.submit(fn, *args, key=key, retries=self.retries, pure=False))
        self.n += 1

    def __bool__(self) -> bool:
        return self.n > 0

    def next_done(self):
        fut = next(self.done)
        self.n -= 1
        if fut.status == "error":
            return fut.key, None, fut.exception()
        return fut.key, fut.result(), None

    def memory_limits(self) -> list[int]:
        """Each worker's memory limit in bytes; workers without one (0 or missing) are left out."""
        workers = self.client.scheduler_info().get("workers", {}).values()
        return [int(w["memory_limit"]) for w in workers if w.get("memory_limit")]

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def default_workers(height: int, cores: int | None = None) -> int:
    """LocalCluster size for frames of ``height`` rows on this machine. Up to 128 rows, one
    single-threaded worker per core: scene generation, planning and each frame's kernel
    tracing are Python on one thread, and a second process keeps the second core busy
    (1.39x on 2 cores at 64 rows). Above, one worker per 2 cores, whose Dr.Jit pool uses
    both (a second worker was slower at 512 rows); docs/build.md."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores if height <= 128 else cores // 2)


def _worker_memory_limit(memory_limit: str | None, workers: int | None, scheduler: str | None) -> int | None:
    """``"4GiB"``, ``"800MB"``, ... -> bytes for the LocalCluster's workers, validated before
    anything is written (PanosuncgError for a bad size or a run without a LocalCluster)."""
    if memory_limit is None:
        return None
    if scheduler is not None or workers == 0:
        raise PanosuncgError("--memory-limit applies to the embedded LocalCluster only: set it where the "
                             "cluster's workers start (dask worker --memory-limit), or drop --workers 0")
    from dask.utils import parse_bytes

    try:
        n = parse_bytes(str(memory_limit))
    except (ValueError, TypeError):
        n = 0
    if n <= 0:
        raise PanosuncgError(f"memory limit {memory_limit!r} is not a size like 4GiB or 800MB")
    return n


def _make_runner(workers: int | None, scheduler: str | None, retries: int, threads: int | None,
                 memory_limit: int | None = None):
    """(runner, Dr.Jit threads per task); ``workers`` >= 1 local processes unless ``scheduler``
    is given or it is 0 (in this process); ``memory_limit`` in bytes per local worker."""
    cores = os.cpu_count() or 1
    if scheduler is None and workers == 0:
        return _SerialRunner(retries, threads), threads
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise PanosuncgError(f"cannot connect to Dask scheduler {scheduler}: {exc}") from None
        return _DaskRunner(client, retries), threads
    n = workers  # resolved by build() (default_workers)
    per = threads or max(1, cores // n)
    env = {k: str(per) for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": env, "distributed.worker.daemon": False}):
        # memory_limit: Dask's nanny restarts a worker that grows past it and the task is
        # retried; "auto" is the machine's memory divided among the workers.
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40, memory_limit=memory_limit or "auto")
    return _DaskRunner(Client(cluster), retries, cluster), per


# ---------------------------------------------------------------- guards

RENDER_BYTES_PER_PIXEL = 600
"""Peak memory of one render process per film pixel (Dr.Jit wavefronts, denoiser, frame
buffers): 520 B/pixel measured at 256 and 512 rows, independent of spp (docs/threat-model.md)."""
RENDER_BASE_BYTES = 512 << 20
"""Memory of a render process before its first frame (interpreter, Mitsuba, the scene)."""
FILE_BYTES_PER_PIXEL = {"rgb": 2.5, "depth": 2.5, "normal": 1.0, "semantic": 0.1, "instance": 0.1, "rgb_linear": 6.0}
"""Bytes per pixel of each pass's file: twice what PNG / ZIP-EXR stored for 11 frames of
two tiny rooms at 128 x 256 (1.21, 1.25, 0.27, 0.04, 0.04), for richer scenes; raw
float32 RGB is 12, half for the linear EXR."""


def estimate(cfg: BuildConfig) -> dict[str, int]:
    """Estimates of a build's needs: ``{"frames", "memory_per_process", "disk"}`` (bytes; see the constants)."""
    h, w = cfg.render.film_size
    frames = cfg.scenes.count * cfg.trajectories.count * cfg.trajectory_config().frames
    per_pixel = sum(FILE_BYTES_PER_PIXEL[m] for m in cfg.render.modalities)
    per_pixel += FILE_BYTES_PER_PIXEL["rgb_linear"] * (cfg.render.rgb_exr and "rgb" in cfg.render.modalities)
    return {"frames": frames, "memory_per_process": RENDER_BASE_BYTES + RENDER_BYTES_PER_PIXEL * h * w,
            "disk": int(frames * (per_pixel * h * w + 4096))}


def _mib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def check_resources(cfg: BuildConfig, out: Path, processes: int, memory_limit: int | None, resume: bool) -> dict[str, int]:
    """Refuse (PanosuncgError with the estimate) a build whose render processes would not fit
    in this machine's memory (or ``memory_limit`` per worker), or whose files would not fit
    on the disk holding ``out`` (not checked on resume: part of it is already there)."""
    need = estimate(cfg)
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    room = memory_limit if memory_limit else total // max(1, processes)
    if need["memory_per_process"] > room:
        where = f"the {_mib(room)} memory limit of a worker" if memory_limit else (
            f"this machine's {_mib(total)} memory" + (f" shared by {processes} workers" if processes > 1 else ""))
        raise PanosuncgError(f"a {cfg.render.height}-row render needs about {_mib(need['memory_per_process'])} per process, "
                             f"more than {where}; lower render.height", out)
    if not resume:
        probe = next(p for p in [out, *out.parents] if p.exists())
        free = shutil.disk_usage(probe).free
        if need["disk"] > free:
            raise PanosuncgError(f"{need['frames']} frames need about {_mib(need['disk'])} of disk, only {_mib(free)} "
                                 f"is free at {probe}; lower the frame count or height", out)
    return need


@contextlib.contextmanager
def build_lock(out: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on the output folder itself while building (no file is
    left behind; the kernel drops the lock when the process dies, even by SIGKILL)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:  # a parent is a file, no permission, ...
        raise PanosuncgError(f"cannot use as the output folder ({exc.strerror or exc})", out) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise PanosuncgError("another build (or --resume) is writing into this folder; wait for it or stop it", out) from None
        yield
    finally:
        os.close(fd)


class BuildInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: the build stops; finished files stay for ``--resume``."""


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`BuildInterrupted` in this (main) thread.

    The handler raises at once and also records the request, and :func:`check_stop`
    raises again at every frame and task boundary: a KeyboardInterrupt raised while
    Mitsuba / Dr.Jit run Python code from C++ (the integrator, during ``mi.render``) can
    be lost or turned into another error on its way out, which the runner then took for
    a failed task and retried (Ctrl-C was ignored, the build ended with exit 0). Mitsuba
    is imported first so that its import cannot replace the handlers. The previous
    handlers are put back on exit.
    """
    import threading

    from panosuncg._mitsuba import mitsuba

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mitsuba()

    def handler(signum, frame):
        _STOP[0] = f"stopped by {signal.Signals(signum).name}"
        raise BuildInterrupted(_STOP[0])

    _STOP[0] = None
    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        _STOP[0] = None


_STOP: list[str | None] = [None]  # why the build was asked to stop, set by the signal handler


def check_stop() -> None:
    """Raise :class:`BuildInterrupted` if a stop signal arrived (even if its exception was lost)."""
    if _STOP[0] is not None:
        raise BuildInterrupted(_STOP[0])


def _known_hashes(out: Path) -> dict[str, str]:
    """sha256 of every file a previous run of this build recorded: its ``dataset.json`` and
    its journal (a torn last line of a killed run is ignored)."""
    known: dict[str, str] = {}
    if (out / MANIFEST).is_file():
        files = read_json(out / MANIFEST).get("files")
        if isinstance(files, dict):
            known.update(files)
    if (out / JOURNAL).is_file():
        for line in (out / JOURNAL).read_text(encoding="utf-8", errors="replace").splitlines():
            with contextlib.suppress(ValueError):
                entry = json.loads(line)
                if isinstance(entry, dict):
                    known.update(entry)
    return known


def _verify_previous(out: Path) -> list[str]:
    """Before a resume: remove what cannot be vouched for, so it is made again.

    A file is kept only if a previous run recorded it (``dataset.json`` or the journal)
    and its sha256 still matches. A changed, missing or unrecorded frame file (an
    unrecorded one was written by a task that was stopped before it reported) is deleted
    and its frame rendered again; a changed, missing or unrecorded scene or trajectory
    file removes the scene's or its trajectories' folder (generated again,
    deterministically). Returns the paths found changed, missing or unrecorded.
    """
    known = _known_hashes(out)
    bad = [rel for rel, sha in sorted(known.items())
           if not (".." in rel.split("/") or rel.startswith("/"))
           and (not (out / rel).is_file() or sha256_file(out / rel) != sha)]
    for p in sorted(out.rglob("*")):
        rel = p.relative_to(out).as_posix()
        hidden = any(part.startswith(".") for part in p.relative_to(out).parts)  # state, staging, temporaries
        if p.is_file() and rel not in known and not hidden and not rel.startswith("splits/") and "/" in rel:
            bad.append(rel)
    for rel in bad:
        parts = rel.split("/")
        if parts[0] == "scenes" and len(parts) >= 3:
            shutil.rmtree(out / "scenes" / parts[1], ignore_errors=True)
        elif len(parts) == 4:  # <scene>/<traj>/<modality>/NNNNNN.ext
            (out / rel).unlink(missing_ok=True)
        elif len(parts) == 3:  # <scene>/<traj>/{trajectory.json, poses*.txt, ...}
            shutil.rmtree(out / parts[0], ignore_errors=True)
        else:  # splits/*.txt: rewritten by every run
            (out / rel).unlink(missing_ok=True)
    return sorted(set(bad))


def _journal(out: Path, files: dict[str, str]) -> None:
    with open(out / JOURNAL, "a", encoding="utf-8") as f:
        f.write(json.dumps(files, sort_keys=True) + "\n")


# ---------------------------------------------------------------- driver


def _describe_failure(err: BaseException) -> str:
    if type(err).__name__ == "KilledWorker":  # Dask's text is a paragraph; say what it means here
        return ("KilledWorker: its worker process died on every try (over the memory limit? "
                "see --memory-limit)")
    return f"{type(err).__name__}: {err}"


@dataclass
class BuildReport:
    """What a build did (not part of the dataset; timings vary between runs)."""

    out: Path
    frames: int = 0
    seconds: float = 0.0
    failures: list[str] = field(default_factory=list)
    peak_rss_mib: dict[int, float] = field(default_factory=dict)  # per worker pid
    memory_limit_mib: float | None = None  # smallest worker limit (Dask runs), None if unlimited
    remade: list[str] = field(default_factory=list)  # files a resume found changed or missing and made again


def resolved_config(cfg: BuildConfig) -> dict:
    """The scene and planner parameters the build really uses (presets expanded), so that
    an edited preset cannot silently change a dataset or a resumed build."""
    out = {"scene": cfg.scene_config().model_dump(mode="json"),
           "trajectory": cfg.trajectory_config().model_dump(mode="json")}
    if cfg.scenes.files:  # the user's files by content: an edited scan cannot slip into a resumed build
        out["sources"] = {f: sha256_file(Path(f) / "scene.glb" if Path(f).is_dir() else f) for f in cfg.scenes.files}
    return out


def _changed_keys(then: dict, now: dict, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ, as "key: then -> now" ("absent" where missing)."""
    out = []
    for k in sorted(set(then) | set(now), key=str):
        a, b = then.get(k, "absent"), now.get(k, "absent")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _changed_keys(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: {a!r} -> {b!r}")
    return out


def _prepare(out: Path, cfg: BuildConfig, resume: bool) -> list[str]:
    """Check the folder against the config; on resume, verify what is there (see
    :func:`_verify_previous`, whose findings are returned). ``dataset.json`` is kept until
    a finished build replaces it."""
    here = {"config": cfg.model_dump(mode="json"), "resolved": resolved_config(cfg)}
    state = out / STATE
    changed: list[str] = []
    if out.exists() and any(out.iterdir()):
        src = state if state.exists() else out / MANIFEST
        if not src.exists():
            raise PanosuncgError("output folder is not empty and holds no panosuncg build", out)
        if not resume:
            raise PanosuncgError("output folder already holds a build; pass --resume to finish or verify it", out)
        prev = read_json(src)
        if prev.get("config") != here["config"]:
            changed = ", ".join(_changed_keys(prev.get("config") or {}, here["config"])[:5])
            raise PanosuncgError(f"--resume with a different config than the build was started with ({changed})", out)
        if prev.get("resolved") != here["resolved"]:
            raise PanosuncgError("--resume: the scene or trajectory presets changed since the build started", out)
        changed = _verify_previous(out)
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / STAGING, ignore_errors=True)
    for tmp in out.rglob(".*.tmp*"):  # leftovers of writes killed mid-way
        if tmp.is_file():
            tmp.unlink()
    write_json(state, here)
    return changed


def build(
    config: BuildConfig,
    out: str | os.PathLike,
    resume: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    threads: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    memory_limit: str | None = None,
) -> BuildReport:
    """Build (or with ``resume`` finish) the dataset of ``config`` in ``out``.

    Args:
        workers: 0 = in this process; None = LocalCluster sized by :func:`default_workers`.
        scheduler: address of an existing Dask scheduler (overrides ``workers``).
        threads: Dr.Jit threads per worker (default: cores // workers; all cores if serial).
        on_progress: called with ``(frames done, frames expected)`` as chunks finish.
        memory_limit: per-worker memory limit of the embedded LocalCluster ("4GiB"; default:
            the machine's memory divided among the workers). A worker past it is restarted
            and its task retried (``compute.retries``).
    Returns:
        A :class:`BuildReport`.
    Raises:
        PanosuncgError: bad output folder, or tasks that failed after their retries
        (finished work stays on disk; run again with ``resume``).
    """
    out = Path(out).resolve()
    limit = _worker_memory_limit(memory_limit, workers, scheduler)
    if scheduler is None and workers is None:
        workers = default_workers(config.render.height)
    processes = 1 if scheduler is not None or workers == 0 else workers
    check_resources(config, out, processes, limit, resume)
    with build_lock(out), stop_on_signals():
        return _build(config, out, resume, workers, scheduler, threads, on_progress, limit)


def _build(config: BuildConfig, out: Path, resume: bool, workers: int | None, scheduler: str | None,
           threads: int | None, on_progress: Callable[[int, int], None] | None, limit: int | None) -> BuildReport:
    from panosuncg.scenes.classes import class_table

    t0 = time.perf_counter()
    changed = _prepare(out, config, resume)
    conf = config.model_dump(mode="json")
    splits = config.splits_map()
    split_of = {s: name for name, ids in splits.items() for s in ids}
    files: dict[str, str] = {}
    for name, ids in splits.items():
        p = out / "splits" / f"{name}.txt"
        write_text(p, "".join(f"{s}\n" for s in ids))
        files[f"splits/{name}.txt"] = sha256_file(p)

    report = BuildReport(out, remade=changed)
    runner, per_task_threads = _make_runner(workers, scheduler, config.compute.retries, threads, limit)
    limits = runner.memory_limits()
    report.memory_limit_mib = min(limits) / 2**20 if limits else None
    seeds = dict(config.scene_ids())
    scenes_meta = {sid: {"seed": seed, "split": split_of[sid], "trajectories": []} for sid, seed in seeds.items()}
    traj_meta: dict[str, dict] = {}
    fh, fw = config.render.film_size
    expected = config.scenes.count * config.trajectories.count * config.trajectory_config().frames
    done = 0
    chunk = config.compute.chunk_frames
    try:
        for sid, seed in seeds.items():
            runner.submit(f"scene-{sid}", task_scene, str(out), sid, seed, conf)
        while runner:
            key, result, err = runner.next_done()
            check_stop()
            if err is not None:
                report.failures.append(f"{key}: {_describe_failure(err)}")
                continue
            files.update(result["files"])
            _journal(out, result["files"])
            pid = result["pid"]
            report.peak_rss_mib[pid] = max(report.peak_rss_mib.get(pid, 0.0), result["rss_mib"])
            kind, _, rest = key.partition("-")
            if kind == "scene":
                runner.submit(f"plan-{rest}", task_plan, str(out), rest, seeds[rest], conf)
            elif kind == "plan":
                sid = rest
                expected -= config.trajectories.count * config.trajectory_config().frames
                for k, (tid, n) in enumerate(sorted(result["trajectories"].items())):
                    scenes_meta[sid]["trajectories"].append(tid)
                    traj_meta[f"{sid}/{tid}"] = {"frames": n, "height": fh, "width": fw, "camera": config.render.camera}
                    expected += n
                    base = seeds[sid] * 1000 + k
                    for a in range(0, n, chunk):
                        b = min(n, a + chunk)
                        runner.submit(f"frames-{sid}/{tid}/{a}", task_frames, str(out), sid, tid, a, b, base,
                                      conf, per_task_threads)
            else:
                done += result["frames"]
                report.frames = done
            if on_progress is not None:
                on_progress(done, expected)
    finally:
        runner.close()
    report.seconds = time.perf_counter() - t0
    if report.failures:
        head = "; ".join(report.failures[:3])
        raise PanosuncgError(
            f"{len(report.failures)} task(s) failed after {config.compute.retries} retries ({head}); "
            "finished work is kept, rerun with --resume", out)
    manifest = make_manifest(conf, resolved_config(config), class_table(), splits, scenes_meta, dict(sorted(traj_meta.items())),
                             list(config.render.modalities), files)
    write_json(out / MANIFEST, manifest)
    (out / STATE).unlink(missing_ok=True)
    (out / JOURNAL).unlink(missing_ok=True)
    shutil.rmtree(out / STAGING, ignore_errors=True)
    return report
