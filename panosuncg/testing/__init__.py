"""The test kit: synthetic rooms, datasets and submissions for tests, benchmarks and demos.

- :mod:`~panosuncg.testing.rooms`: analytic box rooms (world z up, metres): :func:`box_rooms`
  (a grid of rooms as one trimesh, for the planner), :func:`closed_room` (one room with
  thick walls, for the importer), :func:`box_room` / :func:`box_room_mitsuba`
  (one labelled room as meshes / a Mitsuba scene dict), :func:`textured_box_room`;
- :mod:`~panosuncg.testing.datasets`: built datasets in the SPEC section 5 layout:
  :func:`write_tiny_dataset` (rendered with Mitsuba; :func:`shared_tiny_dataset` once per
  test run, :func:`copy_dataset`, :func:`rehash`, :func:`write_manifest`) and
  :func:`write_room_dataset` (analytic rooms, no Mitsuba);
- :mod:`~panosuncg.testing.submissions`: the scorer's inputs (base install only):
  :func:`write_gt_dataset` (ground-truth depth and poses), :func:`write_submission`,
  :func:`synthetic_depth`, :func:`synthetic_poses`.

Names are loaded on first use: the submissions need neither torch nor Mitsuba.
"""

from __future__ import annotations

from panosuncg._lazy import lazy_exports

__all__ = [
    "box_room", "box_room_mitsuba", "box_rooms", "closed_room", "copy_dataset", "rehash", "shared_tiny_dataset",
    "synthetic_depth", "synthetic_poses", "textured_box_room", "write_gt_dataset", "write_manifest",
    "write_room_dataset", "write_submission", "write_tiny_dataset",
]
__getattr__, __dir__ = lazy_exports(globals(), {
    "rooms": ("box_room", "box_room_mitsuba", "box_rooms", "closed_room", "textured_box_room"),
    "datasets": ("copy_dataset", "rehash", "shared_tiny_dataset", "write_manifest", "write_room_dataset",
                 "write_tiny_dataset"),
    "submissions": ("synthetic_depth", "synthetic_poses", "write_gt_dataset", "write_submission"),
})
