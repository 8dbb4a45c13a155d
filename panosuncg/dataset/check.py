"""``panosuncg check``: validate a built dataset before publishing it (SPEC section 5).

:func:`check_dataset` never stops at the first problem; it returns a
:class:`CheckReport` listing every problem it found, each naming the file or key:

1. the manifest parses (:func:`panosuncg.dataset.manifest.read_manifest`);
2. every file listed in ``files`` exists and matches its sha256; nothing is unlisted;
3. ``splits/*.txt`` agree with the manifest and are disjoint by scene; every scene of a
   split has ``scene.json``, ``scene.glb`` and at least one trajectory;
4. per trajectory: ``trajectory.json`` parses, ``poses.txt`` and ``poses_noisy.txt``
   are valid TUM files with one increasing timestamp per frame, and exactly frames
   ``000000 .. N-1`` exist for every modality of the manifest;
5. every frame decodes with the SPEC shape and dtype: rgb uint8 [H, W, 3]; depth one
   float32 channel "Y", finite and >= 0 with some valid pixels; normal float32 "R", "G",
   "B", unit length where depth is valid; semantic (ids in the class table) and
   instance uint16 [H, W] (for cubemap trajectories [w, 6w], the faces side by side in
   the paper's order, as the renderer writes them);
6. geometric consistency (:mod:`panosuncg.dataset.consistency`): for ``samples`` pairs per
   trajectory, frame t+1 is warped into frame t with the ground-truth depth and pose
   (cubemap frames are first converted to equirect at height 2w); a pair fails when
   ``ratio`` (error with the ground truth / least error with a perturbed pose) exceeds
   ``max_ratio`` or fewer than ``min_consistent`` of the valid pixels are
   depth-consistent.

It also gathers a summary (frames, scenes, depth range, class frequencies) and can
write a preview image of the checked pairs.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from panosuncg.dataset.consistency import pair_consistency
from panosuncg.dataset.manifest import EXT, MANIFEST, SPLITS, read_manifest, read_split_file
from panosuncg.errors import PanosuncgError, Problem
from panosuncg.fileio import read_json, read_png, sha256_file
from panosuncg.geometry import read_tum, relative_pose_np

MIN_HEIGHT = 64


@dataclass(frozen=True)
class PairResult:
    """Geometric check of frame ``source`` (= target + 1) warped into frame ``target``."""

    target: int
    source: int
    error: float
    error_wrong: float
    ratio: float
    consistent: float


@dataclass
class TrajectoryResult:
    """Geometric check of one trajectory (``key`` = ``"scene/traj"``)."""

    key: str
    frames: int
    pairs: list[PairResult] = field(default_factory=list)
    failed: list[PairResult] = field(default_factory=list)
    skipped: str | None = None  # why no pair was checked, if so

    @property
    def ratio_median(self) -> float:
        return float(np.median([p.ratio for p in self.pairs])) if self.pairs else math.nan

    @property
    def ratio_max(self) -> float:
        return max((p.ratio for p in self.pairs), default=math.nan)

    @property
    def consistent_min(self) -> float:
        return min((p.consistent for p in self.pairs), default=math.nan)

    @property
    def worst(self) -> PairResult | None:
        """The pair with the highest ratio (nan counts highest)."""
        return max(self.pairs, key=lambda p: math.inf if math.isnan(p.ratio) else p.ratio, default=None)


@dataclass
class CheckReport:
    """Everything :func:`check_dataset` found; ``ok`` when there is no problem."""

    root: str
    problems: list[Problem] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    trajectories: list[TrajectoryResult] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def to_dict(self) -> dict:
        """JSON-ready dict (nan written as null)."""
        def clean(x):
            if isinstance(x, float):
                return None if math.isnan(x) or math.isinf(x) else x
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items()}
            if isinstance(x, list | tuple):
                return [clean(v) for v in x]
            return x

        return clean({
            "root": self.root,
            "ok": self.ok,
            "problems": [asdict(p) for p in self.problems],
            "summary": self.summary,
            "trajectories": [
                {"key": t.key, "frames": t.frames, "ratio_median": t.ratio_median, "ratio_max": t.ratio_max,
                 "consistent_min": t.consistent_min, "ok": not t.failed, "skipped": t.skipped,
                 "pairs": [asdict(p) for p in t.pairs]}
                for t in self.trajectories
            ],
        })


# ---------------------------------------------------------------- frame decoding


def _read_exr_native(path: Path) -> dict[str, np.ndarray]:
    """EXR channels with their stored dtype (fileio.read_exr casts to float32)."""
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        return {k: np.asarray(c.pixels) for k, c in f.channels().items()}


@dataclass
class _FrameStats:
    problems: list[Problem] = field(default_factory=list)
    depth_min: float = math.inf
    depth_max: float = 0.0
    depth_sum: float = 0.0
    valid: int = 0
    pixels: int = 0
    classes: np.ndarray | None = None  # pixel count per semantic id


def _check_frame(root: Path, rel: dict[str, str], shape: tuple[int, int], class_ids: set[int]) -> _FrameStats:
    """Decode one frame's files (``rel``: modality -> relative path) and check them against the SPEC."""
    st = _FrameStats()

    def bad(m: str, what: str) -> None:
        st.problems.append(Problem(rel[m], what))

    depth = normal = None
    for m, r in rel.items():
        path = root / r
        try:
            if EXT[m] == "exr":
                ch = _read_exr_native(path)
            else:
                a = read_png(path)
        except PanosuncgError as exc:
            bad(m, exc.message)
            continue
        except Exception as exc:  # noqa: BLE001 - OpenEXR raises bare RuntimeError/OSError
            bad(m, f"unreadable EXR ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})")
            continue
        if m == "rgb":
            if a.dtype != np.uint8 or a.shape != (*shape, 3):
                bad(m, f"expected uint8 {(*shape, 3)}, got {a.dtype} {a.shape}")
        elif m in ("semantic", "instance"):
            if a.dtype != np.uint16 or a.shape != shape:
                bad(m, f"expected uint16 {shape}, got {a.dtype} {a.shape}")
            elif m == "semantic":
                st.classes = np.bincount(a.ravel())
                unknown = sorted(set(np.flatnonzero(st.classes).tolist()) - class_ids)
                if unknown:
                    bad(m, f"class ids {unknown[:10]} are not in the class table")
        else:
            want = ["Y"] if m == "depth" else ["B", "G", "R"]
            if sorted(ch) != want:
                bad(m, f"expected channels {want}, got {sorted(ch)}")
                continue
            dtypes = {str(c.dtype) for c in ch.values()}
            shapes = {c.shape for c in ch.values()}
            if dtypes != {"float32"} or shapes != {shape}:
                bad(m, f"expected float32 {shape}, got {sorted(dtypes)} {sorted(shapes)}")
                continue
            if m == "depth":
                d = ch["Y"]
                if not np.isfinite(d).all() or (d < 0).any():
                    bad(m, "depth has NaN, inf or negative values")
                    continue
                depth = d
                v = d > 0
                st.valid, st.pixels = int(v.sum()), d.size
                if not st.valid:
                    bad(m, "no valid depth (all zero)")
                    continue
                st.depth_min, st.depth_max, st.depth_sum = float(d[v].min()), float(d.max()), float(d[v].sum())
            else:
                normal = np.stack([ch["R"], ch["G"], ch["B"]], -1)
    if depth is not None and normal is not None:
        norm = np.linalg.norm(normal[depth > 0], axis=-1)
        off = float(np.mean(np.abs(norm - 1) > 1e-3)) if norm.size else 0.0
        if off > 0:
            bad("normal", f"{off:.1%} of the normals at valid depth are not unit length")
    return st


