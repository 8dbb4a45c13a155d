"""Daylight: a seeded sun and sky per scene, seen and felt through the windows.

The sky is the CIE/Perez luminance distribution (blended between the CIE clear and
overcast skies by ``cloudiness``) with a colour gradient, a distant skyline of buildings
and trees drawn per scene, and ground below the horizon. The sun is a directional light
(``irradiance`` on a surface facing it, linear RGB). Radiances are in the units of the
scene's lamps (Mitsuba ``area`` emitters), not photometric: ``sky_radiance`` is the mean
radiance of the upper hemisphere.

The sky formula is written once for numpy and Dr.Jit (:func:`sky_radiance` takes the
array functions), so the texture the renderer evaluates (``panosuncg_sky`` in
:mod:`panosuncg.scenes.plugins`) and the numpy reference the tests use are the same code.
Directions are world unit vectors, z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# CIE standard skies (Perez parameters a, b, c, d, e): 12 = clear, 1 = overcast.
CLEAR = np.array([-1.0, -0.32, 10.0, -3.0, 0.45])
OVERCAST = np.array([4.0, -0.7, 0.0, -1.0, 0.0])
SKYLINE_BINS = 256


@dataclass
class Daylight:
    """The sun and sky of one scene.

    Attributes:
        sun_elevation, sun_azimuth: degrees (azimuth from +x towards +y).
        cloudiness: 0 clear .. 1 overcast (no sun).
        sky_scale: Perez F is multiplied by this (set so the mean sky radiance is as configured).
        sun_irradiance: linear RGB irradiance of the sun on a surface facing it (0 when overcast).
        perez: the five Perez parameters.
        zenith_rgb, horizon_rgb, ground_rgb: linear colours (ground: radiance, sky: tints).
        skyline: float32 [SKYLINE_BINS] height of the distant skyline per azimuth bin, as tan(elevation).
        skyline_rgb: float32 [SKYLINE_BINS, 3] its radiance per bin.
        glass: transmittance of the window glass (multiplies everything seen through it).
    """

    sun_elevation: float
    sun_azimuth: float
    cloudiness: float
    sky_scale: float
    sun_irradiance: tuple[float, float, float]
    perez: tuple[float, ...]
    zenith_rgb: tuple[float, float, float]
    horizon_rgb: tuple[float, float, float]
    ground_rgb: tuple[float, float, float]
    skyline: np.ndarray = field(repr=False)
    skyline_rgb: np.ndarray = field(repr=False)
    glass: float = 0.85

    @property
    def sun_direction(self) -> np.ndarray:
        """Unit vector [3] towards the sun (world, z up)."""
        e, a = np.radians(self.sun_elevation), np.radians(self.sun_azimuth)
        return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def sky_radiance(dl: Daylight, dx, dy, dz, exp, sqrt, where, acos, gather, atan2):
    """Linear RGB radiance (r, g, b) arriving from unit directions (dx, dy, dz), sun disc excluded.

    Array functions are passed in (numpy or Dr.Jit): ``gather(k, index)`` reads
    ``skyline_rgb[:, k]`` (k < 3) or ``skyline`` (k = 3) at the integer part of a float index >= 0; ``where(cond, a, b)``.
    """
    a, b, c, d, e = (float(x) for x in dl.perez)  # Python floats: numpy scalars would turn Dr.Jit arrays into ndarrays
    s = [float(x) for x in dl.sun_direction]
    scale, glass = float(dl.sky_scale), float(dl.glass)
    cos_t = where(dz > 0.02, dz, 0.02)
    cos_g = dx * s[0] + dy * s[1] + dz * s[2]
    cos_g = where(cos_g > 1.0, 1.0, where(cos_g < -1.0, -1.0, cos_g))
    gamma = acos(cos_g)
    f = (1.0 + a * exp(b / cos_t)) * (1.0 + c * exp(d * gamma) + e * cos_g * cos_g) * scale
    t = sqrt(cos_t)  # 0 at the horizon, 1 at the zenith
    glow = exp(-3.0 * gamma)  # whiter around the sun
    sky = [f * ((float(h) + float(z - h) * t) * (1.0 - glow) + glow) for z, h in zip(dl.zenith_rgb, dl.horizon_rgb, strict=True)]
    # Skyline: buildings and trees between the horizon and tan(elevation) = skyline(azimuth).
    rho = sqrt(dx * dx + dy * dy) + 1e-6
    phi = atan2(dy, dx) * (1.0 / (2.0 * np.pi)) + 0.5  # [0, 1]
    k = phi * SKYLINE_BINS
    idx = where(k > SKYLINE_BINS - 1, SKYLINE_BINS - 1, k)  # gather truncates it to a bin
    h = gather(3, idx)
    slope = dz / rho
    block = (slope < h) & (slope >= 0.0)
    below = dz < 0.0
    out = []
    for ch in range(3):
        v = where(block, gather(ch, idx), sky[ch])
        out.append(glass * where(below, float(dl.ground_rgb[ch]), v))
    return tuple(out)


def sky_numpy(dl: Daylight, dirs: np.ndarray) -> np.ndarray:
    """:func:`sky_radiance` for float [N, 3] unit directions -> float [N, 3]."""
    d = np.asarray(dirs, dtype=np.float64)
    r = sky_radiance(dl, d[:, 0], d[:, 1], d[:, 2], np.exp, np.sqrt, np.where, np.arccos,
                     lambda k, i: (dl.skyline if k == 3 else dl.skyline_rgb[:, k])[np.floor(i).astype(np.int64)], np.arctan2)
    return np.stack(r, axis=-1)


def _hemisphere(n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Directions [n*n*2, 3] over the upper hemisphere, equal solid angle each (2 pi / count)."""
    u, v = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(2 * n) + 0.5) / (2 * n), indexing="ij")
    z, phi = u.ravel(), 2 * np.pi * v.ravel()
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1), np.full(z.size, 2 * np.pi / z.size)


