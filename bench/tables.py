"""README's performance tables and bench/RESULTS.md's tables, from the committed records only.

    PYTHONPATH=$PWD .venv/bin/python bench/tables.py [--records bench/results] [--check]

Every number comes from a record in ``bench/results/`` (``bench/record.py``): one row per
figure, one number per cell, the machine named once above each table. A table lives between
``<!-- bench:table:NAME:begin -->`` and ``<!-- bench:table:NAME:end -->`` in a Markdown file;
this script rewrites what is between the markers (``--check``: only says which tables differ,
exit 1; ``tests/test_bench_records.py`` runs it). As ``experiments/tables.py`` does for the
paper's tables, it reads records and never measures.

A table is either ``rows`` of ``(record, figure, label, target)`` (all records of one
machine), or ``columns`` of ``(header, record)`` with ``rows`` of ``(figure, label)``; the
records it comes from are linked below it.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from record import RESULTS, ROOT, Record, load_records

ZEN3 = "amd-epyc-zen-3-2c-avx2"
EPYC = "amd-epyc-2c-avx2"

TABLES: dict[str, dict] = {
    "readme-render": {"rows": [
        (f"render_apartment_512.{ZEN3}", "pipelined_frame_s",
         "complete 512x1024 frame, default quality, as `render`/`build` run it (`apartment`)", "< 1 s"),
        (f"render_apartment_512.{ZEN3}", "peak_rss_mib", "peak memory of a render process", "bounded"),
        (f"blender_apartment_1000_rr8.{ZEN3}", "speedup", "Blender Cycles time / ours, equal samples, no roulette", "10x"),
        (f"blender_apartment_1000_rr8.{ZEN3}", "speedup_equal_noise", "Blender Cycles time / ours, equal noise", ""),
        (f"build_small.{ZEN3}", "build_s", "`panosuncg build small` (960 frames at 128x256, 8 spp)", ""),
    ]},
    "readme-scenes": {"rows": [
        (f"scenes_apartment.{EPYC}", "generation_cpu_mean_s", "generate a furnished home (`apartment`), CPU mean", "< 2 s"),
        (f"scenes_apartment.{EPYC}", "generation_cpu_max_s", "the same, slowest of 100 homes", "< 2 s"),
        (f"import_1m.{EPYC}", "wall_s", "`scene import` of a 1M-triangle scan, wall time", "< 10 s"),
        (f"import_1m.{EPYC}", "peak_rss_mib", "the same, peak memory", "< 2048 MiB"),
        (f"train_speed_full.{EPYC}", "cube_channels_last_cpu_s_per_step",
         "one training step of `full` (64x128, batch 4, one thread), CPU time", ""),
    ]},
    "render-frame": {"rows": [
        (f"render_apartment_512.{ZEN3}", "pipelined_frame_s", "complete frame as `render`/`build` run it", "< 1 s"),
        (f"render_apartment_512.{ZEN3}", "pipelined_frame_cpu_s", "CPU time per frame, pipelined", ""),
        (f"render_apartment_512.{ZEN3}", "bare_mi_render_s", "bare 1-spp `mi.render`, traced", ""),
        (f"render_apartment_512.{ZEN3}", "bare_frozen_mi_render_s", "bare 1-spp `mi.render`, frozen", ""),
        (f"render_apartment_512.{ZEN3}", "guides_s", "denoiser guides (3 fixed rays per pixel)", ""),
        (f"render_apartment_512.{ZEN3}", "geometry_s", "geometry passes (depth, normal, labels)", ""),
        (f"render_apartment_512.{ZEN3}", "peak_rss_mib", "peak resident memory", "bounded"),
    ]},
    "render-cycles": {
        "columns": [("no roulette", f"blender_apartment_1000_rr8.{ZEN3}"),
                    ("each its own roulette", f"blender_apartment_1000_rr1.{ZEN3}")],
        "rows": [("mitsuba_s", "ours (median of 6)"), ("cycles_s", "Blender Cycles 5.0.1 (median of 2)"),
                 ("speedup", "ratio at equal samples (target 10x)"), ("speedup_equal_noise", "ratio at equal noise")]},
    "build-small": {"rows": [
        (f"build_small.{ZEN3}", "build_s", "`panosuncg build small`, wall time", ""),
        (f"build_small.{ZEN3}", "frames_per_s", "throughput", ""),
        (f"build_small.{ZEN3}", "peak_worker_rss_mib", "peak worker memory", ""),
    ]},
    "scenes": {
        "columns": [("`apartment` 0-99", f"scenes_apartment.{EPYC}"),
                    ("`panosuncg` build", f"scenes_panosuncg_build.{EPYC}"),
                    ("`apartment` 0-99 at f75e08d", f"scenes_apartment_f75e08d.{EPYC}")],
        "rows": [("rooms_mean", "rooms per home, mean"), ("floor_area_mean_m2", "free floor, mean"),
                 ("objects_per_room", "furnishing objects per room"), ("triangles_mean", "triangles per home, mean"),
                 ("generation_cpu_mean_s", "generation CPU time, mean (target < 2 s)"),
                 ("generation_cpu_max_s", "generation CPU time, max"),
                 ("depth_median_m", "range depth along trajectories, median"), ("depth_p95_m", "range depth, p95"),
                 ("depth_max_m", "range depth, max")]},
    "import": {"rows": [
        (f"import_1m.{EPYC}", "wall_s", "1M-triangle scan, wall time", "< 10 s"),
        (f"import_1m.{EPYC}", "cpu_s", "CPU time", "< 10 s"),
        (f"import_1m.{EPYC}", "peak_rss_mib", "peak memory", "< 2048 MiB"),
    ]},
    "exposure": {"rows": [
        (f"exposure_apartment.{EPYC}", "mean_level_p50", "mean 8-bit level of a frame, median over frames", "60-190"),
        (f"exposure_apartment.{EPYC}", "frames_mean_outside_60_190", "frames with a mean outside 60-190", "0"),
        (f"exposure_apartment.{EPYC}", "clipped_surfaces_share_mean", "share of clipped pixels on surfaces, mean", ""),
        (f"exposure_apartment.{EPYC}", "dark_share_mean", "share of dark pixels, mean", ""),
    ]},
    "score-memory": {"rows": [
        ("score_memory.unknown-not-recorded-2c", "valid_peak_mib", "valid submission", ""),
        ("score_memory.unknown-not-recorded-2c", "multipart_exr_8192_peak_mib", "multi-part EXR with an 8192² part", ""),
        ("score_memory.unknown-not-recorded-2c", "zip_poses_63MiB_peak_mib", "zip with a 63 MiB poses.txt", ""),
        ("score_memory.unknown-not-recorded-2c", "meta_json_50MB_peak_mib", "50 MB meta.json", ""),
        ("score_memory.unknown-not-recorded-2c", "bound_above_baseline_mib", "stated bound above the import baseline", ""),
    ]},
    "train-speed": {"rows": [
        (f"train_speed_full.{EPYC}", "cube_nchw_cpu_s_per_step", "cubemap `full`, NCHW, CPU time", ""),
        (f"train_speed_full.{EPYC}", "cube_channels_last_cpu_s_per_step", "cubemap `full`, channels-last (the default), CPU time", ""),
        (f"train_speed_full.{EPYC}", "pinhole_nchw_cpu_s_per_step", "SfMLearner-style pinhole, same pixels, NCHW, CPU time", ""),
        (f"train_speed_full.{EPYC}", "cube_channels_last_s_per_step", "cubemap `full`, channels-last, wall time (load ~11)", ""),
    ]},
}

FILES = (ROOT / "README.md", ROOT / "bench" / "RESULTS.md")
MARK = re.compile(r"(<!-- bench:table:([a-z0-9-]+):begin -->\n)(.*?)(<!-- bench:table:\2:end -->)", re.S)


COUNTS = ("", "frames", "rooms", "objects", "triangles")
"""Units not printed: the row's label says what is counted."""