# ---------------------------------------------------------------- the check


class _Checker:
    def __init__(self, root: Path, workers: int, progress: bool):
        self.root = root
        self.report = CheckReport(str(root))
        self.pool = ThreadPoolExecutor(max_workers=workers)
        self.progress = progress

    def problem(self, path, message: str) -> None:
        self.report.problems.append(Problem(str(path), message))

    def map(self, fn: Callable, items: list, label: str) -> Iterable:
        results = self.pool.map(fn, items)
        if not self.progress:
            return results
        from rich.console import Console
        from rich.progress import track

        return track(results, total=len(items), description=label, console=Console(stderr=True), transient=True)

    # 2. files and hashes
    def files(self, listed: dict[str, str]) -> set[str]:
        on_disk = set()
        for dirpath, _, names in os.walk(self.root):
            for n in names:
                rel = (Path(dirpath) / n).relative_to(self.root).as_posix()
                if rel != MANIFEST:
                    on_disk.add(rel)
        for rel in sorted(listed):
            if rel.startswith("/") or "\\" in rel or ".." in rel.split("/"):
                self.problem(f"{MANIFEST}: files", f"path {rel!r} escapes the dataset")
        for rel in sorted(set(listed) - on_disk):
            self.problem(rel, "listed in dataset.json but missing")
        for rel in sorted(on_disk - set(listed)):
            self.problem(rel, "not listed in dataset.json")
        both = sorted(set(listed) & on_disk)
        for rel, sha in zip(both, self.map(lambda r: sha256_file(self.root / r), both, "hashing"), strict=True):
            if sha != listed[rel]:
                self.problem(rel, "sha256 differs from dataset.json (file changed or truncated)")
        self.report.summary["files"] = len(on_disk)
        self.report.summary["bytes"] = sum((self.root / r).stat().st_size for r in on_disk)
        return on_disk

    # 3. splits and scenes
    def splits(self, m: dict, on_disk: set[str]) -> None:
        member: dict[str, list[str]] = {}
        for split in SPLITS:
            try:
                ids = read_split_file(self.root, split)
            except PanosuncgError as exc:
                self.problem(f"splits/{split}.txt", exc.message)
                ids = m["splits"][split]
            if ids != m["splits"][split]:
                self.problem(f"splits/{split}.txt", f"lists {ids} but dataset.json splits.{split} lists {m['splits'][split]}")
            for s in set(ids) | set(m["splits"][split]):
                member.setdefault(s, []).append(split)
            dups = sorted({s for s in ids if ids.count(s) > 1})
            if dups:
                self.problem(f"splits/{split}.txt", f"lists {dups} more than once")
        for scene, where in sorted(member.items()):
            if len(where) > 1:
                self.problem("splits", f"scene {scene} is in more than one split: {' and '.join(where)}")
            info = m["scenes"].get(scene)
            if info is None:
                self.problem(f"{MANIFEST}: scenes", f"scene {scene} of split {where[0]} is not in 'scenes'")
            elif info.get("split") not in where:
                self.problem(f"{MANIFEST}: scenes.{scene}.split", f"says {info.get('split')!r} but the scene is in {where}")
            for f in ("scene.json", "scene.glb"):
                if f"scenes/{scene}/{f}" not in on_disk:
                    self.problem(f"scenes/{scene}/{f}", "missing")
        by_scene: dict[str, list[str]] = {}
        for key in m["trajectories"]:
            by_scene.setdefault(key.split("/")[0], []).append(key.split("/")[1])
        for scene in sorted(set(member) - set(by_scene)):
            self.problem(scene, f"scene of split {member[scene][0]} has no trajectories")
        for scene in sorted(set(by_scene) - set(member)):
            self.problem(scene, "scene has trajectories but is in no split")
        for scene, info in sorted(m["scenes"].items()):
            if scene not in member:
                self.problem(f"{MANIFEST}: scenes.{scene}", "scene is in no split")
            elif isinstance(info, dict) and "trajectories" in info and sorted(info["trajectories"]) != sorted(by_scene.get(scene, [])):
                self.problem(f"{MANIFEST}: scenes.{scene}.trajectories",
                             f"lists {sorted(info['trajectories'])} but 'trajectories' has {sorted(by_scene.get(scene, []))}")
        self.report.summary["scenes"] = {s: len(m["splits"][s]) for s in SPLITS}

    # 4. trajectory files and poses
    def trajectory(self, m: dict, key: str, on_disk: set[str]) -> np.ndarray | None:
        """Checks of one trajectory's non-frame files; returns T_wc [N, 4, 4] or None."""
        n = m["trajectories"][key]["frames"]
        expected = {f"{key}/{f}" for f in ("trajectory.json", "poses.txt", "poses_noisy.txt")}
        expected |= {f"{key}/{mod}/{i:06d}.{EXT[mod]}" for mod in m["modalities"] for i in range(n)}
        present = {p for p in on_disk if p.startswith(f"{key}/")}
        for rel in sorted(expected - present):
            self.problem(rel, f"missing (trajectory has {n} frames)")
        for rel in sorted(present - expected):
            self.problem(rel, f"unexpected file (trajectory has {n} frames of {m['modalities']})")
        if f"{key}/trajectory.json" in present:
            try:
                read_json(self.root / key / "trajectory.json")
            except PanosuncgError as exc:
                self.problem(f"{key}/trajectory.json", exc.message)
        poses = None
        stamps = {}
        for name in ("poses.txt", "poses_noisy.txt"):
            rel = f"{key}/{name}"
            if rel not in present:
                continue
            try:
                ts, T = read_tum(self.root / rel)
            except PanosuncgError as exc:
                self.problem(rel, exc.message)
                continue
            if len(ts) != n:
                self.problem(rel, f"{len(ts)} poses but dataset.json lists {n} frames")
                continue
            if n > 1 and not (np.diff(ts) > 0).all():
                self.problem(rel, "timestamps are not strictly increasing")
            stamps[name] = ts
            if name == "poses.txt":
                poses = T
        if len(stamps) == 2 and not np.allclose(stamps["poses.txt"], stamps["poses_noisy.txt"], atol=1e-6):
            self.problem(f"{key}/poses_noisy.txt", "timestamps differ from poses.txt")
        return poses

    # 5. frame contents
    def frames(self, m: dict, on_disk: set[str]) -> None:
        class_ids = {c["id"] for c in m["classes"]}
        jobs = []
        for key, info in m["trajectories"].items():
            shape = (info["height"], info["width"])  # cubemap: the film strip, w x 6w
            for i in range(info["frames"]):
                rel = {mod: f"{key}/{mod}/{i:06d}.{EXT[mod]}" for mod in m["modalities"]}
                rel = {k: v for k, v in rel.items() if v in on_disk}
                if rel:
                    jobs.append((rel, shape))
        stats = list(self.map(lambda j: _check_frame(self.root, j[0], j[1], class_ids), jobs, "decoding frames"))
        for st in stats:
            self.report.problems.extend(st.problems)
        valid = sum(s.valid for s in stats)
        pixels = sum(s.pixels for s in stats)
        counts = [s.classes for s in stats if s.classes is not None]
        names = {c["id"]: c["name"] for c in m["classes"]}
        summary = self.report.summary
        summary["trajectories"] = len(m["trajectories"])
        summary["frames"] = sum(i["frames"] for i in m["trajectories"].values())
        summary["resolutions"] = sorted({f"{i['camera']} {i['height']}x{i['width']}" for i in m["trajectories"].values()})
        summary["modalities"] = list(m["modalities"])
        summary["depth_m"] = {
            "min": min((s.depth_min for s in stats if s.valid), default=math.nan),
            "max": max((s.depth_max for s in stats if s.valid), default=math.nan),
            "mean": sum(s.depth_sum for s in stats) / valid if valid else math.nan,
        }
        summary["valid_fraction"] = valid / pixels if pixels else math.nan
        if counts:
            total = np.zeros(max(len(c) for c in counts), np.int64)
            for c in counts:
                total[: len(c)] += c
            freq = {names.get(i, str(i)): float(total[i] / total.sum()) for i in np.flatnonzero(total)}
            summary["class_frequency"] = dict(sorted(freq.items(), key=lambda kv: -kv[1]))

    # 6. geometric consistency
    def geometry(self, m: dict, poses: dict[str, np.ndarray], samples: int, max_ratio: float,
                 min_consistent: float, min_height: int) -> None:
        bad = {p.path for p in self.report.problems}
        jobs = []
        for key in sorted(m["trajectories"]):
            info = m["trajectories"][key]
            n = info["frames"]
            res = TrajectoryResult(key, n)
            self.report.trajectories.append(res)
            T = poses.get(key)
            height = info["height"] * (2 if info["camera"] == "cubemap" else 1)
            if T is None:
                res.skipped = "poses.txt unusable"
            elif n < 2 or samples < 1:
                res.skipped = "fewer than 2 frames" if n < 2 else "samples = 0"
            elif height < min_height:
                res.skipped = f"equirect height {height} < {min_height}: too coarse for a photometric check"
            if res.skipped:
                continue
            targets = np.unique(np.linspace(0, n - 2, min(samples, n - 1)).round().astype(int))
            for t in targets.tolist():
                files = [f"{key}/{mod}/{i:06d}.{EXT[mod]}" for i in (t, t + 1) for mod in ("rgb", "depth")]
                if not any(f in bad for f in files):
                    jobs.append((res, info, t, files, relative_pose_np(T[t + 1], T[t])))
        results = self.map(lambda j: _pair(self.root, j[1], j[3], j[4]), jobs, "geometric check")
        for (res, _, t, _, _), r in zip(jobs, results, strict=True):
            pr = PairResult(t, t + 1, r.error, r.error_wrong, r.ratio, r.consistent)
            res.pairs.append(pr)
            if not (pr.ratio <= max_ratio and pr.consistent >= min_consistent):
                res.failed.append(pr)
        for res in self.report.trajectories:
            if res.failed:
                w = max(res.failed, key=lambda p: (math.inf if math.isnan(p.ratio) else p.ratio, -p.consistent))
                self.problem(res.key, (
                    f"geometric check failed for {len(res.failed)} of {len(res.pairs)} frame pairs; worst: frame "
                    f"{w.source:06d} warped into {w.target:06d} with the ground-truth pose has error ratio {w.ratio:.2f} "
                    f"(limit {max_ratio}) against a perturbed pose ({w.error:.4f} vs {w.error_wrong:.4f}) and "
                    f"{w.consistent:.0%} depth-consistent pixels (limit {min_consistent:.0%}): "
                    "wrong pose, depth or frame order"))
        ratios = [p.ratio for r in self.report.trajectories for p in r.pairs]
        self.report.summary["geometry"] = {
            "pairs": len(ratios),
            "ratio_median": float(np.nanmedian(ratios)) if ratios else math.nan,
            "ratio_max": float(np.nanmax(ratios)) if ratios and not np.isnan(ratios).all() else math.nan,
            "consistent_min": min((p.consistent for r in self.report.trajectories for p in r.pairs), default=math.nan),
            "max_ratio": max_ratio,
            "min_consistent": min_consistent,
            "skipped": sum(r.skipped is not None for r in self.report.trajectories),
        }