def _hsv(h, s, v):
    import colorsys

    return np.array(colorsys.hsv_to_rgb(h % 1.0, float(np.clip(s, 0, 1)), float(np.clip(v, 0, 1))))


def draw_daylight(rng: np.random.Generator, sun_elevation: tuple[float, float], overcast_probability: float,
                  sky_radiance_mean: float, sun_irradiance: float) -> Daylight:
    """A seeded sun position, weather and skyline.

    Args:
        sun_elevation: [min, max] degrees, drawn uniformly; azimuth uniform.
        overcast_probability: chance of an overcast sky (no sun); otherwise cloudiness
            is drawn in [0, 0.6] and dims the sun.
        sky_radiance_mean: mean radiance of the upper hemisphere (luminance, lamp units).
        sun_irradiance: irradiance of a clear, high sun (luminance, lamp units).
    """
    elev = float(rng.uniform(*sun_elevation))
    azim = float(rng.uniform(0.0, 360.0))
    overcast = bool(rng.random() < overcast_probability)
    cloud = 1.0 if overcast else float(rng.uniform(0.0, 0.6))
    perez = tuple((1 - cloud) * CLEAR + cloud * OVERCAST)
    low = np.clip((20.0 - elev) / 20.0, 0.0, 1.0)  # warm light at low sun
    zen = (1 - cloud) * np.array([0.30, 0.50, 1.0]) + cloud * np.array([0.86, 0.9, 0.95])
    hor = (1 - cloud) * ((1 - low) * np.array([0.75, 0.85, 1.0]) + low * np.array([1.0, 0.8, 0.6])) \
        + cloud * np.array([0.9, 0.92, 0.95])
    sun_rgb = (1 - low) * np.array([1.0, 0.97, 0.92]) + low * np.array([1.0, 0.72, 0.45])
    e_sun = 0.0 if overcast else sun_irradiance * (1 - cloud) ** 1.5 * np.clip(np.sin(np.radians(elev)) * 3, 0.3, 1.0)
    sun = sun_rgb / (sun_rgb @ LUMA) * e_sun
    skyline = np.zeros(SKYLINE_BINS, np.float32)
    skyline_rgb = np.zeros((SKYLINE_BINS, 3), np.float32)
    dl = Daylight(elev, azim, cloud, 1.0, tuple(float(x) for x in sun), perez, tuple(zen), tuple(hor),
                  (0.0, 0.0, 0.0), skyline, skyline_rgb)
    d, w = _hemisphere()
    mean = float((sky_numpy(dl, d) @ LUMA * w).sum() / (2 * np.pi)) / dl.glass
    dl.sky_scale = sky_radiance_mean / max(mean, 1e-9)
    # Ground and facades: diffuse, lit by the sky (irradiance pi * mean radiance) and the sun.
    e_h = np.pi * sky_radiance_mean + e_sun * np.sin(np.radians(elev))
    ground = _hsv(rng.uniform(0.08, 0.3), rng.uniform(0.2, 0.5), 1.0) * rng.uniform(0.12, 0.25)
    dl.ground_rgb = tuple(float(x) for x in ground * e_h / np.pi)
    # Skyline: runs of buildings (flat tops) and trees (rounded) of random widths.
    k = 0
    while k < SKYLINE_BINS:
        width = int(rng.integers(3, 24))
        if rng.random() < 0.55:
            top = np.full(width, rng.uniform(0.02, 0.22))
            col = _hsv(rng.uniform(0.0, 1.0), rng.uniform(0.02, 0.25), 1.0) * rng.uniform(0.25, 0.6)
        else:
            x = np.linspace(-1, 1, width)
            top = rng.uniform(0.03, 0.12) * np.sqrt(np.clip(1 - x * x, 0, 1)) + 0.01
            col = _hsv(rng.uniform(0.22, 0.36), rng.uniform(0.4, 0.7), 1.0) * rng.uniform(0.08, 0.2)
        n = min(width, SKYLINE_BINS - k)
        skyline[k:k + n] = top[:n]
        skyline_rgb[k:k + n] = col * e_h / np.pi
        k += n
    if rng.random() < 0.3:  # open view: no skyline
        skyline[:] = 0.0
    return dl


