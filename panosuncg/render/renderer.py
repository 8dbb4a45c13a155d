"""Per-frame rendering: RGB (path tracer + optional OIDN) and the geometry passes.

A :class:`FrameRenderer` loads one Mitsuba scene with a panoramic sensor
(:mod:`panosuncg.render.sensors`) once, then renders any number of poses. Between
frames only opaque Dr.Jit variables change (pose, seed), so every kernel compiled for
the first frame is reused (see :meth:`FrameRenderer.render` and tests).

Geometry passes trace exactly one ray per pixel centre (no jitter, no filter), so depth
is never averaged across an edge (no flying pixels):

- ``depth``: range along the unit ray, float32 metres, 0 where the ray escapes (SPEC 4);
- ``normal``: geometric unit normal of the hit triangle in the camera frame (OpenCV),
  flipped to face the camera, 0 where the ray escapes;
- ``semantic`` / ``instance``: uint16 labels of the hit shape, 0 where the ray escapes.

Arrays are ``[H, W, ...]`` for equirect frames and ``[6, w, w, ...]`` for cubemaps
(faces in the paper's order back, down, front, left, right, up).
"""

from __future__ import annotations

import gc
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field

from panosuncg._mitsuba import mitsuba
from panosuncg.errors import PanosuncgError
from panosuncg.render.integrator import PLUGIN, light_grid, sun_light
from panosuncg.render.sensors import MODES, sensor_dict
from panosuncg.render.surfaces import intersect, surface_table, to_device
from panosuncg.scenes.classes import CLASS_ID
from panosuncg.scenes.mitsuba import SUN

OUTSIDE = CLASS_ID["outside"]

MODALITIES = ("rgb", "depth", "normal", "semantic", "instance")
GEOMETRY = ("depth", "normal", "semantic", "instance")
LIGHT_SAMPLING = ("grid", "uniform")
_QUALITY = {"fast": 4, "balanced": 5, "high": 6}
# Where in each pixel ((x, y) in [0, 1)^2, x right, y down) the denoiser's first-hit
# albedo/normal guides are traced, whatever the RGB spp: three fixed rays, one per row and
# column of a 3x3 grid (3-rooks). Anti-aliased guides keep textures sharp under a 1-spp
# colour image, and fixed positions make them noise-free. Why three and where:
# docs/design/rendering.md, "Guide rays".
GUIDE_OFFSETS = ((1 / 6, 1 / 2), (1 / 2, 5 / 6), (5 / 6, 1 / 6))
# Upper limits of a build's [render] table: far beyond any dataset this project makes, low
# enough that a typo (an extra digit) is refused at once rather than after hours or by the OOM killer.
MAX_HEIGHT = 8192
MAX_SPP = 65536
MAX_PATH_DEPTH = 1024


def _unique_passes(modalities: tuple[str, ...]) -> tuple[str, ...]:
    if len(set(modalities)) != len(modalities):
        raise ValueError(f"modalities lists a pass twice: {list(modalities)}")
    return modalities


