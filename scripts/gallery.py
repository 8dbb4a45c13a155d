"""Regenerate README's pictures from the current scene generator.

Builds a small dataset of ``--houses`` random houses (one trajectory each) with
``panosuncg build``, then writes

- ``docs/gallery.png``: the contact sheet of one trajectory (``panosuncg preview``),
- ``docs/gallery_map.png``: its top-down map,
- ``docs/gallery_houses.jpg``: one frame of every house, RGB beside range depth.

Usage (about 10 min on 2 cores at the default size)::

    python scripts/gallery.py --out /tmp/gallery_build [--houses 12] [--height 256] [--seed 2026]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from panosuncg.fileio import read_depth_exr, read_json, read_png
from panosuncg.preview import colorize_depth

DOCS = Path(__file__).resolve().parent.parent / "docs"

CONFIG = """\
name = "gallery"
[scenes]
preset = "apartment"
count = {houses}
seed = {seed}
[splits]
train = 0
val = 0
test = {houses}
[trajectories]
count = 1
params = {{ frames = {frames} }}
[render]
height = {height}
spp = 4
"""


def panosuncg(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "panosuncg", *args], check=True)


def houses_sheet(root: Path, out: Path, depth_max: float = 10.0) -> None:
    """One row per house (its trajectory's middle frame): RGB | range depth (0-10 m, turbo)."""
    manifest = read_json(root / "dataset.json")
    rows = []
    for key in sorted(manifest["trajectories"]):
        base = root / key
        frames = sorted(p.stem for p in (base / "rgb").glob("*.png"))
        f = frames[len(frames) // 2]
        rgb = read_png(base / "rgb" / f"{f}.png")[..., :3]
        depth = colorize_depth(read_depth_exr(base / "depth" / f"{f}.exr"), vmax=depth_max)
        rows.append(np.concatenate([rgb, np.full((rgb.shape[0], 4, 3), 255, np.uint8), depth], axis=1))
    # two columns of houses
    half = (len(rows) + 1) // 2
    left, right = rows[:half], rows[half:]
    right += [np.full_like(rows[0], 255)] * (half - len(right))
    pad = lambda r: np.concatenate([r, np.full((4, r.shape[1], 3), 255, np.uint8)], axis=0)  # noqa: E731
    col = lambda rs: np.concatenate([pad(r) for r in rs], axis=0)  # noqa: E731
    sheet = np.concatenate([col(left), np.full((col(left).shape[0], 8, 3), 255, np.uint8), col(right)], axis=1)
    from PIL import Image

    Image.fromarray(sheet).save(out, quality=85, optimize=True)  # JPEG: a 2k x 1.5k photo sheet


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="build folder (replaced)")
    ap.add_argument("--houses", type=int, default=12)
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--seed", type=int, default=2026)
    a = ap.parse_args()
    if a.out.exists():
        shutil.rmtree(a.out)
    cfg = a.out.with_suffix(".toml")
    cfg.write_text(CONFIG.format(houses=a.houses, seed=a.seed, height=a.height, frames=a.frames))
    panosuncg("build", str(cfg), "--out", str(a.out))
    scene, traj = sorted(read_json(a.out / "dataset.json")["trajectories"])[0].split("/")
    panosuncg("preview", str(a.out), "--scene", scene, "--traj", traj, "--frames", "4", "--out", str(DOCS / "gallery.png"))
    houses_sheet(a.out, DOCS / "gallery_houses.jpg")
    print(f"wrote {DOCS / 'gallery.png'}, {DOCS / 'gallery_map.png'} and {DOCS / 'gallery_houses.jpg'}")


if __name__ == "__main__":
    main()
