"""Pick and initialise the Mitsuba 3 variant, once per process.

Order: an explicit request (argument or ``PANOSUNCG_VARIANT``, which is the only way
to get ``scalar_rgb``), then ``cuda_ad_rgb`` when a CUDA device is usable, then
``llvm_ad_rgb`` with a libLLVM >= 16 found on this machine (Dr.Jit 1.5 crashes
on LLVM 15 with "Cannot select ... fminimum"), else a one-line error saying what to
install. ``DRJIT_LIBLLVM_PATH`` set by the user always wins.

Shared by the stages that use Mitsuba (scene export, rendering); it imports none of them.
panosuncg's plugins are registered by the stage that uses them, once the variant is set
(:mod:`panosuncg.scenes.plugins`, :mod:`panosuncg.render.plugins`).
"""

from __future__ import annotations

import ctypes.util
import functools
import glob
import os
import re
import sys
from types import ModuleType

from panosuncg.errors import PanosuncgError

MIN_LLVM = 16
_LLVM_GLOBS = (
    "/usr/lib/x86_64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/aarch64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/llvm-*/lib/libLLVM*.so*",
    "/usr/lib64/libLLVM-*.so*",
    "/usr/local/lib/libLLVM*.so*",
    "/opt/homebrew/opt/llvm/lib/libLLVM.dylib",
)
INSTALL_HINT = (
    "no usable libLLVM >= 16 for Mitsuba's CPU backend; install one "
    "(Debian/Ubuntu: apt-get install libllvm19) or set DRJIT_LIBLLVM_PATH"
)


def _llvm_version(path: str) -> int:
    """Major LLVM version from a library path such as ``libLLVM-19.so.1`` or ``llvm-18/lib``."""
    m = re.search(r"libLLVM[-.]?(\d+)", os.path.basename(path)) or re.search(r"llvm-(\d+)", path)
    return int(m.group(1)) if m else 0


def find_libllvm() -> str | None:
    """Return the path of the newest libLLVM >= 16 on this machine, or None."""
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env:
        return env if os.path.exists(env) else None
    found = [p for pattern in _LLVM_GLOBS for p in glob.glob(pattern)]
    found = [p for p in found if _llvm_version(p) >= MIN_LLVM]
    if not found:
        return None
    return max(found, key=lambda p: (_llvm_version(p), -len(p)))


def _cuda_usable() -> bool:
    if os.environ.get("PANOSUNCG_NO_CUDA"):
        return False
    return ctypes.util.find_library("cuda") is not None


@functools.cache
def mitsuba(variant: str | None = None) -> ModuleType:
    """Import Mitsuba with the chosen variant set; cached for the process.

    Args:
        variant: force a variant (e.g. ``"scalar_rgb"``); default from
            ``PANOSUNCG_VARIANT`` or the automatic order above.
    Returns:
        The ``mitsuba`` module, ready to use.
    """
    variant = variant or os.environ.get("PANOSUNCG_VARIANT") or None
    if variant is None or variant.startswith("llvm"):
        lib = find_libllvm()
        if lib is not None:
            os.environ["DRJIT_LIBLLVM_PATH"] = lib
    import mitsuba as mi

    if variant is not None:
        try:
            mi.set_variant(variant)
        except Exception as exc:  # noqa: BLE001 - mitsuba raises several types
            hint = INSTALL_HINT if variant.startswith("llvm") else str(exc).splitlines()[0]
            raise PanosuncgError(f"cannot use Mitsuba variant {variant!r}: {hint}") from exc
    else:
        chosen = None
        if _cuda_usable() and "cuda_ad_rgb" in mi.variants():
            try:
                mi.set_variant("cuda_ad_rgb")
                chosen = "cuda_ad_rgb"
            except Exception:  # noqa: BLE001 - no device behind the driver
                chosen = None
        if chosen is None:
            if find_libllvm() is None:
                raise PanosuncgError(INSTALL_HINT)
            mi.set_variant("llvm_ad_rgb")
    return mi


def active() -> ModuleType:
    """The ``mitsuba`` module with a variant set: the variant already chosen in this process
    (by :func:`mitsuba` or ``mi.set_variant``), else :func:`mitsuba`'s choice."""
    mi = sys.modules.get("mitsuba")
    if mi is not None and mi.variant() is not None:
        return mi
    return mitsuba()


def variant() -> str:
    """Name of the active variant (initialising Mitsuba if needed)."""
    return mitsuba().variant()


def require_variant(m: ModuleType, built_for: str) -> None:
    """Refuse a plugin registration after the process switched Mitsuba variants: plugin classes
    subclass the classes of the variant they were imported under (``built_for``)."""
    if m.variant() != built_for:
        raise PanosuncgError(f"panosuncg's Mitsuba plugins were built for variant {built_for!r}, "
                             f"the process now uses {m.variant()!r}: use one variant per process")