LUMA = np.array([0.2126, 0.7152, 0.0722])


def scene_daylight(scene) -> Daylight | None:
    """The daylight of a generated scene, drawn from its seed and ``[lighting]`` config
    (one per scene: every trajectory of a house is shot on the same afternoon, so one
    loaded renderer and light grid serve them all); None if daylight is off, the scene has
    no windows or it is imported."""
    from panosuncg.scenes.config import LightingConfig

    meta = scene.meta
    if "seed" not in meta or not scene.windows or not scene.rooms:
        return None
    cfg = LightingConfig.model_validate(meta.get("config", {}).get("lighting", {}))
    if not cfg.daylight:
        return None
    rng = np.random.Generator(np.random.PCG64([int(meta["seed"]), 7]))
    return draw_daylight(rng, cfg.sun_elevation, cfg.overcast_probability, cfg.sky_radiance * cfg.exposure,
                         cfg.sun_irradiance * cfg.exposure)


def lamp_scales(scene) -> tuple[float, float]:
    """(scale of lamps in rooms with windows, in rooms without): the exposure, times
    ``lamps_in_daylight`` for windowed rooms under daylight."""
    from panosuncg.scenes.config import LightingConfig

    if "config" not in scene.meta:  # imported: the file's emission as it is
        return 1.0, 1.0
    cfg = LightingConfig.model_validate(scene.meta["config"].get("lighting", {}))
    day = scene_daylight(scene) is not None
    return cfg.exposure * (cfg.lamps_in_daylight if day else 1.0), cfg.exposure
