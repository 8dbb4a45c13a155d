"""Depth metrics of SPEC section 6 (the paper's Table 1) plus named extras, per image.

For one image with ground truth g and prediction p (range depth, metres):

1. valid pixels: ``min_depth < g <= max_depth``, from the ground truth only;
2. ``align="median"``: p *= median(g[valid]) / median(p[valid]) (the ratio is
   returned for every image, whatever ``align`` is, as ``scale_ratio``);
3. p is clamped to ``[min_depth, max_depth]``;
4. over the valid pixels, with e = p - g and d = ln p - ln g (natural log):
   ``abs_rel`` = mean(|e| / g), ``sq_rel`` = mean(e^2 / g), ``rmse`` = sqrt(mean(e^2)),
   ``rmse_log`` = sqrt(mean(d^2)), ``delta1..3`` = mean(max(p/g, g/p) < 1.25^k).

Extras, under their own names: ``log10`` = mean(|log10 p - log10 g|);
``silog`` = 100 * sqrt(mean(d^2) - mean(d)^2) (scale-invariant log error, lambda = 1);
``delta_1.05``, ``delta_1.10`` (same ratio test at 1.05 and 1.10); ``seam_abs_rel`` =
AbsRel over the valid pixels within ``seam_cols`` columns of the left and right
borders (the longitude seam); and ``<name>_wcos`` for every metric above: the same
per-image means weighted by cos(latitude) of each pixel's row (solid angle), with
the same alignment. A benchmark value is the mean of the per-image values over
images (images without valid pixels are counted but not averaged).

Implementation: every per-pixel term is computed once over the full [H, W] image
(invalid pixels set to p = g = 1, which makes every term 0), reduced to row sums,
and the row sums give the plain mean (sum / count) and the cos(latitude)-weighted
mean (row weights dotted with the row sums) together.
"""

from __future__ import annotations

import functools
import math
import threading
from types import SimpleNamespace

import numpy as np

TABLE1 = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3")
EXTRAS = ("log10", "silog", "delta_1.05", "delta_1.10", "seam_abs_rel")
BASE = TABLE1 + EXTRAS
NAMES = BASE + tuple(f"{n}_wcos" for n in BASE)
"""Per-image metric names, in the order of :func:`image_metrics`' output."""

DELTA_THRESHOLDS = (1.05, 1.10, 1.25, 1.25**2, 1.25**3)
LN10 = math.log(10.0)


def higher_is_better(name: str) -> bool:
    """Whether a larger value of metric ``name`` is better (the delta accuracies)."""
    return name.startswith("delta")


@functools.cache
def _row_weights(height: int, width: int) -> np.ndarray:
    """cos(latitude) of each row's pixel centres, [H] float64 (SPEC section 1's lat).

    A column of an [H, W] array, as the torch-computed weights were: BLAS sums a strided
    vector in another order than a contiguous one, and the reported scores stay bitwise.
    """
    v = np.arange(height, dtype=np.float64)
    lat = math.pi * (v + 0.5) / height - math.pi / 2
    return np.ascontiguousarray(np.broadcast_to(np.cos(lat)[:, None], (height, width)))[:, 0]