def fmt(value: float, unit: str) -> str:
    """One number with its unit: 3 significant digits, thousands separated, ``x`` for ratios."""
    if unit == "x":
        return f"{value:.1f}x"
    if abs(value) >= 100 or (unit in COUNTS and float(value).is_integer()):
        text = f"{value:,.0f}"
    elif abs(value) >= 0.001:
        text = f"{value:#.3g}"
    else:
        text = f"{value:.1e}"
    return text if unit in COUNTS else f"{text} {unit}"


def _machine_line(recs: list[Record]) -> str:
    machines = {(r.machine.cpu, r.machine.cores, r.machine.simd) for r in recs}
    if len(machines) != 1:
        raise SystemExit(f"a table mixes machines: {sorted(machines, key=str)}")
    cpu, cores, simd = machines.pop()
    shared = sum("shared" in r.notes for r in {r.name: r for r in recs}.values())
    return (f"Machine: {cpu}, {cores} cores" + (f", {simd.upper().replace('_', '.')}" if simd else "")
            + ("" if not shared else "; shared with other jobs while measured" if shared == len({r.name for r in recs})
               else "; some records measured while it was shared with other jobs (their notes say which)") + ".")


def _link(key: str, base: Path) -> str:
    rel = Path(os.path.relpath(RESULTS / f"{key}.json", base))
    return f"[{key.split('.')[0]}]({rel.as_posix()})"


