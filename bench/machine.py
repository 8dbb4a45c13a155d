"""What a benchmark ran on, for its JSON record: timings only compare on the same CPU.

Dr.Jit's CPU backend runs one SIMD lane per path (16 lanes wide with AVX-512, 8 with AVX2),
so render timings depend on the ISA as much as on the core count; see
``docs/design/rendering.md``.
"""

from __future__ import annotations

import contextlib
import os
import platform
import re
from importlib import metadata

ISA_FLAGS = ("sse4_2", "avx", "avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512vl", "avx512_vnni", "amx_tile")
"""The /proc/cpuinfo flags a record keeps (the ones Dr.Jit's LLVM target, Embree, OIDN and torch use)."""

LIBRARIES = ("numpy", "scipy", "mitsuba", "drjit", "pyoidn", "OpenEXR", "trimesh", "torch", "pydantic", "dask")
"""Distributions whose versions a record keeps (read from package metadata, nothing imported)."""


def library_versions() -> dict[str, str]:
    """``{distribution: version}`` of ``LIBRARIES`` that are installed, plus ``python``."""
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        with contextlib.suppress(metadata.PackageNotFoundError):
            out[name] = metadata.version(name)
    return out


def machine_info() -> dict:
    """``{"cpu": model name, "cores": n, "simd": widest of avx512f/avx2/sse4_2, "flags": the
    ``ISA_FLAGS`` present, "libraries": library_versions(), "loadavg": (1, 5, 15 min)}`` of
    this machine (Linux /proc/cpuinfo; elsewhere the model is ``platform.processor()`` and
    ``simd`` is None)."""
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
    return {"cpu": model, "cores": os.cpu_count(), "simd": simd, "flags": [f for f in ISA_FLAGS if f in flags],
            "libraries": library_versions(), "loadavg": list(os.getloadavg())}


def machine_slug(machine: dict) -> str:
    """A file-name part naming the machine: ``amd-epyc-2c-avx2`` for a 2-core AMD EPYC with AVX2."""
    cpu = re.sub(r"\(r\)|\(tm\)|@.*$|\bcpu\b|\bprocessor\b", " ", str(machine["cpu"]).lower())
    words = re.findall(r"[a-z0-9]+", cpu)[:4] or ["cpu"]
    return "-".join([*words, f"{machine['cores']}c", *([machine["simd"]] if machine.get("simd") else [])])
