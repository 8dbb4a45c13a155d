"""Throughput of PanoSequenceDataset (snippets/s through a DataLoader) and of `panosuncg check`.

Usage:
    .venv/bin/python bench/bench_data.py [--dataset DIR] [--height 256] [--frames 12] [--workers 0 2] [--epochs 2]

Without ``--dataset`` it renders a test-kit dataset (panosuncg.testing.write_tiny_dataset: 3 box
rooms, 4 trajectories, PNG + EXR frames as the builder writes them) of ``--height`` into
a temporary directory. Each configuration reads every snippet of the train and val
splits (batch 4, shuffled) for ``--epochs`` timed epochs after a warm-up epoch that
starts the persistent workers and fills any cache. torch runs single-threaded, as in
DataLoader workers.
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import torch
from record import write_record  # bench/record.py (scripts run from bench/ on sys.path)


def _throughput(ds, workers: int, epochs: int) -> float:
    """Snippets per second over ``epochs`` timed epochs, after one warm-up epoch that
    starts the (persistent) workers and fills any cache."""
    loader = torch.utils.data.DataLoader(ds, batch_size=4, num_workers=workers, shuffle=True,
                                         persistent_workers=workers > 0,
                                         generator=torch.Generator().manual_seed(0))
    for _ in loader:
        pass
    t = time.perf_counter()
    for _ in range(epochs):
        for _ in loader:
            pass
    return epochs * len(ds) / (time.perf_counter() - t)


def main() -> None:
    from panosuncg.dataset import PanoSequenceDataset
    from panosuncg.dataset.check import check_dataset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", type=Path, default=None)
    ap.add_argument("--height", type=int, default=256, help="native height of the rendered dataset")
    ap.add_argument("--frames", type=int, default=12, help="frames per trajectory of the rendered dataset")
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 2])
    ap.add_argument("--epochs", type=int, default=2, help="timed epochs per configuration")
    ap.add_argument("--name", default=None, help="record name (default data_reader)")
    ap.add_argument("--json", default=None, help="record path (default bench/results/NAME.MACHINE.json)")
    args = ap.parse_args()
    # DataLoader workers run torch single-threaded; do the same in the main process, where
    # OpenMP barriers on this shared 2-core machine cost more than tiny tensor ops
    torch.set_num_threads(1)
    tmp = tempfile.TemporaryDirectory()
    root = args.dataset
    if root is None:
        from panosuncg.testing import write_tiny_dataset

        root = Path(tmp.name) / "ds"
        t = time.perf_counter()
        write_tiny_dataset(root, height=args.height, frames=args.frames)
        print(f"rendered fixture dataset {args.height}x{2 * args.height}, {args.frames} frames/trajectory "
              f"in {time.perf_counter() - t:.1f} s")
    native = PanoSequenceDataset(root, "train")._trajs[0].height
    half = native // 2
    configs = [
        ("equirect native", dict()),
        (f"equirect {half}x{2 * half}", dict(height=half)),
        (f"cube w={half // 2} (from {half}x{2 * half})", dict(height=half, mode="cube")),
        (f"equirect {half}x{2 * half} + normal, semantic", dict(height=half, modalities=("normal", "semantic"))),
        (f"equirect {half}x{2 * half}, memory cache", dict(height=half, cache=True)),
        (f"equirect {half}x{2 * half}, disk cache", dict(height=half, cache=Path(tmp.name) / "cache")),
    ]
    print("| configuration | workers | snippets/s | RGB frames/s |")
    print("|---|---|---|---|")
    rows = []
    for name, kw in configs:
        for workers in args.workers:
            if kw.get("cache") is True and workers:
                continue  # a memory cache lives in each worker process, so it only helps with workers=0
            ds = torch.utils.data.ConcatDataset([PanoSequenceDataset(root, s, **kw) for s in ("train", "val")])
            rate = _throughput(ds, workers, args.epochs)
            rows.append({"configuration": name, "workers": workers, "snippets_per_s": rate})
            print(f"| {name} | {workers} | {rate:.1f} | {3 * rate:.1f} |")
    t = time.perf_counter()
    report = check_dataset(root)
    dt = time.perf_counter() - t
    frames = report.summary["frames"]
    print(f"\ncheck_dataset: {frames} frames, {report.summary['geometry']['pairs']} geometric pairs, "
          f"{dt:.1f} s ({frames / dt:.1f} frames/s), ok={report.ok}, "
          f"ratio median {report.summary['geometry']['ratio_median']:.2f}")
    figures = {re.sub(r"[^a-z0-9]+", "_", f"{r['configuration']} w{r['workers']}".lower()).strip("_") + "_snippets_per_s":
               (r["snippets_per_s"], "snippets/s") for r in rows}
    write_record(
        args.name or "data_reader", path=args.json, parameters=vars(args) | {"native_height": native},
        what="`PanoSequenceDataset` snippets per second through a DataLoader (3-frame snippets, batch 4) and the "
             "time of `check_dataset`",
        figures=figures | {"check_dataset_s": (dt, "s")}, data={"rows": rows, "check": report.summary})


if __name__ == "__main__":
    main()