def image_metrics(
    pred: np.ndarray,
    gt: np.ndarray,
    *,
    min_depth: float = 1e-3,
    max_depth: float = 10.0,
    align: str = "median",
    seam_cols: int = 8,
) -> tuple[np.ndarray, float]:
    """All depth metrics of one equirect image.

    Args:
        pred: [H, W] float32 predicted range, finite and > 0 (validated upstream).
        gt: [H, W] float32 ground-truth range (0 or out-of-range = no depth).
        align: ``"median"`` or ``"none"``.
        seam_cols: columns on each side counted as the longitude seam.
    Returns:
        ``(values, scale_ratio)``: float64 [len(NAMES)] in :data:`NAMES` order (all NaN
        when no pixel is valid; the seam entries NaN when no seam pixel is valid), and
        median(g) / median(p) over the valid pixels.
    """
    h, w = gt.shape
    ws = _WORKSPACE.get(h, w)
    valid = np.greater(gt, min_depth, out=ws.valid)
    valid &= gt <= max_depth
    n_row = np.count_nonzero(valid, axis=1)
    n = int(n_row.sum())
    if n == 0:
        return np.full(len(NAMES), np.nan), math.nan
    ratio = _median(gt[valid]) / _median(pred[valid])
    p, g, invalid = ws.p, ws.g, np.logical_not(valid, out=ws.hit)
    # Scale and clamp in float64: a ratio near 1e39 (a prediction of 1e-39) overflows float32.
    np.multiply(pred, ratio if align == "median" else 1.0, out=ws.p64, dtype=np.float64)
    np.clip(ws.p64, min_depth, max_depth, out=ws.p64)
    np.copyto(p, ws.p64, casting="same_kind")
    np.copyto(p, np.float32(1.0), where=invalid)
    np.copyto(g, gt)
    np.copyto(g, np.float32(1.0), where=invalid)

    terms = ws.terms  # |e|/g, e^2/g, e^2, d^2, d, |d|
    e = np.subtract(p, g, out=terms[2])
    np.abs(e, out=terms[0])
    terms[0] /= g
    np.square(e, out=terms[2])
    np.divide(terms[2], g, out=terms[1])
    r = np.divide(p, g, out=ws.r)
    d = np.log(r, out=terms[4])  # ln p - ln g, as ln(p / g)
    np.square(d, out=terms[3])
    np.abs(d, out=terms[5])
    thr = np.maximum(r, np.divide(g, p, out=p), out=r)  # max(p/g, g/p); p is not needed after this
    row = np.empty((6 + len(DELTA_THRESHOLDS), h))
    row[:6] = terms.sum(axis=2)
    inv_row = w - n_row
    hit = ws.hit  # the buffer of `invalid`, which is not needed any more
    for k, t in enumerate(DELTA_THRESHOLDS):
        np.less(thr, np.float32(t), out=hit)
        row[6 + k] = hit.view(np.uint8).sum(axis=1, dtype=np.int32) - inv_row  # invalid pixels have ratio 1

    k = max(1, min(seam_cols, w // 4))
    seam_sum = terms[0, :, :k].sum(axis=1, dtype=np.float64) + terms[0, :, -k:].sum(axis=1, dtype=np.float64)
    seam_n = np.count_nonzero(valid[:, :k], axis=1) + np.count_nonzero(valid[:, -k:], axis=1)

    wr = _row_weights(h, w)
    plain = _summarise(row.sum(axis=1) / n, seam_sum.sum(), seam_n.sum())
    weighted = _summarise(row @ wr / float(n_row @ wr), seam_sum @ wr, float(seam_n @ wr))
    return np.concatenate([plain, weighted]), ratio


class _Workspace(threading.local):
    """Per-thread scratch arrays, reused across images of one size (fresh multi-MB
    temporaries per image are mmap'd and page-fault on first touch)."""

    def get(self, h: int, w: int) -> SimpleNamespace:
        if getattr(self, "shape", None) != (h, w):
            f32 = functools.partial(np.empty, dtype=np.float32)
            b = functools.partial(np.empty, dtype=np.bool_)
            self.arrays = SimpleNamespace(valid=b((h, w)), hit=b((h, w)), p=f32((h, w)), g=f32((h, w)), r=f32((h, w)),
                                          terms=f32((6, h, w)), p64=np.empty((h, w)))
            self.shape = (h, w)
        return self.arrays


_WORKSPACE = _Workspace()


def _median(x: np.ndarray) -> float:
    """numpy's median (mean of the two middle values for even sizes) of finite ``x``, in place.

    ``np.median`` partitions at an extra index to detect NaN, which costs 5-8x more;
    the inputs here are finite by construction.
    """
    k = x.size // 2
    if x.dtype == np.float32 and x.size and x.min() > 0:
        x.view(np.int32).partition(k)  # positive floats sort like their bit patterns: 2x faster
    else:
        x.partition(k)
    return float(x[k]) if x.size % 2 else (float(x[k]) + float(x[:k].max())) / 2


def _summarise(m: np.ndarray, seam_sum: float, seam_n: float) -> np.ndarray:
    """Row-sum means [abs_rel, sq_rel, e^2, d^2, d, |d|, deltas...] -> values in BASE order."""
    silog = 100.0 * math.sqrt(max(m[3] - m[4] ** 2, 0.0))
    seam = seam_sum / seam_n if seam_n > 0 else math.nan
    return np.array(
        [m[0], m[1], math.sqrt(m[2]), math.sqrt(m[3]), m[8], m[9], m[10], m[5] / LN10, silog, m[6], m[7], seam]
    )


def summarise_images(values: np.ndarray) -> dict[str, float | None]:
    """Mean over images of per-image values [N, len(NAMES)], skipping NaN (no valid pixels)."""
    counts = np.count_nonzero(~np.isnan(values), axis=0)
    sums = np.nansum(values, axis=0)
    return {n: (float(s / c) if c else None) for n, s, c in zip(NAMES, sums, counts, strict=True)}


def ratio_spread(ratios: np.ndarray) -> dict[str, float] | None:
    """min / median / max / std (population) of per-image median-scaling ratios, NaN skipped."""
    r = ratios[~np.isnan(ratios)]
    if r.size == 0:
        return None
    return {"min": float(r.min()), "median": float(np.median(r)), "max": float(r.max()), "std": float(r.std())}