@dataclass(frozen=True)
class RenderSettings:
    """How frames are rendered.

    The default quality (1 spp, ``max_depth`` 8, Russian roulette from the first bounce,
    OIDN "fast" on guides from ``GUIDE_OFFSETS``) was chosen by measuring the error against a
    converged render: ``docs/design/rendering.md``, "Default quality".

    Attributes:
        height: equirect height H (width 2H); cube faces are ``H // 2`` square.
        camera: "equirect" or "cubemap".
        spp: path-tracer samples per pixel (RGB only; geometry uses one centre ray).
        max_depth: path length limit of the path tracer (Mitsuba's ``max_depth``;
            2 = direct light only).
        rr_depth: path length from which Russian roulette may end a path early
            (Mitsuba's ``rr_depth``; unbiased: long paths get cheap, not dark).
        light_sampling: how next-event estimation picks a light: "grid" (by the shading
            point's voxel, :mod:`panosuncg.render.integrator`; same image on average, less
            noise in multi-room scenes; the only one that renders a daylit scene's sun) or
            "uniform" (Mitsuba's ``path`` integrator, without the sun).
        denoise: run Intel Open Image Denoise with albedo and normal guides.
        denoise_quality: OIDN quality, "fast", "balanced" or "high".
        modalities: which of ``MODALITIES`` to produce.
        rgb_exr: also keep linear RGB (float32) in the frame as ``rgb_linear``.
    """

    # The annotations are the schema of a build's ``[render]`` table (validated by pydantic,
    # panosuncg.dataset.config); __post_init__ checks keyword construction in Python.
    height: Annotated[int, Field(ge=2, le=MAX_HEIGHT, multiple_of=2)] = 512
    camera: Literal[MODES] = "equirect"  # type: ignore[valid-type]
    spp: Annotated[int, Field(ge=1, le=MAX_SPP)] = 1
    max_depth: Annotated[int, Field(ge=1, le=MAX_PATH_DEPTH)] = 8
    rr_depth: Annotated[int, Field(ge=1, le=MAX_PATH_DEPTH)] = 1
    light_sampling: Literal[LIGHT_SAMPLING] = "grid"  # type: ignore[valid-type]
    denoise: bool = True
    denoise_quality: Literal["fast", "balanced", "high"] = "fast"
    modalities: Annotated[tuple[Literal[MODALITIES], ...], Field(min_length=1),  # type: ignore[valid-type]
                          AfterValidator(_unique_passes)] = MODALITIES
    rgb_exr: bool = False

    def __post_init__(self):
        if self.camera not in MODES:
            raise PanosuncgError(f"camera must be one of {MODES}, got {self.camera!r}")
        if self.height < 2 or self.height % 2:
            raise PanosuncgError(f"height must be an even number >= 2, got {self.height}")
        if self.spp < 1 or self.max_depth < 1 or self.rr_depth < 1:
            raise PanosuncgError("spp, max_depth and rr_depth must be >= 1")
        if self.light_sampling not in LIGHT_SAMPLING:
            raise PanosuncgError(f"light_sampling must be one of {LIGHT_SAMPLING}, got {self.light_sampling!r}")
        if self.denoise_quality not in _QUALITY:
            raise PanosuncgError(f"denoise_quality must be one of {sorted(_QUALITY)}, got {self.denoise_quality!r}")
        bad = [m for m in self.modalities if m not in MODALITIES]
        if bad or not self.modalities:
            raise PanosuncgError(f"unknown modalities {bad}; choose from {MODALITIES}")

    @property
    def film_size(self) -> tuple[int, int]:
        """(film height, film width) in pixels."""
        if self.camera == "equirect":
            return self.height, 2 * self.height
        w = self.height // 2
        return w, 6 * w


def import_pyoidn():
    """Import ``pyoidn`` without letting it import torch.

    pyoidn imports torch whenever it is installed (~1.9 s, measured), only to accept torch
    tensors, which panosuncg never passes (numpy buffers only). Hiding torch while pyoidn
    loads saves that in every render process and Dask worker; torch imports normally
    afterwards. If torch is loaded already there is nothing to save. (Another thread that
    imports torch for the first time during these ~60 ms would get an ImportError;
    panosuncg's render and build tasks never import torch.)
    """
    if "pyoidn" in sys.modules or "torch" in sys.modules:
        import pyoidn

        return pyoidn
    sys.modules["torch"] = None  # `import torch` raises ImportError while this is set
    try:
        import pyoidn
    finally:
        del sys.modules["torch"]
    return pyoidn