def _load_pair(root: Path, info: dict, files: list[str]):
    from panosuncg.fileio import read_depth_exr

    rgb_t, d_t, rgb_s, d_s = (read_png(root / f) if f.endswith(".png") else read_depth_exr(root / f) for f in files)
    if info["camera"] == "cubemap":
        from panosuncg.geometry import cube_to_equi_np
        from panosuncg.render.renderer import strip_to_faces

        h = 2 * info["height"]  # equirect height matching the face size w
        rgb_t, rgb_s = (np.round(cube_to_equi_np(strip_to_faces(x.astype(np.float32)), h)).astype(np.uint8) for x in (rgb_t, rgb_s))
        d_t, d_s = (cube_to_equi_np(strip_to_faces(x), h, mode="nearest") for x in (d_t, d_s))
    return rgb_t, d_t, rgb_s, d_s


def _pair(root: Path, info: dict, files: list[str], T_src_tgt: np.ndarray, images: bool = False):
    rgb_t, d_t, rgb_s, d_s = _load_pair(root, info, files)
    r, maps = pair_consistency(rgb_t, d_t, rgb_s, d_s, T_src_tgt)
    return (r, {"rgb": rgb_t, "depth": d_t, **maps}) if images else r


def check_dataset(root: str | os.PathLike, samples: int = 8, max_ratio: float = 0.7, min_consistent: float = 0.5,
                  min_height: int = MIN_HEIGHT, preview: str | os.PathLike | None = None,
                  workers: int | None = None, progress: bool = False, expect: str | None = None) -> CheckReport:
    """Check a dataset directory (see module docstring).

    Args:
        root: the dataset (holding dataset.json).
        samples: frame pairs checked geometrically per trajectory (evenly spaced; 0: none).
        max_ratio: largest accepted error ratio of a pair.
        min_consistent: smallest accepted fraction of depth-consistent pixels of a pair.
        min_height: skip the geometric check of trajectories whose (equirect) height is
            lower: there a 5-degree perturbation is under two pixels and render noise
            hides it (at 32 x 64 correct frames reach ratios of 0.9).
        preview: write a PNG of the checked pairs here (worst trajectories first), if any
            pair was checked; its path is then ``report.summary["preview"]``.
        workers: threads for hashing and decoding (default: CPU count, at most 8).
        progress: show progress bars on stderr.
        expect: the published sha256 of ``dataset.json``; a different manifest is a
            problem (pins the dataset: an edited manifest cannot vouch for edited files).
    Returns:
        The report; ``report.ok`` is True when nothing is wrong.
    Raises:
        PanosuncgError only when ``root`` is not a directory.
    """
    root = Path(root)
    if not root.is_dir():
        raise PanosuncgError("dataset directory not found", root)
    checker = _Checker(root, workers or min(8, os.cpu_count() or 1), progress)
    report = checker.report
    if expect is not None:
        if (root / MANIFEST).is_file():
            digest = sha256_file(root / MANIFEST)
            report.summary["manifest_sha256"] = digest
            if digest != expect.strip().lower():
                checker.problem(MANIFEST, f"sha256 {digest} is not the expected {expect.strip().lower()} "
                                          "(the manifest is not the published one)")
    try:
        m = read_manifest(root)
    except PanosuncgError as exc:
        checker.problem(MANIFEST, exc.message)
        return report
    with checker.pool:
        on_disk = checker.files(m["files"])
        checker.splits(m, on_disk)
        poses = {}
        for key in sorted(m["trajectories"]):
            T = checker.trajectory(m, key, on_disk)
            if T is not None:
                poses[key] = T
        checker.frames(m, on_disk)
        checker.geometry(m, poses, samples, max_ratio, min_consistent, min_height)
    report.problems.sort(key=lambda p: p.path)
    if preview is not None and any(t.pairs for t in report.trajectories):
        report.summary["preview"] = str(write_preview(root, m, report, preview))
    return report


