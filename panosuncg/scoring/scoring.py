"""``score(submission, gt_root) -> Report``: validate, then score depth and poses.

Order of work: open the submission (zip entries checked before anything is read;
unsafe archives are refused at once), validate its structure, headers and poses
against the ground truth, then stream the depth frames through a thread pool (EXR
decoding and numpy release the GIL): each worker reads one ground-truth and one
predicted map, checks its pixel values and, only while no problem has been found,
reduces it to per-image metrics, so at most ``workers`` frames are in memory. The
pixel pass also runs when the structural checks failed, so one rejection lists
every problem (up to ``max_problems``); a rejected submission gets no report.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from panosuncg.errors import PanosuncgError
from panosuncg.scoring import metrics, pose
from panosuncg.scoring.gt import GroundTruth, load_ground_truth
from panosuncg.scoring.problems import MAX_PROBLEMS, Problems
from panosuncg.scoring.report import Report
from panosuncg.scoring.submission import Source, frame_max_bytes, open_submission, read_array
from panosuncg.scoring.validate import FrameFile, Plan, check_dtype, validate_submission

NPY_HEADER_MAX = 4096


def size_limits(gt: GroundTruth) -> tuple[int, int]:
    """(max expanded bytes, max entries) accepted for a zip submission against ``gt``.

    The largest valid submission stores every frame as an equirect float32 ``.npy``;
    allow 10 % more plus 64 MiB for poses, meta and notes.
    """
    frame_bytes = sum(t.frames * (t.height * t.width * 4 + NPY_HEADER_MAX) for t in gt.trajectories.values())
    return int(frame_bytes * 1.1) + (64 << 20), gt.frames + 4 * len(gt.trajectories) + 1000


BYTES_PER_PIXEL = 80
"""Scoring memory per worker thread and ground-truth pixel: the file's bytes and decoded
array (8), the ground truth (4), the metric workspace (46), the valid-pixel copies for the
medians (8), a cubemap's conversion and slack."""


def memory_bound(gt: GroundTruth, workers: int) -> int:
    """Upper bound (bytes) of the memory scoring a submission against ``gt`` allocates above
    the interpreter's baseline, whatever the submission holds: every read is capped first.

    ``workers * BYTES_PER_PIXEL * H * W`` for the frames in flight (H x W the largest ground
    truth), 4 KiB per allowed archive entry (zip directory, plan, per-frame results) and
    64 MiB for capped small files (meta.json, poses.txt), thread stacks and allocator slack.
    """
    hw = max(t.height * t.width for t in gt.trajectories.values())
    return workers * BYTES_PER_PIXEL * hw + 4096 * size_limits(gt)[1] + (64 << 20)


def check_values(p: np.ndarray) -> str | None:
    """Why a predicted depth array is refused (NaN, inf, zero or negative), or None."""
    lo, hi = p.min(), p.max()
    if lo > 0 and hi < np.inf:
        return None
    nan = int(np.count_nonzero(np.isnan(p)))
    inf = int(np.count_nonzero(np.isinf(p)))
    nonpos = int(np.count_nonzero(p <= 0))
    what = [f"{n} {w}" for n, w in ((nan, "NaN"), (inf, "inf"), (nonpos, "zero or negative")) if n]
    return f"{', '.join(what)} depth value(s); depth must be finite and > 0 everywhere"


