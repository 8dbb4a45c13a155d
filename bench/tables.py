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
records it comes from are linked below it (``short``: named, with one link to the folder).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from record import RESULTS, ROOT, Record, load_records

ZEN3 = "amd-epyc-zen-3-2c-avx2"
AVX512 = "amd-epyc-2c-avx512f"

TABLES: dict[str, dict] = {
    "readme-perf": {"short": True, "rows": [
        (f"render_apartment_512.{AVX512}", "pipelined_frame_s",
         "complete 512x1024 frame, default quality, as `render`/`build` run it (`apartment`)", "< 1 s"),
        (f"render_apartment_512.{AVX512}", "peak_rss_mib", "peak memory of a render process", "bounded"),
        (f"build_paper.{AVX512}", "frames_s", "`panosuncg build paper`: 12,360 frames at 64x128, 8 spp", ""),
        (f"scenes_apartment.{AVX512}", "generation_cpu_mean_s", "generate a furnished home (`apartment`), CPU mean", "< 2 s"),
        (f"trajectories.{AVX512}", "apartment_plan_wall_median_s", "plan 5 trajectories through a home, median", ""),
        (f"import_1m.{AVX512}", "wall_s", "`scene import` of a 1M-triangle scan", "< 10 s"),
        (f"score_4000.{AVX512}", "score_s", "`panosuncg score`: 4,000 frames at 512x1024, validation included", "< 60 s"),
        (f"train_speed_full.{AVX512}", "cube_channels_last_s_per_step",
         "one training step of `full` (64x128, batch 4, one thread)", ""),
    ]},
    "readme-cycles": {"short": True, "rows": [
        (f"blender_apartment_1000_rr8.{ZEN3}", "speedup", "Blender Cycles time / ours, equal samples, no roulette", "10x"),
        (f"blender_apartment_1000_rr8.{ZEN3}", "speedup_equal_noise", "Blender Cycles time / ours, equal noise", ""),
    ]},
    "render-frame": {"rows": [
        (f"render_apartment_512.{AVX512}", "pipelined_frame_s", "complete frame as `render`/`build` run it", "< 1 s"),
        (f"render_apartment_512.{AVX512}", "pipelined_frame_cpu_s", "CPU time per frame, pipelined", ""),
        (f"render_apartment_512.{AVX512}", "bare_mi_render_s", "bare 1-spp `mi.render`, traced", ""),
        (f"render_apartment_512.{AVX512}", "bare_frozen_mi_render_s", "bare 1-spp `mi.render`, frozen", ""),
        (f"render_apartment_512.{AVX512}", "oidn_s", "OIDN `fast`", ""),
        (f"render_apartment_512.{AVX512}", "guides_s", "denoiser guides (3 fixed rays per pixel)", ""),
        (f"render_apartment_512.{AVX512}", "geometry_s", "geometry passes (depth, normal, labels)", ""),
        (f"render_apartment_512.{AVX512}", "peak_rss_mib", "peak resident memory", "bounded"),
        (f"render_apartment_512_raw.{AVX512}", "pipelined_frame_s", "complete frame without OIDN (`--no-denoise`)", ""),
        (f"render_apartment_512_raw.{AVX512}", "bare_mi_render_s", "its bare 1-spp `mi.render`, traced", ""),
    ]},
    "render-quality": {"rows": [
        (f"render_quality_apartment_512.{AVX512}", "spp4_depth4_rr5_fast_mae", "4 spp, 4 segments, no roulette (the former default)", ""),
        (f"render_quality_apartment_512.{AVX512}", "spp1_depth8_rr1_fast_mae", "1 spp, 8 segments, roulette from the first bounce (the default)", ""),
        (f"render_quality_apartment_512.{AVX512}", "spp2_depth8_rr1_fast_mae", "2 spp, 8 segments, the same roulette", ""),
        (f"render_quality_apartment_512.{AVX512}", "spp4_depth8_rr1_fast_mae", "4 spp, 8 segments, the same roulette", ""),
        (f"render_quality_apartment_512.{AVX512}", "spp8_depth8_rr1_fast_mae", "8 spp, 8 segments, the same roulette", ""),
        (f"render_quality_apartment_512.{AVX512}", "spp8_depth8_rr1_raw_mae", "8 spp, 8 segments, not denoised", ""),
    ]},
    "render-guides": {"rows": [
        (f"render_guides_apartment_512.{AVX512}", "jittered4_mae", "4 jittered rays (Mitsuba's `aov`, before)", ""),
        (f"render_guides_apartment_512.{AVX512}", "centre1_mae", "1 ray at the pixel centre", ""),
        (f"render_guides_apartment_512.{AVX512}", "rooks2_mae", "2 fixed rays", ""),
        (f"render_guides_apartment_512.{AVX512}", "rooks3_mae", "3 fixed rays, 3-rooks (the default)", ""),
        (f"render_guides_apartment_512.{AVX512}", "rooks4_mae", "4 fixed rays, 4-rooks", ""),
    ]},
    "render-cycles": {
        "columns": [("no roulette", f"blender_apartment_1000_rr8.{ZEN3}"),
                    ("each its own roulette", f"blender_apartment_1000_rr1.{ZEN3}")],
        "rows": [("mitsuba_s", "ours (median of 6)"), ("cycles_s", "Blender Cycles 5.0.1 (median of 2)"),
                 ("speedup", "ratio at equal samples (target 10x)"), ("speedup_equal_noise", "ratio at equal noise")]},
    "light": {"rows": [
        (f"light_apartment_1000_256.{AVX512}", "uniform_spp1_raw_mae", "uniform choice (Mitsuba's `path`), 1 spp, raw", ""),
        (f"light_apartment_1000_256.{AVX512}", "grid_spp1_raw_mae", "light grid (ours), 1 spp, raw", ""),
        (f"light_apartment_1000_256.{AVX512}", "uniform_spp1_oidn_mae", "uniform choice, 1 spp, denoised", ""),
        (f"light_apartment_1000_256.{AVX512}", "grid_spp1_oidn_mae", "light grid, 1 spp, denoised (the default)", ""),
        (f"light_apartment_1000_256.{AVX512}", "uniform_spp4_oidn_mae", "uniform choice, 4 spp, denoised", ""),
        (f"emitter_table_apartment_256.{AVX512}", "emitter_calls_frame_s", "16-spp frame, Mitsuba's emitter calls", ""),
        (f"emitter_table_apartment_256.{AVX512}", "triangle_table_frame_s", "16-spp frame, light-triangle table", ""),
    ]},
    "write": {"rows": [
        (f"write_512.{AVX512}", "rgb_png_ms", "RGB PNG (libpng, zlib level 1)", ""),
        (f"write_512.{AVX512}", "rgb_png_pillow_ms", "RGB PNG through Pillow, for comparison", ""),
        (f"write_512.{AVX512}", "semantic_png_ms", "semantic uint16 PNG", ""),
        (f"write_512.{AVX512}", "depth_exr_ms", "depth EXR (ZIP, float32)", ""),
        (f"write_512.{AVX512}", "normal_exr_ms", "normal EXR (ZIP, float32)", ""),
        (f"write_512.{AVX512}", "srgb8_drjit_ms", "sRGB curve, Dr.Jit kernel", ""),
        (f"write_512.{AVX512}", "srgb8_numpy_ms", "sRGB curve, numpy", ""),
    ]},
    "build-paper": {"rows": [
        (f"build_paper.{AVX512}", "frames_s", "`panosuncg build paper`, the 12,360 frames", ""),
        (f"build_paper.{AVX512}", "frames_per_s", "throughput", ""),
        (f"build_paper.{AVX512}", "peak_worker_rss_mib", "peak worker memory", ""),
        (f"build_workers.{AVX512}", "workers_1_s", "4-scene cut of `paper`, one worker of 2 threads", ""),
        (f"build_workers.{AVX512}", "workers_2_s", "the same, two single-threaded workers (the default)", ""),
    ]},
    "build-small": {"rows": [
        (f"build_small.{ZEN3}", "build_s", "`panosuncg build small`, wall time", ""),
        (f"build_small.{ZEN3}", "frames_per_s", "throughput", ""),
        (f"build_small.{ZEN3}", "peak_worker_rss_mib", "peak worker memory", ""),
    ]},
    "scenes": {
        "columns": [("`apartment` 0-99", f"scenes_apartment.{AVX512}"),
                    ("`panosuncg` build", f"scenes_panosuncg_build.{AVX512}")],
        "rows": [("rooms_mean", "rooms per home, mean"), ("floor_area_mean_m2", "free floor, mean"),
                 ("objects_per_room", "furnishing objects per room"), ("triangles_mean", "triangles per home, mean"),
                 ("generation_cpu_mean_s", "generation CPU time, mean (target < 2 s)"),
                 ("generation_cpu_max_s", "generation CPU time, max"),
                 ("depth_median_m", "range depth along trajectories, median"), ("depth_p95_m", "range depth, p95"),
                 ("depth_max_m", "range depth, max")]},
    "trajectories": {"rows": [
        (f"trajectories.{AVX512}", "box_rooms_plan_wall_median_s", "4-room box fixture, 5 trajectories, median", ""),
        (f"trajectories.{AVX512}", "apartment_plan_wall_median_s", "`apartment` home, median", ""),
        (f"trajectories.{AVX512}", "large_plan_wall_median_s", "`large` home, median", ""),
        (f"trajectories.{AVX512}", "apartment_min_clearance_m", "smallest clearance on the mesh, `apartment`", ">= 0.35 m"),
        (f"trajectories.{AVX512}", "large_min_clearance_m", "smallest clearance on the mesh, `large`", ">= 0.35 m"),
    ]},
    "import": {"rows": [
        (f"import_1m.{AVX512}", "wall_s", "1M-triangle scan, wall time", "< 10 s"),
        (f"import_1m.{AVX512}", "cpu_s", "CPU time", "< 10 s"),
        (f"import_1m.{AVX512}", "peak_rss_mib", "peak memory", "< 2048 MiB"),
    ]},
    "exposure": {"rows": [
        (f"exposure_apartment.{AVX512}", "mean_level_p50", "mean 8-bit level of a frame, median over frames", "60-190"),
        (f"exposure_apartment.{AVX512}", "frames_mean_outside_60_190", "frames with a mean outside 60-190", "0"),
        (f"exposure_apartment.{AVX512}", "clipped_surfaces_share_mean", "share of clipped pixels on surfaces, mean", ""),
        (f"exposure_apartment.{AVX512}", "dark_share_mean", "share of dark pixels, mean", ""),
    ]},
    "score-speed": {"rows": [
        (f"score_4000.{AVX512}", "score_s", "`score` of 4,000 frames at 512x1024 (validation, 24 metrics, poses)", "< 60 s"),
        (f"score_4000.{AVX512}", "score_cpu_s", "its CPU time", ""),
        (f"score_4000.{AVX512}", "naive_s", "a naive per-image loop of the 7 metrics, no checks", ""),
        (f"score_4000.{AVX512}", "naive_over_score", "naive / `score`", ""),
    ]},
    "score-memory": {"rows": [
        (f"score_memory.{AVX512}", "valid_peak_mib", "valid submission", ""),
        (f"score_memory.{AVX512}", "multipart_exr_8192_peak_mib", "multi-part EXR with an 8192² part", ""),
        (f"score_memory.{AVX512}", "zip_poses_63MiB_peak_mib", "zip with a 63 MiB poses.txt", ""),
        (f"score_memory.{AVX512}", "meta_json_50MB_peak_mib", "50 MB meta.json", ""),
        (f"score_memory.{AVX512}", "bound_above_baseline_mib", "stated bound above the import baseline", ""),
    ]},
    "data": {"rows": [
        (f"data_reader.{AVX512}", "equirect_128x256_w0_snippets_per_s", "equirect 128x256 from PNG/EXR, in-process", ""),
        (f"data_reader.{AVX512}", "equirect_128x256_w2_snippets_per_s", "the same, 2 DataLoader workers", ""),
        (f"data_reader.{AVX512}", "cube_w_64_from_128x256_w0_snippets_per_s", "cubemap 6x64² from 128x256, in-process", ""),
        (f"data_reader.{AVX512}", "equirect_128x256_memory_cache_w0_snippets_per_s", "equirect 128x256, memory cache", ""),
        (f"data_reader.{AVX512}", "equirect_128x256_disk_cache_w0_snippets_per_s", "equirect 128x256, disk cache", ""),
        (f"data_reader.{AVX512}", "check_dataset_s", "`panosuncg check` of the test kit", ""),
    ]},
    "train-speed": {"rows": [
        (f"train_speed_full.{AVX512}", "cube_nchw_s_per_step", "cubemap `full`, NCHW", ""),
        (f"train_speed_full.{AVX512}", "cube_channels_last_s_per_step", "cubemap `full`, channels-last (the default)", ""),
        (f"train_speed_full.{AVX512}", "cube_channels_last_steps_per_s", "the same, steps per second", ""),
        (f"train_speed_full.{AVX512}", "cube_channels_last_s_per_epoch", "the same, one epoch of the `paper` training split", ""),
        (f"train_speed_full.{AVX512}", "pinhole_nchw_s_per_step", "SfMLearner-style pinhole, same pixels, NCHW", ""),
        (f"train_speed_full.{AVX512}", "cube_over_pinhole_wall", "cubemap (channels-last) / pinhole", ""),
    ]},
    "models": {"rows": [
        (f"models_speed_cpu.{AVX512}", "cube_fps_128", "cubemap, 128x256 (6x64²)", ""),
        (f"models_speed_cpu.{AVX512}", "equi_fps_128", "EQUI, 128x256", ""),
        (f"models_speed_cpu.{AVX512}", "cube_fps_256", "cubemap, 256x512", ""),
        (f"models_speed_cpu.{AVX512}", "equi_fps_256", "EQUI, 256x512", ""),
        (f"models_speed_cpu.{AVX512}", "cube_fps_512", "cubemap, 512x1024", ""),
        (f"models_speed_cpu.{AVX512}", "equi_fps_512", "EQUI, 512x1024", ""),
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


def _records_line(keys: list[str], base: Path, short: bool) -> str:
    """The records a table comes from: one link each, or (``short``) their names and one link to the folder."""
    if not short:
        return "Records: " + ", ".join(_link(k, base) for k in keys) + "."
    folder = Path(os.path.relpath(RESULTS, base)).as_posix()
    return f"Records in [{folder}/]({folder}/): " + ", ".join(f"`{k.split('.')[0]}`" for k in keys) + "."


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
        lines += ["", _records_line([k for _, k, _ in cols], base, spec.get("short", False))]
    else:
        rows = [(get(k), fig, label, target) for k, fig, label, target in spec["rows"]]
        lines = [_machine_line([r for r, *_ in rows]), "", "| what | measured | target |", "|:--|--:|:--|"]
        lines += [f"| {label} | {value(r, fig)} | {target or '-'} |" for r, fig, label, target in rows]
        keys = list(dict.fromkeys(k for k, *_ in spec["rows"]))
        lines += ["", _records_line(keys, base, spec.get("short", False))]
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
