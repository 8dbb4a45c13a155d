"""A small self-contained HTML page for a score report.

The default page is safe to publish: the report's aggregate tables and a few of the
submission's own predictions (the first frame of each trajectory, picked without
looking at the ground truth, coloured on their own scale, not aligned). It shows no
image of the ground truth or of the error against it: a colour-mapped ground-truth
or error map can be inverted back to the test depth, and a submitter who predicts
chosen frames badly would choose which frames a "worst frames" panel shows.

``private=True`` adds the worst frames by AbsRel with their ground-truth and
|AbsRel| maps, for the dataset owner's own use; that page gives test ground truth away
and says so at the top. Images are embedded as base64 PNGs (one file).
"""

from __future__ import annotations

import base64
import html
import io
import os
import re
from pathlib import Path

import numpy as np

from panosuncg.fileio import read_depth_exr, write_text
from panosuncg.scoring.gt import load_ground_truth
from panosuncg.scoring.metrics import NAMES, image_metrics
from panosuncg.scoring.report import Report
from panosuncg.scoring.scoring import load_prediction, size_limits
from panosuncg.scoring.submission import open_submission
from panosuncg.scoring.validate import FrameFile

_FRAME = re.compile(r"(?P<key>[^/]+/[^/]+)/depth/(?P<index>[0-9]{6})\.(npy|exr)")  # full match, ASCII digits
PRIVATE_BANNER = ("PRIVATE: this page shows ground-truth depth and error maps of the test set. "
                  "They give the ground truth away; do not publish or share it with submitters.")


def _layout(src, rel: str) -> str:
    """``"cube"`` for a [6, w, w] prediction, else ``"equi"`` (from the array header)."""
    from panosuncg.scoring.submission import read_header

    return "cube" if len(read_header(src, rel).shape) == 3 else "equi"


