"""panosuncg: procedural PanoSUNCG-style 360-degree indoor video datasets.

Stages, one subpackage each: ``scenes`` (procedural and imported scenes),
``trajectories`` (camera paths, noisy poses), ``render`` (Mitsuba 3 passes and the
dataset builder), ``data`` (PyTorch reader, dataset checker), ``geometry``
(spherical projections, cube padding, rigid transforms), ``models`` (the ACCV 2018
baseline), ``bench`` (submission scoring), ``cli`` (the ``panosuncg`` command).
Conventions are fixed in SPEC.md (z-up world, OpenCV camera, range depth).
"""

__version__ = "0.1.0"

from panosuncg.errors import PanosuncgError  # noqa: E402

__all__ = ["PanosuncgError", "__version__"]
