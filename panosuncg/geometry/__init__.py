"""Spherical geometry: equirect and cubemap projections, Psi/xi warps, cube padding, poses.

Conventions are SPEC sections 1-4: OpenCV camera frame, range depth, faces in the
paper's order (back, down, front, left, right, up), poses T_ab mapping b to a.

Names are imported from their submodule on first use (PEP 562), so numpy-only users
(``from panosuncg.geometry import read_tum``: the trajectory planner, the file tools,
the renderer) do not pay torch's ~2 s import.
"""

from __future__ import annotations

from panosuncg._lazy import lazy_exports

__all__ = [
    "CubePad", "FACES", "FRONT", "angles_to_pixels", "angles_to_rays", "axis_angle_to_matrix",
    "cos_latitude_weights", "cube_pad", "cube_pixel_weights", "cube_to_equi", "cube_to_equi_np",
    "depth_to_points_cube", "depth_to_points_equi", "equi_to_cube", "equi_to_cube_np",
    "equirect_rays", "euler_to_matrix", "face_rays", "face_rotations", "face_rotations_np",
    "invert_pose", "invert_pose_np", "level_camera_rotation", "make_pose",
    "matrix_to_axis_angle", "matrix_to_pose_vec", "matrix_to_quaternion", "pixel_grid_angles",
    "pixels_to_angles", "pose_vec_to_matrix", "poses_to_tum", "rays_to_angles", "rays_to_cube",
    "rays_to_pixels", "read_tum", "relative_pose", "relative_pose_np", "rotation_angle",
    "sample_cube", "sample_equirect", "se3_exp", "se3_log", "transform_points", "tum_to_poses",
    "warp_cube", "warp_equi", "write_tum",
]
__getattr__, __dir__ = lazy_exports(globals(), {
    "cubemap": ("FACES", "FRONT", "cube_pixel_weights", "cube_to_equi", "cube_to_equi_np", "equi_to_cube",
                "equi_to_cube_np", "face_rays", "face_rotations", "face_rotations_np", "rays_to_cube", "sample_cube"),
    "equirect": ("angles_to_pixels", "angles_to_rays", "cos_latitude_weights", "equirect_rays", "pixel_grid_angles",
                 "pixels_to_angles", "rays_to_angles", "rays_to_pixels", "sample_equirect"),
    "padding": ("CubePad", "cube_pad"),
    "projection": ("depth_to_points_cube", "depth_to_points_equi", "warp_cube", "warp_equi"),
    "transforms": ("axis_angle_to_matrix", "euler_to_matrix", "invert_pose", "matrix_to_axis_angle", "matrix_to_pose_vec",
                   "matrix_to_quaternion", "pose_vec_to_matrix", "relative_pose", "rotation_angle", "se3_exp", "se3_log",
                   "transform_points"),
    "poses": ("invert_pose_np", "level_camera_rotation", "make_pose", "poses_to_tum", "read_tum", "relative_pose_np",
              "tum_to_poses", "write_tum"),
})
