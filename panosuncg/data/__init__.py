"""Reading built datasets: the PyTorch snippet dataset, layout helpers and the checker.

See :class:`PanoSequenceDataset` for the item format, :mod:`panosuncg.data.manifest`
for the layout helpers and :func:`check_dataset` for ``panosuncg check``.
"""

from panosuncg.data.dataset import PanoSequenceDataset
from panosuncg.data.manifest import (
    frame_path,
    list_frames,
    read_manifest,
    read_split_file,
    scene_trajectories,
    split_scenes,
)
from panosuncg.data.transforms import resize_image, resize_nearest

__all__ = [n for n in dir() if not n.startswith("_")]
