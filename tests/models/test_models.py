"""Baseline networks and losses: cube padding inside the nets, warps, pose consistency, gradients."""

import math

import pytest
import torch
import torch.nn.functional as F

from panosuncg import geometry as G
from panosuncg.models.losses import (
    LossWeights,
    compute_losses,
    photometric_error,
    pose_consistency_loss,
    ssim_error,
)
from panosuncg.models.networks import DepthPoseModel, DispNet, conv, face_poses_to_panorama
from panosuncg.models.synthetic import SyntheticRoomDataset

torch.set_num_threads(1)


def smooth_field(d: torch.Tensor) -> torch.Tensor:
    x, y, z = d.unbind(-1)
    return torch.stack([0.5 + 0.4 * x, 0.5 + 0.3 * y * z + 0.2 * z, 0.5 + 0.25 * torch.sin(2 * x + y)], -1)


@pytest.mark.parametrize("mode", ["cube", "equi"])
def test_constant_field_stays_constant_through_dispnet(mode):
    torch.manual_seed(0)
    net = DispNet(mode, width_mult=0.25, levels=4, pad="circular" if mode == "equi" else None)
    x = torch.full((6, 3, 16, 16) if mode == "cube" else (1, 3, 16, 32), 0.3)
    with torch.no_grad():
        for d in net(x):
            assert (d.max() - d.min()) < 1e-5 * d.abs().mean()
    # the same layers with zero padding would not keep it constant
    zero = torch.nn.Conv2d(3, 4, 3, padding=1)
    with torch.no_grad():
        y = zero(x)
    assert (y.amax((0, 2, 3)) - y.amin((0, 2, 3))).max() > 1e-3


def test_smooth_field_stays_continuous_across_faces():
    w = 16
    field = smooth_field(G.face_rays(w)).permute(0, 3, 1, 2).contiguous()  # [6, 3, w, w]
    layer = conv("cube", 3, 3, 3, act=None)
    with torch.no_grad():
        layer[1].weight.zero_()
        for c in range(3):
            layer[1].weight[c, c] = 1 / 9
        layer[1].bias.zero_()
        out = layer(field)
    interior = (out[:, :, :, 1:] - out[:, :, :, :-1]).abs().max()
    back, down, front, left, right, up = range(6)
    seams = [
        out[front, :, :, -1] - out[right, :, :, 0],  # front-right meets right-left
        out[left, :, :, -1] - out[front, :, :, 0],
        out[front, :, 0, :] - out[up, :, -1, :],  # front-top meets up-bottom
        out[front, :, -1, :] - out[down, :, 0, :],
        out[right, :, :, -1] - out[back, :, :, 0],
    ]
    for s in seams:
        assert s.abs().max() < 1.5 * interior


def _gt_disp(model: DepthPoseModel, depth: torch.Tensor) -> torch.Tensor:
    lo, hi = 1 / model.max_depth, 1 / model.min_depth
    return (1 / depth - lo) / (hi - lo)


class OracleModel(DepthPoseModel):
    """DispNet replaced by the ground-truth depth (every scale at full resolution)."""

    def set_depth(self, depth):
        self.gt = _gt_disp(self, depth)

    def depth(self, tgt):
        return [self.gt] * 4


def _oracle_losses(mode: str, height: int, errors: list[float]) -> tuple[list[float], float]:
    ds = SyntheticRoomDataset(n_scenes=1, frames=3, height=height, mode=mode, seed=3)
    item = ds[0]
    rgb, pose = item["rgb"][None], item["pose_gt"][None]
    model = OracleModel("cube" if mode == "cube" else "equi", 2, 0.25, 4)
    model.set_depth(item["depth"][None])
    losses = []
    for err in errors:
        noise = G.pose_vec_to_matrix(torch.tensor([err, -err, err / 2, err / 4, err / 3, -err / 5]))
        with torch.no_grad():
            losses.append(float(compute_losses(model, rgb, LossWeights(exp=0.0), pose_override=noise @ pose)["rec"]))
    return losses, float((rgb[:, 0] - rgb[:, 1]).abs().mean())


@pytest.mark.parametrize("mode", ["cube", "equirect"])
def test_photometric_loss_zero_for_true_warp_and_grows_with_pose_error(mode):
    losses, image_diff = _oracle_losses(mode, 64, [0.0, 0.02, 0.05, 0.1])
    assert losses[0] < 0.25 * image_diff  # correct warp: only interpolation error remains
    assert all(a < b for a, b in zip(losses, losses[1:], strict=False))
    finer, _ = _oracle_losses(mode, 128, [0.0])
    assert finer[0] < 0.6 * losses[0]  # ... and it shrinks with resolution