def load_prediction(src: Source, ff: FrameFile, height: int, width: int) -> np.ndarray:
    """Predicted equirect range [H, W] float32 for one frame (cubemaps converted, nearest)."""
    shape = (6, height // 2, height // 2) if ff.layout == "cube" else (height, width)
    p = read_array(src, ff.rel, (shape,), frame_max_bytes(height, width))
    if reason := check_dtype(p.dtype):  # an EXR's pixel type is only known once read
        raise PanosuncgError(reason, src.display(ff.rel))
    if reason := check_values(p):
        raise PanosuncgError(reason, src.display(ff.rel))
    if ff.layout == "cube":
        try:
            import torch
        except ImportError:  # the scoring-only install scores equirect submissions
            raise PanosuncgError("cube-layout depth needs torch: pip install 'panosuncg[full]'",
                                 src.display(ff.rel)) from None

        from panosuncg.geometry import cube_to_equi

        t = torch.from_numpy(np.ascontiguousarray(p, dtype=np.float32))[None, :, None]
        p = cube_to_equi(t, height, width, mode="nearest")[0, 0].numpy()
    return np.ascontiguousarray(p, dtype=np.float32)


def _score_depth(src: Source, gt: GroundTruth, plan: Plan, opts: dict, workers: int, problems: Problems, progress: bool) -> dict | None:
    """Read, check and (while ``problems`` is empty) score every planned frame."""

    def one(ff: FrameFile):
        if problems.full:
            return None
        t = gt.trajectories[ff.key]
        try:
            p = load_prediction(src, ff, t.height, t.width)
            if problems:
                return None
            g = gt.read_depth(ff.key, ff.index)
        except PanosuncgError as exc:
            return exc
        return metrics.image_metrics(p, g, min_depth=opts["min_depth"], max_depth=opts["max_depth"], align=opts["align"], seam_cols=opts["seam_cols"])

    n = len(plan.frames)
    values = np.full((n, len(metrics.NAMES)), np.nan)
    ratios = np.full(n, np.nan)
    with ThreadPoolExecutor(max_workers=workers) as ex:
        results = ex.map(one, plan.frames)
        if progress:
            from tqdm import tqdm

            results = tqdm(results, total=n, desc="depth frames", unit="frame")
        for i, r in enumerate(results):
            if isinstance(r, PanosuncgError):
                problems.add(r.path or "", r.message)
            elif r is not None:
                values[i], ratios[i] = r
    if problems:
        return None

    scored = ~np.all(np.isnan(values), axis=1)
    groups: dict[str, dict[str, list[int]]] = {"scene": defaultdict(list), "trajectory": defaultdict(list)}
    for i, ff in enumerate(plan.frames):
        groups["trajectory"][ff.key].append(i)
        groups["scene"][ff.key.split("/")[0]].append(i)
    breakdown = {
        scope: {k: {"frames": int(scored[idx].sum()), "metrics": metrics.summarise_images(values[idx])} for k, idx in sorted(g.items())}
        for scope, g in groups.items()
    }
    return {
        "frames": n,
        "frames_scored": int(scored.sum()),
        "frames_without_valid_gt": int(n - scored.sum()),
        "metrics": metrics.summarise_images(values),
        "scale_ratio": metrics.ratio_spread(ratios) if opts["align"] == "median" else None,
        "per_scene": breakdown["scene"],
        "per_trajectory": breakdown["trajectory"],
    }


def _score_poses(gt: GroundTruth, plan: Plan, scale: bool, problems: Problems) -> dict:
    per_traj, all_t, all_r, all_ate = {}, [], [], []
    for key, P in plan.poses.items():
        try:
            Q = gt.read_poses(key)
        except PanosuncgError as exc:
            problems.add(exc.path or key, exc.message)
            continue
        try:
            s = pose.lsq_scale(P, Q) if scale else 1.0
            Ps = pose.scale_positions(P, s)
            rt, rr = pose.rpe(Ps, Q) if len(P) > 1 else (np.zeros(0), np.zeros(0))
            ate = pose.ate_errors(P, Q)
        except (np.linalg.LinAlgError, ValueError) as exc:
            problems.add(key, f"poses cannot be aligned ({exc})")
            continue
        all_t.append(rt)
        all_r.append(rr)
        all_ate.append(ate)
        per_traj[key] = {"pairs": len(rt), "scale": s, "metrics": _pose_metrics(rt, rr, ate)}
    problems.raise_if_any("poses unusable")
    rt, rr, ate = (np.concatenate(x) for x in (all_t, all_r, all_ate))
    return {"pairs": int(rt.size), "metrics": _pose_metrics(rt, rr, ate), "per_trajectory": per_traj}


def _pose_metrics(rt: np.ndarray, rr: np.ndarray, ate: np.ndarray) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for name, x in (("rpe_t", rt), ("rpe_r", rr)):
        st = pose.stats(x) if x.size else {"mean": None, "rmse": None, "median": None}
        out |= {name: st["mean"], f"{name}_rmse": st["rmse"], f"{name}_median": st["median"]}
    st = pose.stats(ate)
    return out | {"ate": st["rmse"], "ate_mean": st["mean"], "ate_median": st["median"]}


def score(
    submission: str | os.PathLike,
    gt_root: str | os.PathLike,
    split: str = "test",
    *,
    align: str = "auto",
    min_depth: float = 1e-3,
    max_depth: float = 10.0,
    seam_cols: int = 8,
    workers: int | None = None,
    max_problems: int = MAX_PROBLEMS,
    progress: bool = False,
) -> Report:
    """Validate a submission (directory or ``.zip``) and score it against a dataset split.

    Args:
        submission: SPEC section 6 layout. gt_root: a built dataset (SPEC section 5).
        split: which split's scenes the submission covers.
        align: ``"median"``, ``"none"``, or ``"auto"`` (median for ``depth_scale:
            relative``, none for ``metric``).
        min_depth, max_depth: valid ground truth is ``min_depth < gt <= max_depth``
            (metres); predictions are clamped to ``[min_depth, max_depth]`` after alignment.
        seam_cols: columns on each side of the image counted for ``seam_abs_rel``.
        workers: reader threads (default: the number of CPUs).
        max_problems: how many problems a rejection lists at most.
    Returns:
        The :class:`Report`.
    Raises:
        PanosuncgError: the submission is invalid (message lists every problem found,
            one ``path: message`` per line) or the ground truth is unusable.
    """
    if align not in ("auto", "median", "none"):
        raise PanosuncgError(f"align must be 'auto', 'median' or 'none', got {align!r}")
    if not (0 <= min_depth < max_depth and math.isfinite(max_depth)):
        raise PanosuncgError(f"need 0 <= min_depth < max_depth < inf, got {min_depth} and {max_depth}")
    if seam_cols < 1:
        raise PanosuncgError(f"seam_cols must be >= 1, got {seam_cols}")
    gt = load_ground_truth(gt_root, split)
    max_bytes, max_entries = size_limits(gt)
    problems = Problems(limit=max_problems)
    with open_submission(submission, max_bytes=max_bytes, max_entries=max_entries) as src:
        plan = validate_submission(src, gt, problems)
        relative = plan.meta is None or plan.meta.depth_scale == "relative"
        opts = {
            "align": ("median" if relative else "none") if align == "auto" else align,
            "min_depth": float(min_depth),
            "max_depth": float(max_depth),
            "seam_cols": int(seam_cols),
            "pose_scale": "lsq" if relative else "none",
        }
        depth = _score_depth(src, gt, plan, opts, workers or os.cpu_count() or 1, problems, progress) if plan.frames else None
        problems.raise_if_any()
        assert plan.meta is not None  # a missing or invalid meta.json is a problem
        poses = _score_poses(gt, plan, relative, problems) if plan.poses else None
        kind = src.kind
    return Report(
        method=plan.meta.method,
        meta=plan.meta.model_dump(),
        submission={
            "path": str(Path(submission)),
            "format": kind,
            "depth": depth is not None,
            "poses": poses is not None,
            "ignored_files": plan.ignored,
        },
        dataset={
            "root": str(Path(gt_root)),
            "split": split,
            "manifest_sha256": gt.manifest_sha256,
            "trajectories": len(gt.trajectories),
            "frames": gt.frames,
        },
        options=opts,
        depth=depth,
        pose=poses,
    )