class Denoiser:
    """Intel Open Image Denoise RT filter on the CPU, reused across frames.

    The filter is committed once per image size, on buffers owned here: a commit
    re-initialises the network (0.25 s per 512x1024 frame, measured, almost as long as
    the 0.30 s the denoising itself takes), so later frames only copy their pixels in.

    Args:
        quality: "fast", "balanced" or "high".
        threads: OIDN worker threads (None: all cores).
    """

    def __init__(self, quality: str = "fast", threads: int | None = None):
        pyoidn = import_pyoidn()
        self._oidn = pyoidn
        self.device = pyoidn.Device()
        if threads:
            self.device.set_int("numThreads", int(threads))
        self.device.commit()
        self.filter = pyoidn.Filter(self.device, pyoidn.OIDN_FILTER_TYPE_RT)
        self.quality = _QUALITY[quality]
        self._buffers: dict[str, np.ndarray] = {}

    def _bind(self, shape: tuple[int, ...]) -> None:
        """Allocate the buffers for ``shape`` [H, W, 3] and commit the filter on them."""
        fmt = self._oidn.OIDN_FORMAT_FLOAT3
        self._buffers = {k: np.zeros(shape, np.float32) for k in ("color", "albedo", "normal", "output")}
        for name, buf in self._buffers.items():
            self.filter.set_image(name, buf, fmt)
        self.filter.set_bool("hdr", True)
        self.filter.set_bool("cleanAux", True)
        self.filter.set_quality(self.quality)
        self.filter.commit()

    def __call__(self, color: np.ndarray, albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Denoise linear HDR ``color`` [H, W, 3] with noise-free guides of the same shape."""
        if self._buffers.get("color", np.empty(0)).shape != color.shape:
            self._bind(color.shape)
        for name, a in (("color", color), ("albedo", albedo), ("normal", normal)):
            np.copyto(self._buffers[name], a, casting="same_kind")
        self.filter.execute()
        err = self.device.get_error()
        if err:
            raise PanosuncgError(f"denoising failed: {err}")
        return self._buffers["output"].copy()


def _aligned_empty(shape: tuple[int, ...], alignment: int = 256) -> np.ndarray:
    """Uninitialised float32 array whose data starts on an ``alignment``-byte boundary."""
    n = int(np.prod(shape))
    buf = np.empty(n + alignment // 4, np.float32)
    start = (-buf.ctypes.data % alignment) // 4
    return buf[start:start + n].reshape(shape)


def _aligned(a: np.ndarray, alignment: int = 256) -> np.ndarray:
    """``a`` as C-contiguous float32 starting on an ``alignment``-byte boundary (copied only
    if it does not).

    Dr.Jit uses a numpy array's memory in place and marks it unaligned when it does not
    start on a SIMD-packet boundary; a frozen kernel records such an input separately, so
    arrays that happen to be aligned on some frames and not on others (numpy's allocator
    decides) cost a second recording at a random frame.
    """
    a = np.ascontiguousarray(a, dtype=np.float32)
    if a.ctypes.data % alignment == 0:
        return a
    out = _aligned_empty(a.shape, alignment)
    out[...] = a
    return out


def _host(x, dtype=np.float32) -> np.ndarray:
    """A Dr.Jit array as a numpy array that owns its memory.

    ``np.asarray`` of a Dr.Jit array is a view that keeps a Dr.Jit variable alive; freeing it
    on another thread (the writer of :func:`panosuncg.render.trajectory.render_frames`) takes
    Dr.Jit's lock while holding the GIL, which deadlocks against a frozen kernel on the render
    thread that holds Dr.Jit's lock and calls back into Python (docs/design/threads.md).
    """
    return np.array(x, dtype=dtype, copy=True)


class _MaybeFrozen:
    """``dr.freeze(fn)`` that falls back to plain ``fn`` for good if recording fails (Dr.Jit
    cannot record nested virtual calls, e.g. Mitsuba's UV-space sampling of a bitmap
    emitter; panosuncg's own scenes avoid it, see :mod:`panosuncg.scenes.plugins`).

    Python's cyclic garbage collector is paused during the call: a collection that frees
    another, dropped renderer's scene (its Python sensor keeps it in a reference cycle)
    while Dr.Jit records a frozen function crashes the process (seen in the test suite).
    """

    def __init__(self, fn, enabled: bool):
        import drjit as dr

        self.fn = fn
        self.frozen = dr.freeze(fn) if enabled else None

    def __call__(self, *args):
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            if self.frozen is not None:
                try:
                    return self.frozen(*args)
                except RuntimeError:
                    self.frozen = None
            return self.fn(*args)
        finally:
            if was_enabled:
                gc.enable()

    @property
    def n_recordings(self) -> int | None:
        return None if self.frozen is None else self.frozen.n_recordings


@dataclass(frozen=True)
class TracedFrame:
    """A frame between :meth:`FrameRenderer.trace` and :meth:`FrameRenderer.finish`.

    Attributes:
        passes: the requested geometry passes, frame layout (see module docstring).
        color: noisy linear RGB float32 [fh, fw, 3], film layout; None without RGB.
        guides: (albedo, normal) float32 [fh, fw, 3] each for the denoiser, or None.
    """

    passes: dict[str, np.ndarray]
    color: np.ndarray | None
    guides: tuple[np.ndarray, np.ndarray] | None


def strip_to_faces(a: np.ndarray) -> np.ndarray:
    """Cubemap film strip [w, 6w, ...] -> faces [6, w, w, ...] (paper order)."""
    w = a.shape[0]
    return np.moveaxis(a.reshape(w, 6, w, *a.shape[2:]), 1, 0)


def faces_to_strip(a: np.ndarray) -> np.ndarray:
    """Faces [6, w, w, ...] -> strip [w, 6w, ...], the layout of cubemap files."""
    w = a.shape[1]
    return np.moveaxis(a, 0, 1).reshape(w, 6 * w, *a.shape[3:])


def frame_seed(base: int, index: int) -> int:
    """Sampler seed of frame ``index`` in a trajectory with seed ``base`` (uint32)."""
    return (int(base) * 1_000_003 + int(index) * 7_919 + 1) % (1 << 32)


class FrameRenderer:
    """Render frames of one Mitsuba scene from many camera poses.

    Args:
        scene_dict: ``mi.load_dict`` scene without sensor or integrator (shapes,
            materials, emitters); keys of shapes are their ids.
        shape_labels: ``{shape id: (semantic, instance)}``; unlisted shapes get 0, 0.
        settings: :class:`RenderSettings`.
        threads: OIDN threads (Dr.Jit threads are per process, see
            :func:`panosuncg.dataset.build.configure_threads`).
        freeze: run the per-frame kernels under ``dr.freeze`` (saves the Python tracing of
            each call). Off by default: with Dr.Jit 1.5.0 replays of the recorded kernels
            returned wrong radiance on generated homes after a few frames (a frame then
            depends on the ones rendered before it; docs/design/rendering.md). For benchmarks.
        guide_offsets: sub-pixel positions of the denoiser's guide rays (``GUIDE_OFFSETS``);
            fixed for the renderer's life (the frozen guides kernel records them).
    """

    def __init__(self, scene_dict: Mapping, shape_labels: Mapping[str, tuple[int, int]],
                 settings: RenderSettings | None = None, threads: int | None = None, freeze: bool = False,
                 guide_offsets: Sequence[tuple[float, float]] = GUIDE_OFFSETS):
        mi = self.mi = mitsuba()
        import drjit as dr

        self.dr = dr
        self.settings = s = settings or RenderSettings()
        d = dict(scene_dict)
        d.pop("sensor", None)
        d.pop("integrator", None)
        # The sun (scenes.mitsuba.SUN) goes to panosuncg_path, which lets it through the window
        # panels; Mitsuba's own path (light_sampling "uniform") renders without it.
        sun = d.pop(SUN, None)
        d["sensor"] = sensor_dict(mi, s.camera, s.height, s.spp)
        if s.light_sampling == "grid":
            from panosuncg.render import plugins

            plugins.register(mi)
        d["integrator"] = {"type": PLUGIN if s.light_sampling == "grid" else "path",
                           "max_depth": int(s.max_depth), "rr_depth": int(s.rr_depth)}
        try:
            self.scene = mi.load_dict(d)
        except Exception as exc:  # noqa: BLE001 - Mitsuba raises RuntimeError with long text
            raise PanosuncgError(f"Mitsuba could not load the scene: {str(exc).splitlines()[0]}") from None
        self.sensor = self.scene.sensors()[0]
        # Every triangle in one table: surface interactions without a per-shape virtual call.
        self._surfaces = to_device(mi, surface_table(mi, self.scene))
        self.sun = None
        if s.light_sampling == "grid":
            self.scene.integrator().set_surfaces(self._surfaces)
            if sun is not None and len(self.scene.emitters()) > 0:
                portals = [sh for sh in self.scene.shapes()
                           if sh.is_emitter() and shape_labels.get(sh.id(), (0, 0))[0] == OUTSIDE]
                self.sun = sun_light(mi, self.scene, -np.asarray(sun["direction"], dtype=np.float64),
                                     sun["irradiance"]["value"], portals)
            if len(self.scene.emitters()) > 1 or self.sun is not None:
                self.scene.integrator().set_light_grid(light_grid(mi, self.scene, sun=self.sun))
        self.denoiser = None
        self._guide_offsets = tuple((float(x), float(y)) for x, y in guide_offsets)
        if not self._guide_offsets or not all(0 <= v < 1 for o in self._guide_offsets for v in o):
            raise PanosuncgError(f"guide_offsets must be (x, y) pairs in [0, 1), got {guide_offsets!r}")
        if s.denoise and "rgb" in s.modalities:
            self.denoiser = Denoiser(s.denoise_quality, threads)

        # Shape registry id -> labels (registry ids are small integers; 0 = no shape).
        shapes = self.scene.shapes()
        ids = np.asarray(dr.reinterpret_array(mi.UInt32, self.scene.shapes_dr()), dtype=np.int64)
        self._sem = np.zeros(int(ids.max(initial=0)) + 1, np.uint16)
        self._inst = np.zeros_like(self._sem)
        for shape, sid in zip(shapes, ids, strict=True):
            sem, inst = shape_labels.get(shape.id(), (0, 0))
            if not (0 <= sem < 65536 and 0 <= inst < 65536):
                raise PanosuncgError(f"shape {shape.id()!r}: labels ({sem}, {inst}) do not fit uint16")
            self._sem[sid], self._inst[sid] = sem, inst

        self._geometry_fn = _MaybeFrozen(self._geometry_kernel, freeze)
        self._rgb_fn = _MaybeFrozen(self._rgb_kernel, freeze)
        self._guides_fn = _MaybeFrozen(self._guides_kernel, freeze)
        self._srgb8_fn = _MaybeFrozen(self._srgb8_kernel, freeze)

        fh, fw = s.film_size
        idx = dr.arange(mi.UInt32, fh * fw)
        self._pixel_centres = mi.Point2f((mi.Float(idx % fw) + 0.5) / fw, (mi.Float(idx // fw) + 0.5) / fh)
        dr.eval(self._pixel_centres)

    # The three kernels of a frame. Each frame traces them again; the compiled kernels come
    # from Dr.Jit's cache (no recompilation). Under ``freeze`` later frames replay recorded
    # kernels instead (see ``recordings``).

    def _geometry_kernel(self, scene, surfaces, origin, rot, p):
        mi, dr = self.mi, self.dr
        self.sensor.origin, self.sensor.rot = origin, rot
        d_local = self.sensor.local_directions(p)
        ray = mi.Ray3f(origin, dr.normalize(rot @ d_local))
        si = intersect(mi, scene, surfaces, ray, True)
        valid = si.is_valid()
        depth = dr.select(valid, si.t, 0.0)
        n = rot.T @ si.n
        n = dr.select(dr.dot(n, d_local) > 0, -n, n)  # face the camera
        n = dr.select(valid, dr.normalize(n), 0.0)
        sid = dr.select(valid, dr.reinterpret_array(mi.UInt32, si.shape), 0)
        return depth, dr.ravel(n), sid  # normals interleaved [x0, y0, z0, x1, ...]

    def _rgb_kernel(self, scene, origin, rot, seed):
        self.sensor.origin, self.sensor.rot = origin, rot
        return self.mi.render(scene, seed=seed, spp=self.settings.spp)

    def _guides_kernel(self, scene, surfaces, origin, rot, p):
        # First-hit albedo and shading normal, as Mitsuba's aov integrator computes them, in
        # a pass of their own: nesting the path tracer inside the aov integrator would slow
        # it ~2.5x.
        mi, dr = self.mi, self.dr
        self.sensor.origin, self.sensor.rot = origin, rot
        fh, fw = self.settings.film_size
        albedo, normal = mi.Color3f(0.0), mi.Vector3f(0.0)
        for ox, oy in self._guide_offsets:
            ray = self.sensor.world_rays(mi.Point2f(p.x + (ox - 0.5) / fw, p.y + (oy - 0.5) / fh))
            si = intersect(mi, scene, surfaces, ray, True)
            valid = si.is_valid()
            albedo += dr.select(valid, si.bsdf(ray).eval_diffuse_reflectance(si, valid), 0.0)
            normal += dr.select(valid, si.sh_frame.n, 0.0)
        k = 1.0 / len(self._guide_offsets)
        return dr.ravel(dr.clip(albedo * k, 0.0, 1.0)), dr.ravel(normal * k)

    @property
    def recordings(self) -> dict[str, int | None]:
        """Times each frozen kernel was traced (stays constant after the first frames);
        None for a kernel that runs unfrozen."""
        fns = {"geometry": self._geometry_fn, "rgb": self._rgb_fn, "guides": self._guides_fn, "srgb8": self._srgb8_fn}
        return {k: f.n_recordings for k, f in fns.items()}

    def _image(self, a: np.ndarray) -> np.ndarray:
        """Film-layout array [fh, fw, ...] -> frame layout (equirect or cube faces)."""
        return strip_to_faces(a) if self.settings.camera == "cubemap" else a

    def geometry(self, T_wc: np.ndarray) -> dict[str, np.ndarray]:
        """Geometry passes for one pose (one ray per pixel centre).

        Args:
            T_wc: [4, 4] camera-to-world pose (OpenCV camera frame).
        Returns:
            ``{"depth": float32 [...], "normal": float32 [..., 3], "semantic": uint16 [...],
            "instance": uint16 [...]}`` in frame layout.
        """
        self.sensor.set_pose(T_wc)
        depth, n, sid = self._geometry_fn(self.scene, self._surfaces, self.sensor.origin, self.sensor.rot, self._pixel_centres)
        fh, fw = self.settings.film_size
        sid = _host(sid, np.int64).reshape(fh, fw)
        out = {
            "depth": _host(depth).reshape(fh, fw),
            "normal": _host(n).reshape(fh, fw, 3),
            "semantic": self._sem[sid],
            "instance": self._inst[sid],
        }
        return {k: self._image(v) for k, v in out.items()}

    def guides(self, T_wc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The denoiser's guides for one pose: first-hit albedo and shading normal, each the
        mean of the rays at the ``guide_offsets`` in every pixel (0 where a ray escapes).

        Args:
            T_wc: [4, 4] camera-to-world pose (OpenCV camera frame).
        Returns:
            ``(albedo, normal)``, float32 [fh, fw, 3] each in film layout: albedo in [0, 1],
            normal in world coordinates (not unit length where the rays hit different faces).
        """
        self.sensor.set_pose(T_wc)
        albedo, normal = self._guides_fn(self.scene, self._surfaces, self.sensor.origin, self.sensor.rot, self._pixel_centres)
        fh, fw = self.settings.film_size
        return _host(albedo).reshape(fh, fw, 3), _host(normal).reshape(fh, fw, 3)

    def _noisy_film(self, T_wc: np.ndarray, seed: int) -> np.ndarray:
        """Path-traced linear RGB float32 [fh, fw, 3] in film layout, before denoising."""
        self.sensor.set_pose(T_wc)
        # An opaque seed: a literal one makes dr.freeze record again when it changes.
        seed_var = self.dr.opaque(self.mi.UInt32, int(seed) % (1 << 32))
        return _host(self._rgb_fn(self.scene, self.sensor.origin, self.sensor.rot, seed_var))

    def trace(self, T_wc: np.ndarray, seed: int) -> TracedFrame:
        """The Dr.Jit part of a frame (all its kernels): geometry passes, noisy RGB, guides.

        Run it, :meth:`finish` and the other kernels from one thread; :meth:`denoise` may run
        on another meanwhile (that is how :func:`panosuncg.render.trajectory.render_frames`
        overlaps a frame's denoising with the next frame's path tracing).
        """
        mods = self.settings.modalities
        passes = {}
        if any(m in GEOMETRY for m in mods):
            geo = self.geometry(T_wc)
            passes = {m: geo[m] for m in GEOMETRY if m in mods}
        color, guides = self._trace_rgb(T_wc, seed) if "rgb" in mods else (None, None)
        return TracedFrame(passes, color, guides)

    def _trace_rgb(self, T_wc: np.ndarray, seed: int) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """Noisy linear RGB (film layout) and, when denoising, its guides."""
        color = self._noisy_film(T_wc, seed)
        return color, (self.guides(T_wc) if self.denoiser is not None else None)

    def denoise(self, traced: TracedFrame) -> np.ndarray | None:
        """Linear RGB float32 [fh, fw, 3] (film layout) of a traced frame: denoised if enabled,
        clamped to >= 0; None without RGB. Uses no Dr.Jit, so it may run on another thread."""
        if traced.color is None:
            return None
        color = traced.color if traced.guides is None else self.denoiser(traced.color, *traced.guides)
        return np.maximum(color, 0.0, out=_aligned_empty(color.shape))  # aligned: see srgb8

    def finish(self, traced: TracedFrame, linear: np.ndarray | None) -> dict[str, np.ndarray]:
        """The frame of :meth:`render` from a traced frame and its :meth:`denoise` result."""
        out = dict(traced.passes)
        if linear is not None:
            out["rgb"] = self._image(self.srgb8(linear))
            if self.settings.rgb_exr:
                out["rgb_linear"] = self._image(linear)
        return out

    def rgb(self, T_wc: np.ndarray, seed: int) -> np.ndarray:
        """Linear RGB float32 for one pose: path traced with jitter, denoised if enabled."""
        return self._image(self.denoise(TracedFrame({}, *self._trace_rgb(T_wc, seed))))

    def _srgb8_kernel(self, linear):
        dr, x = self.dr, self.dr.clip(linear, 0.0, 1.0)
        s = dr.select(x <= 0.0031308, 12.92 * x, 1.055 * dr.power(x, 1 / 2.4) - 0.055)
        return self.mi.TensorXu8(dr.round(s * 255.0))

    def srgb8(self, linear: np.ndarray) -> np.ndarray:
        """Linear float32 [..., 3] -> 8-bit sRGB, the curve of :func:`panosuncg.fileio.linear_to_srgb8`
        run by Dr.Jit on all cores (faster than numpy: ``bench/bench_write.py``)."""
        return _host(self._srgb8_fn(self.mi.TensorXf(_aligned(linear))), np.uint8)

    def render(self, T_wc: np.ndarray, seed: int) -> dict[str, np.ndarray]:
        """All requested modalities for one pose: :meth:`trace`, :meth:`denoise`, :meth:`finish`.

        Returns:
            ``{modality: array}`` (see module docstring); ``rgb`` is uint8 sRGB and,
            with ``rgb_exr``, ``rgb_linear`` is the float32 linear image.
        """
        traced = self.trace(T_wc, seed)
        return self.finish(traced, self.denoise(traced))


def frame_paths(index: int, modalities) -> dict[str, str]:
    """``{modality: relative path}`` of frame ``index`` (SPEC section 5 names)."""
    ext = {"rgb": "png", "depth": "exr", "normal": "exr", "semantic": "png", "instance": "png", "rgb_linear": "exr"}
    return {m: f"{m}/{index:06d}.{ext[m]}" for m in modalities}


def write_frame(traj_dir, index: int, frame: Mapping[str, np.ndarray], cubemap: bool = False) -> dict[str, str]:
    """Write one frame's files atomically under ``traj_dir`` (SPEC section 5).

    With ``cubemap``, frames ([6, w, w, ...]) are written as strips [w, 6w, ...] in face order.
    Returns ``{modality: relative path}``.
    """
    from pathlib import Path

    from panosuncg.fileio import write_depth_exr, write_exr, write_normal_exr, write_png

    traj_dir = Path(traj_dir)
    paths = frame_paths(index, frame)
    for m, a in frame.items():
        a = faces_to_strip(a) if cubemap else a
        p = traj_dir / paths[m]
        if m == "rgb":
            write_png(p, a)
        elif m == "depth":
            write_depth_exr(p, a)
        elif m == "normal":
            write_normal_exr(p, a)
        elif m == "rgb_linear":
            write_exr(p, {"RGB": a})
        else:
            write_png(p, a.astype(np.uint16, copy=False))
    return paths