@pytest.mark.parametrize("mode", ["cube", "equirect"])
def test_full_res_warps_coarse_disparities_at_the_input_resolution(mode):
    ds = SyntheticRoomDataset(n_scenes=1, frames=3, height=32, mode=mode, seed=3)
    item = ds[0]
    rgb, pose = item["rgb"][None], item["pose_gt"][None]
    model = OracleModel("cube" if mode == "cube" else "equi", 2, 0.25, 4)
    model.set_depth(item["depth"][None])
    rec = {}
    for full in (False, True):
        with torch.no_grad():
            rec[full] = float(compute_losses(model, rgb, LossWeights(exp=0.0, full_res=full), pose_override=pose)["rec"])
    assert rec[True] == pytest.approx(rec[False], rel=1e-5)  # full-resolution maps: upsampling is the identity
    def pyramid(gt):  # [..., h, w] -> the four scales' area means
        return [F.avg_pool2d(gt.flatten(0, -3), 2**s).reshape(*gt.shape[:-2], gt.shape[-2] // 2**s, -1) for s in range(4)]

    model.depth = lambda tgt: pyramid(model.gt)
    with torch.no_grad():
        coarse = float(compute_losses(model, rgb, LossWeights(exp=0.0, full_res=True), pose_override=pose)["rec"])
    assert coarse < 2 * rec[True]  # coarse true depth, upsampled, still warps nearly right at full resolution


def test_ssim_error_zero_for_identical_images():
    x = torch.rand(6, 3, 8, 8)
    assert ssim_error(x, x, "cube").max() < 1e-4
    assert ssim_error(x, torch.rand(6, 3, 8, 8), "cube").mean() > 0.1
    assert photometric_error(x[None], x[None], "cube", use_ssim=True).max() < 1e-4


def test_face_pose_mapping_is_conjugation_by_face_rotations():
    torch.manual_seed(0)
    vec = torch.randn(1, 6, 2, 6) * 0.1
    mapped = G.pose_vec_to_matrix(face_poses_to_panorama(vec))
    E = torch.eye(4).repeat(6, 1, 1)
    E[:, :3, :3] = G.face_rotations()
    expected = E[None, :, None] @ G.pose_vec_to_matrix(vec) @ G.invert_pose(E)[None, :, None]
    assert torch.allclose(mapped, expected, atol=1e-5)


def test_pose_consistency_zero_for_consistent_faces():
    torch.manual_seed(0)
    pano = torch.randn(3, 1, 2, 6) * 0.05  # one motion per (batch, source) in the panorama frame
    E = G.face_rotations()
    # the same motion seen from each face: t_f = E_f^T t, r_f = E_f^T r
    faces = torch.cat([torch.einsum("fba,nsb->nfsa", E, pano[:, 0, :, :3]), torch.einsum("fba,nsb->nfsa", E, pano[:, 0, :, 3:])], -1)
    consistent = face_poses_to_panorama(faces)
    assert torch.allclose(consistent, pano.expand(-1, 6, -1, -1), atol=1e-6)
    assert pose_consistency_loss(consistent) < 1e-5
    noisy = consistent + 0.01 * torch.randn_like(consistent)
    assert pose_consistency_loss(noisy) > 0.005


@pytest.mark.parametrize(
    "mode,single,flags",
    [("cube", False, {}), ("cube", True, {"ssim": True, "min_reproj": True, "automask": True, "full_res": True}), ("equi", False, {"ssim": True})],
)
def test_gradients_reach_both_networks(mode, single, flags):
    torch.manual_seed(0)
    model = DepthPoseModel(mode, 2, 0.25, 4, single_pose=single)
    shape = (2, 3, 6, 3, 16, 16) if mode == "cube" else (2, 3, 3, 16, 32)
    rgb = torch.rand(shape)
    parts = compute_losses(model, rgb, LossWeights(**flags))
    assert set(parts) == {"loss", "rec", "pose", "sm", "exp"}
    parts["loss"].backward()
    for net in (model.dispnet, model.posenet):
        grads = [p.grad for p in net.parameters()]
        assert all(g is not None and torch.isfinite(g).all() for g in grads)
        assert sum(float(g.abs().sum()) for g in grads) > 0
    assert model.posenet.pose_pred.weight.grad.abs().sum() > 0
    assert model.dispnet.disp["0"][1].weight.grad.abs().sum() > 0
    if mode == "cube" and not single:
        assert parts["pose"] > 0


def test_depth_range_and_pose_shapes():
    model = DepthPoseModel("cube", 2, 0.25, 4, min_depth=0.1, max_depth=20.0)
    assert math.isclose(float(model.disp_to_depth(torch.tensor(0.0))), 20.0, rel_tol=1e-5)
    assert math.isclose(float(model.disp_to_depth(torch.tensor(1.0))), 0.1, rel_tol=1e-5)
    out = model.pose(torch.rand(1, 6, 3, 16, 16), torch.rand(1, 2, 6, 3, 16, 16))
    assert out["pose"].shape == (1, 2, 4, 4) and out["face_pose_vec"].shape == (1, 6, 2, 6)
    assert torch.allclose(out["pose_vec"], out["face_pose_vec"].mean(1))


def test_depth_norm_makes_self_supervised_loss_scale_free():
    ds = SyntheticRoomDataset(n_scenes=1, frames=3, height=32, mode="cube", seed=1)
    item = ds[0]
    model = OracleModel("cube", 2, 0.25, 4)
    with torch.no_grad():
        model.posenet.pose_pred.bias[:3] = 10.0  # a predicted translation of ~0.1 per face
    rec = {}
    for norm in (True, False):
        for scale in (1.0, 3.0):
            model.set_depth(item["depth"][None] * scale)
            with torch.no_grad():
                rec[norm, scale] = float(compute_losses(model, item["rgb"][None], LossWeights(exp=0.0, depth_norm=norm))["rec"])
    assert rec[True, 1.0] == pytest.approx(rec[True, 3.0], rel=1e-4)
    assert rec[False, 1.0] != pytest.approx(rec[False, 3.0], rel=1e-3)


def test_centered_disparity_pins_each_panoramas_mean_logit():
    torch.manual_seed(0)
    model = DepthPoseModel("cube", 2, 0.25, 4, center_disp=True)
    with torch.no_grad():
        model.dispnet.disp["0"][1].bias += 5.0  # a drifted level has no effect
        disp = model.depth(torch.rand(2, 6, 3, 16, 16))[0]
    logit = torch.logit(disp.double()).flatten(1)
    assert torch.allclose(logit.mean(1), torch.full((2,), model.dispnet.init_logit, dtype=torch.float64), atol=1e-4)
    assert logit.std(1).min() > 0  # structure is kept