# ---------------------------------------------------------------- preview


def _colormap(x: np.ndarray, vmax: float, name: str) -> np.ndarray:
    import matplotlib

    return (matplotlib.colormaps[name](np.clip(x / vmax, 0, 1))[..., :3] * 255).astype(np.uint8)


def write_preview(root: Path, manifest: dict, report: CheckReport, path: str | os.PathLike, rows: int = 4) -> Path:
    """PNG of the worst checked pair of up to ``rows`` trajectories (failing ones first).

    Columns: target RGB | target depth (turbo, 0 black) | source warped with the
    ground-truth pose | its L1 error | the best perturbed pose's L1 error (magma,
    0..0.25; black = not depth-consistent).
    """
    from PIL import Image, ImageDraw

    from panosuncg.fileio import write_png

    picked = sorted((t for t in report.trajectories if t.pairs), key=lambda t: (not t.failed, -np.nan_to_num(t.ratio_max, nan=np.inf)))[:rows]
    panels = []
    for tr in picked:
        w = tr.worst
        info = manifest["trajectories"][tr.key]
        files = [f"{tr.key}/{mod}/{i:06d}.{EXT[mod]}" for i in (w.target, w.source) for mod in ("rgb", "depth")]
        _, T = read_tum(root / tr.key / "poses.txt")
        r, maps = _pair(root, info, files, relative_pose_np(T[w.source], T[w.target]), images=True)
        rgb_t, d_t = maps["rgb"], maps["depth"]
        warped = (maps["warped"] * 255).clip(0, 255).round().astype(np.uint8)
        vmax = float(np.percentile(d_t[d_t > 0], 99)) if (d_t > 0).any() else 1.0
        depth = _colormap(d_t, vmax, "turbo") * (d_t > 0)[..., None]
        err = [_colormap(maps[k], 0.25, "magma") * maps["consistent"][..., None] for k in ("error", "error_wrong")]
        row = np.concatenate([rgb_t, depth, warped, *err], axis=1)
        zoom = max(1, 128 // row.shape[0])  # tiny datasets: enlarge so the panels are readable
        row = row.repeat(zoom, 0).repeat(zoom, 1)
        label = f"{tr.key} {w.source:06d}->{w.target:06d} ratio {r.ratio:.2f} consistent {r.consistent:.0%}"
        panels.append((label, row))
    if not panels:
        raise PanosuncgError("nothing to preview: no frame pair was checked")
    width = max(p.shape[1] for _, p in panels)
    header = "target | depth | t+1 warped (ground truth) | L1 error | L1 error, perturbed pose"
    strips = []
    for text in [header] + [lbl for lbl, _ in panels]:
        bar = Image.new("RGB", (width, 14), (255, 255, 255))
        ImageDraw.Draw(bar).text((3, 1), text, fill=(0, 0, 0))
        strips.append(np.asarray(bar))
    out = [strips[0]]
    for (_, row), bar in zip(panels, strips[1:], strict=True):
        out += [bar, np.pad(row, ((0, 0), (0, width - row.shape[1]), (0, 0)))]
    path = Path(path)
    write_png(path, np.concatenate(out, axis=0))
    return path