def _png_b64(rgb: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _colour(x: np.ndarray, vmax: float, cmap: str) -> np.ndarray:
    import matplotlib

    return (matplotlib.colormaps[cmap](np.clip(x / vmax, 0, 1))[..., :3] * 255).astype(np.uint8)


def worst_frames(report: Report, submission: str | os.PathLike, gt_root: str | os.PathLike, count: int = 6) -> list[dict]:
    """The ``count`` frames with the highest AbsRel, with their images.

    Returns:
        ``[{"key", "index", "abs_rel", "pred" [H, W], "gt" [H, W], "err" [H, W]}, ...]``,
        worst first; ``pred`` is median-aligned when the report used median alignment.
    """
    opts = report.options
    gt = load_ground_truth(gt_root, report.dataset["split"])
    max_bytes, max_entries = size_limits(gt)
    scored = []
    with open_submission(submission, max_bytes=max_bytes, max_entries=max_entries) as src:
        for rel in sorted(src.files):
            m = _FRAME.fullmatch(rel)
            if not m or m["key"] not in gt.trajectories:
                continue
            t = gt.trajectories[m["key"]]
            g = read_depth_exr(Path(gt_root) / m["key"] / "depth" / f"{m['index']}.exr")
            p = load_prediction(src, FrameFile(m["key"], int(m["index"]), rel, _layout(src, rel)), t.height, t.width)
            values, ratio = image_metrics(p, g, min_depth=opts["min_depth"], max_depth=opts["max_depth"], align=opts["align"])
            scored.append((float(values[NAMES.index("abs_rel")]), m["key"], int(m["index"]), ratio))
    scored = [s for s in scored if np.isfinite(s[0])]
    scored.sort(key=lambda s: -s[0])
    out = []
    with open_submission(submission, max_bytes=max_bytes, max_entries=max_entries) as src:
        for abs_rel, key, index, ratio in scored[:count]:
            t = gt.trajectories[key]
            rel = next(r for r in (f"{key}/depth/{index:06d}.npy", f"{key}/depth/{index:06d}.exr") if r in src.files)
            p = load_prediction(src, FrameFile(key, index, rel, _layout(src, rel)), t.height, t.width)
            g = read_depth_exr(Path(gt_root) / key / "depth" / f"{index:06d}.exr")
            if opts["align"] == "median":
                p = p * np.float32(ratio)
            p = np.clip(p, opts["min_depth"], opts["max_depth"])
            valid = (g > opts["min_depth"]) & (g <= opts["max_depth"])
            err = np.where(valid, np.abs(p - g) / np.where(valid, g, 1), 0)
            out.append({"key": key, "index": index, "abs_rel": abs_rel, "pred": p, "gt": g, "err": err})
    return out


def first_frames(report: Report, submission: str | os.PathLike, gt_root: str | os.PathLike, count: int = 6) -> list[dict]:
    """The submission's own predictions of frame 0 of the first ``count`` trajectories.

    Returns:
        ``[{"key", "index", "pred" [H, W] as submitted (cubemaps as equirect)}, ...]``;
        nothing here depends on the ground truth's pixels.
    """
    gt = load_ground_truth(gt_root, report.dataset["split"])
    max_bytes, max_entries = size_limits(gt)
    out = []
    with open_submission(submission, max_bytes=max_bytes, max_entries=max_entries) as src:
        for key, t in gt.trajectories.items():
            if len(out) == count:
                break
            rel = next((r for r in (f"{key}/depth/000000.npy", f"{key}/depth/000000.exr") if r in src.files), None)
            if rel is not None:
                p = load_prediction(src, FrameFile(key, 0, rel, _layout(src, rel)), t.height, t.width)
                out.append({"key": key, "index": 0, "pred": p})
    return out


def write_html(report: Report, out: str | os.PathLike, submission: str | os.PathLike | None = None,
               gt_root: str | os.PathLike | None = None, worst: int = 6, *, private: bool = False) -> Path:
    """Write ``out`` (.html): the report's Markdown tables as HTML and, when the submission
    and dataset are given and the report has depth, images of up to ``worst`` frames.

    Args:
        private: False (default, publishable): the submission's own predictions only.
            True: the worst frames with ground truth and |AbsRel| maps, under a banner
            saying the page gives the test ground truth away.
    """
    md = report.to_markdown()
    body = [f"<h1>{html.escape(report.method)}</h1>", _markdown_tables_to_html(md)]
    if private:
        body.insert(0, f'<p style="background:#c00;color:#fff;padding:1em;font-weight:bold">{html.escape(PRIVATE_BANNER)}</p>')
    if submission is not None and gt_root is not None and report.depth and private:
        frames = worst_frames(report, submission, gt_root, worst)
        body.append(f"<h2>Worst {len(frames)} frames by AbsRel (private)</h2>")
        body.append("<table><tr><th>frame</th><th>AbsRel</th><th>prediction (aligned)</th><th>ground truth</th><th>|p - g| / g (0..0.5)</th></tr>")
        for f in frames:
            vmax = float(np.percentile(f["gt"][f["gt"] > 0], 99)) if (f["gt"] > 0).any() else 1.0
            imgs = [_colour(f["pred"], vmax, "turbo"), _colour(f["gt"], vmax, "turbo"), _colour(f["err"], 0.5, "magma")]
            cells = "".join(f'<td><img src="data:image/png;base64,{_png_b64(i)}"></td>' for i in imgs)
            body.append(f"<tr><td>{html.escape(f['key'])}/{f['index']:06d}</td><td>{f['abs_rel']:.3f}</td>{cells}</tr>")
        body.append("</table>")
    elif submission is not None and gt_root is not None and report.depth:
        frames = first_frames(report, submission, gt_root, worst)
        body.append(f"<h2>The submission's predictions: frame 0 of {len(frames)} trajectories</h2>")
        body.append("<table><tr><th>frame</th><th>prediction (as submitted, own colour scale)</th></tr>")
        for f in frames:
            vmax = float(np.percentile(f["pred"], 99)) or 1.0
            img = _png_b64(_colour(f["pred"], vmax, "turbo"))
            body.append(f'<tr><td>{html.escape(f["key"])}/{f["index"]:06d}</td><td><img src="data:image/png;base64,{img}"></td></tr>')
        body.append("</table>")
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>panosuncg score report</title>"
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}"
        "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}img{width:256px;image-rendering:pixelated}</style>"
        "</head><body>" + "\n".join(body) + "</body></html>\n"
    )
    out = Path(out)
    write_text(out, page)
    return out


_CELL = re.compile(r"((?:\\.|[^|\\])*)\|")  # a table cell up to an unescaped "|"
_ESCAPED = re.compile(r"\\(.)")


def _md_text(s: str) -> str:
    """Markdown inline text (as :func:`panosuncg.scoring.report.md_escape` writes it) -> HTML text."""
    return html.escape(_ESCAPED.sub(r"\1", s))


def _markdown_tables_to_html(md: str) -> str:
    """Render the report's Markdown (headings, paragraphs, pipe tables) as plain HTML."""
    parts, table = [], []

    def flush() -> None:
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= set("-: ")]
            cells = [[_md_text(c.strip().strip("*")) for c in _CELL.findall(r.strip().removeprefix("|"))] for r in rows]
            head = "".join(f"<th>{c}</th>" for c in cells[0])
            rest = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in cells[1:])
            parts.append(f"<table><tr>{head}</tr>{rest}</table>")
            table.clear()

    for line in md.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            parts.append(f"<h{level + 1}>{_md_text(line.lstrip('#').strip())}</h{level + 1}>")
        elif line.strip():
            parts.append(f"<p>{_md_text(line)}</p>")
    flush()
    return "\n".join(parts)
