"""panosuncg: procedural PanoSUNCG-style 360-degree indoor video datasets.

Stages, one subpackage each, in the order data flows (a stage imports only earlier ones):
``scenes`` (procedural and imported scenes, free space) -> ``trajectories`` (camera paths,
noisy poses) -> ``render`` (a Mitsuba scene + a pose -> arrays) -> ``dataset`` (build,
runners, config, manifest, check, PyTorch reader) -> ``models`` (the ACCV 2018 baseline)
-> ``scoring`` (submission validation and metrics) -> ``cli`` (the ``panosuncg`` command).
Shared below them: ``config`` (one loader for presets and files), ``geometry`` (spherical
projections, cube padding, rigid transforms), ``fileio``, ``errors``; ``testing`` is the
test kit (box rooms, synthetic datasets and submissions).
Conventions are fixed in SPEC.md (z-up world, OpenCV camera, range depth).
"""

__version__ = "0.1.0"

from panosuncg.errors import PanosuncgError  # noqa: E402

__all__ = ["PanosuncgError", "__version__"]
