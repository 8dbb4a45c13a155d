"""Spherical geometry: equirect and cubemap projections, Psi/xi warps, cube padding, poses.

Conventions are SPEC sections 1-4: OpenCV camera frame, range depth, faces in the
paper's order (back, down, front, left, right, up), poses T_ab mapping b to a.
"""

from panosuncg.geometry.cubemap import (
    FACES,
    FRONT,
    cube_pixel_weights,
    cube_to_equi,
    cube_to_equi_np,
    equi_to_cube,
    equi_to_cube_np,
    face_rays,
    face_rotations,
    face_rotations_np,
    rays_to_cube,
    sample_cube,
)
from panosuncg.geometry.equirect import (
    angles_to_pixels,
    angles_to_rays,
    cos_latitude_weights,
    equirect_rays,
    pixel_grid_angles,
    pixels_to_angles,
    rays_to_angles,
    rays_to_pixels,
    sample_equirect,
)
from panosuncg.geometry.padding import CubePad, cube_pad
from panosuncg.geometry.projection import (
    depth_to_points_cube,
    depth_to_points_equi,
    warp_cube,
    warp_equi,
)
from panosuncg.geometry.transforms import (
    axis_angle_to_matrix,
    invert_pose,
    invert_pose_np,
    level_camera_rotation,
    make_pose,
    matrix_to_axis_angle,
    matrix_to_pose_vec,
    matrix_to_quaternion,
    pose_vec_to_matrix,
    poses_to_tum,
    read_tum,
    relative_pose,
    relative_pose_np,
    rotation_angle,
    transform_points,
    tum_to_poses,
    write_tum,
)

__all__ = [n for n in dir() if not n.startswith("_")]