def render_table(name: str, recs: dict[str, Record], base: Path = ROOT) -> str:
    """Table ``name`` of ``TABLES`` as Markdown (links relative to the folder ``base``)."""
    spec = TABLES[name]

    def get(key: str) -> Record:
        if f"{key}.json" not in recs:
            raise SystemExit(f"table {name}: no record bench/results/{key}.json")
        return recs[f"{key}.json"]

    def value(rec: Record, fig: str) -> str:
        if fig not in rec.figures:
            raise SystemExit(f"table {name}: record {rec.name} has no figure {fig!r}")
        return fmt(rec.figures[fig].value, rec.figures[fig].unit)

    if "columns" in spec:
        cols = [(h, k, get(k)) for h, k in spec["columns"]]
        lines = [_machine_line([r for _, _, r in cols]), "",
                 "| | " + " | ".join(h for h, _, _ in cols) + " |", "|:--|" + "--:|" * len(cols)]
        lines += [f"| {label} | " + " | ".join(value(r, fig) for _, _, r in cols) + " |" for fig, label in spec["rows"]]
        lines += ["", "Records: " + ", ".join(_link(k, base) for _, k, _ in cols) + "."]
    else:
        rows = [(get(k), fig, label, target) for k, fig, label, target in spec["rows"]]
        lines = [_machine_line([r for r, *_ in rows]), "", "| what | measured | target |", "|:--|--:|:--|"]
        lines += [f"| {label} | {value(r, fig)} | {target or '-'} |" for r, fig, label, target in rows]
        keys = list(dict.fromkeys(k for k, *_ in spec["rows"]))
        lines += ["", "Records: " + ", ".join(_link(k, base) for k in keys) + "."]
    return "\n".join(lines) + "\n"


def update(text: str, recs: dict[str, Record], base: Path = ROOT) -> str:
    """``text`` with every marked table regenerated; an unknown table name is an error."""
    def sub(m: re.Match) -> str:
        if m.group(2) not in TABLES:
            raise SystemExit(f"unknown table {m.group(2)!r} (known: {', '.join(TABLES)})")
        return m.group(1) + render_table(m.group(2), recs, base) + m.group(4)

    return MARK.sub(sub, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--records", type=Path, default=RESULTS)
    ap.add_argument("--check", action="store_true", help="only report tables that differ from the records (exit 1)")
    args = ap.parse_args(argv)
    recs = load_records(args.records)
    stale = []
    for path in FILES:
        old = path.read_text(encoding="utf-8")
        new = update(old, recs, path.parent)
        if new != old:
            stale.append(path.relative_to(ROOT).as_posix())
            if not args.check:
                path.write_text(new, encoding="utf-8")
    if args.check and stale:
        print(f"tables differ from bench/results/ in: {', '.join(stale)} (run bench/tables.py)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
