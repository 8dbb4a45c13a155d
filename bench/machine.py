"""What a benchmark ran on, for its JSON output: timings only compare on the same CPU.

Dr.Jit's CPU backend runs one SIMD lane per path, 16 lanes wide with AVX-512 and 8 with
AVX2, so the same render took 2.2x longer on a 2-core AVX2 EPYC than on a 2-core
AVX-512 Xeon (bench/RESULTS.md) while Blender Cycles slowed down less.
"""

from __future__ import annotations

import contextlib
import os
import platform


def machine_info() -> dict:
    """``{"cpu": model name, "cores": n, "simd": widest of avx512f/avx2/sse4_2,
    "loadavg": (1, 5, 15 min)}`` of this machine (Linux /proc/cpuinfo; elsewhere the
    model is ``platform.processor()`` and ``simd`` is None)."""
    model, flags = platform.processor() or platform.machine(), set()
    with contextlib.suppress(OSError), open("/proc/cpuinfo") as f:
        for line in f:
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                model = value.strip()
            elif key.strip() == "flags":
                flags = set(value.split())
                break
    simd = next((s for s in ("avx512f", "avx2", "sse4_2") if s in flags), None)
    return {"cpu": model, "cores": os.cpu_count(), "simd": simd, "loadavg": os.getloadavg()}
