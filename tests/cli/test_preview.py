"""Pictures: contact sheets and fused point clouds (world coordinates prove the poses)."""

import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from panosuncg.fileio import read_png
from panosuncg.geometry import read_tum
from panosuncg.preview import contact_sheet, export_pointcloud, first_trajectory, frame_points


def test_contact_sheet_is_a_picture(tiny_dataset, tmp_path):
    scene, traj = first_trajectory(tiny_dataset)
    out = contact_sheet(tiny_dataset, scene, traj, tmp_path / "sheet.png", max_frames=3)
    img = read_png(out)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 600
    assert img[..., :3].std() > 10  # not a blank canvas


def test_fused_frames_overlap_in_the_world_only_with_the_right_poses(tiny_dataset, tmp_path):
    scene, traj = first_trajectory(tiny_dataset)
    p0, _ = frame_points(tiny_dataset, scene, traj, 0)
    p3, c3 = frame_points(tiny_dataset, scene, traj, 3)
    right = np.median(cKDTree(p0).query(p3)[0])
    # the same depth placed with a wrong pose: frame 3's tilted by 10 degrees about world x
    _, T = read_tum(tiny_dataset / scene / traj / "poses.txt")
    local = (p3 - T[3, :3, 3]) @ T[3, :3, :3]
    yaw = Rotation.from_euler("x", 10, degrees=True).as_matrix()
    wrong = np.median(cKDTree(p0).query(local @ (yaw @ T[3, :3, :3]).T + T[3, :3, 3])[0])
    assert right < 0.06 and wrong > 2 * right, (right, wrong)
    n = export_pointcloud(tiny_dataset, scene, traj, [0, 3], tmp_path / "fused.ply", stride=2)
    cloud = trimesh.load(tmp_path / "fused.ply")
    assert len(cloud.vertices) == n > 0 and cloud.colors.shape[0] == n
