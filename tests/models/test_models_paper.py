"""Issue 22's defects of the baseline against the paper, each pinned by a test."""

import json

import numpy as np
import pytest
import torch

from panosuncg import geometry as G
from panosuncg.models.losses import LossWeights, compute_losses, smoothness_loss
from panosuncg.models.networks import DepthPoseModel, DispNet
from panosuncg.models.options import load_config
from panosuncg.models.predict import predict_pair_poses
from panosuncg.models.synthetic import Room, render_frame
from panosuncg.models.trainer import build_model

torch.set_num_threads(1)


# ---------------------------------------------------------------- smoothness over the panorama


def test_smoothness_sees_one_face_scaled_against_the_others():
    disp = torch.full((1, 6, 1, 16, 16), 0.3)
    assert float(smoothness_loss(disp, "cube")) == pytest.approx(0.0, abs=1e-7)
    scaled = disp.clone()
    scaled[:, 2] *= 2  # one face twice as near: a jump at its four edges
    assert float(smoothness_loss(scaled, "cube")) > 0.01


def test_smoothness_of_a_disparity_continuous_across_faces_has_no_seam_penalty():
    from panosuncg.models.losses import smoothness_map

    for seed in range(2):
        _, depth = render_frame(Room(seed, 2), 0, "cube", 64)  # analytic box room, faces 32 x 32
        m = smoothness_map((1 / depth)[None], "cube")[:, 0]  # [6, w, w]
        ring = torch.zeros(m.shape[-2:], dtype=torch.bool)
        ring[[0, -1], :] = ring[:, [0, -1]] = True
        # face-edge pixels (whose stencil reads the neighbour face) cost what interior pixels do
        assert float(m[:, ring].mean()) < 1.5 * float(m[:, ~ring].mean())
        assert float(smoothness_loss((1 / depth)[None], "cube")) == pytest.approx(float(m.mean()), rel=1e-6)


# ---------------------------------------------------------------- poses at the training stride


def _curved_path(n: int) -> np.ndarray:
    k = np.arange(n)
    pos = np.column_stack([0.1 * k + 0.004 * k**1.5, 0.02 * np.sin(0.3 * k), np.full(n, 1.5)])
    return G.make_pose(G.level_camera_rotation(0.05 * k + 0.002 * k**2), pos)


class StrideOracle:
    """A PoseNet 'trained at stride s': it returns the true motion to the frames s before
    and after the target, whatever source frames it is given (frame indices as input)."""

    def __init__(self, T_wc: np.ndarray, stride: int):
        self.T = torch.as_tensor(T_wc)
        self.stride = stride

    def pose(self, tgt, src):
        i = tgt[:, 0].long()
        n = len(self.T)
        out = [G.invert_pose(self.T[(i + o).clamp(0, n - 1)]) @ self.T[i] for o in (-self.stride, self.stride)]
        return {"pose": torch.stack(out, 1)}


def _rpe(rel_pred: np.ndarray, rel_gt: np.ndarray) -> tuple[float, float]:
    E = np.linalg.inv(rel_gt) @ rel_pred
    ang = np.degrees(np.linalg.norm(G.matrix_to_axis_angle(torch.as_tensor(E[:, :3, :3])).numpy(), axis=-1))
    return float(np.linalg.norm(E[:, :3, 3], axis=-1).mean()), float(ang.mean())


@pytest.mark.parametrize("stride", [2, 3])
def test_consecutive_poses_of_a_stride_s_model_are_as_good_as_at_stride_s(stride):
    n = 14
    T = _curved_path(n)
    model = StrideOracle(T, stride)
    frames = torch.arange(n, dtype=torch.float64)[:, None]  # the oracle's "images" are frame indices
    rel = predict_pair_poses(model, frames, snippet=3, stride=stride).numpy()  # T_{i+1, i}
    gt = np.linalg.inv(T[1:]) @ T[:-1]
    step_t = np.linalg.norm(gt[:, :3, 3], axis=-1).mean()
    step_r = np.degrees(np.linalg.norm(G.matrix_to_axis_angle(torch.as_tensor(gt[:, :3, :3])).numpy(), axis=-1)).mean()
    rpe_t, rpe_r = _rpe(rel, gt)
    # exact at stride s; consecutive frames only lose the constant-velocity approximation
    assert rpe_t < 0.05 * step_t and rpe_r < 0.1 * step_r
    # chained back to stride s, the consecutive poses reproduce the stride-s motions
    chained = np.stack([np.linalg.multi_dot(list(rel[j : j + stride][::-1])) for j in range(n - stride)])
    gt_s = np.linalg.inv(T[stride:]) @ T[:-stride]
    assert _rpe(chained, gt_s)[0] < 0.05 * np.linalg.norm(gt_s[:, :3, 3], axis=-1).mean()


def test_se3_root_of_a_constant_motion_is_exact():
    from panosuncg.models.predict import consecutive_from_stride

    step = G.pose_vec_to_matrix(torch.tensor([0.1, -0.02, 0.05, 0.03, -0.2, 0.1], dtype=torch.float64))
    T3 = torch.linalg.matrix_power(step, 3)
    rel = consecutive_from_stride(T3.expand(4, 4, 4), 3)  # 4 windows of 3 -> 6 intervals
    assert rel.shape == (6, 4, 4) and torch.allclose(rel, step.expand(6, 4, 4), atol=1e-10)
    assert torch.allclose(G.se3_exp(G.se3_log(T3)), T3, atol=1e-12)


# ---------------------------------------------------------------- EQUI padding, w/o L_pose


def test_equi_is_zero_padded_as_in_the_paper_and_equi_circular_wraps():
    torch.manual_seed(0)
    paper, circ = (build_model(load_config("tiny", variant=v, height=32)) for v in ("equi", "equi_circular"))
    assert load_config("equi").equi_pad == "zero" and load_config("equi_circular").equi_pad == "circular"
    pads = {name: {type(m).__name__ for m in net.dispnet.modules()} for name, net in (("equi", paper), ("circ", circ))}
    assert "ZeroPad2d" in pads["equi"] and "EquiPad" not in pads["equi"]
    assert "EquiPad" in pads["circ"] and "ZeroPad2d" not in pads["circ"]
    circ.load_state_dict(paper.state_dict())  # same parameters, only the padding differs
    x = torch.rand(1, 3, 32, 64)
    rolled = torch.roll(x, 16, dims=-1)  # a yaw by a quarter turn: circular padding is equivariant to it
    with torch.no_grad():
        d, dr = circ.dispnet(x)[0], circ.dispnet(rolled)[0]
        z, zr = paper.dispnet(x)[0], paper.dispnet(rolled)[0]
    assert torch.allclose(torch.roll(d, 16, dims=-1), dr, atol=1e-5)
    assert (torch.roll(z, 16, dims=-1) - zr).abs().max() > 1e-4  # zero padding sees the seam


def test_without_pose_consistency_each_face_is_warped_by_its_own_motion():
    torch.manual_seed(0)
    model = DepthPoseModel("cube", 2, 0.25, 4)
    rgb = torch.rand(1, 3, 6, 3, 16, 16)
    out = model.pose(rgb[:, 1], rgb[:, [0, 2]])
    assert out["face_pose"].shape == (1, 2, 6, 4, 4)
    assert torch.allclose(out["face_pose"][0, :, 2], G.pose_vec_to_matrix(out["face_pose_vec"][0, 2]), atol=1e-6)
    # the warp moves each face by its own pose: perturbing one face's pose changes only that face
    src, depth = torch.rand(2, 6, 3, 16, 16), torch.full((2, 6, 1, 16, 16), 2.0)
    T = G.pose_vec_to_matrix(torch.zeros(2, 6, 6))
    T2 = T.clone()
    T2[:, 4] = G.pose_vec_to_matrix(torch.tensor([0.3, 0.0, 0.0, 0.0, 0.2, 0.0]))
    a, b = G.warp_cube(src, depth, T), G.warp_cube(src, depth, T2)
    changed = (a - b).abs().amax((0, 2, 3, 4))
    assert changed[4] > 0.05 and torch.all(changed[[0, 1, 2, 3, 5]] == 0)
    # one shared [B, 4, 4] motion is the same as six equal face motions
    one = G.pose_vec_to_matrix(torch.tensor([[0.1, 0.0, 0.05, 0.0, 0.1, 0.0]] * 2))
    assert torch.allclose(G.warp_cube(src, depth, one), G.warp_cube(src, depth, one[:, None].expand(2, 6, 4, 4)), atol=1e-6)
    # and the loss of the no_pose_consistency variant uses the face motions: it differs from the averaged warp
    w_avg, w_face = LossWeights(pose=0.0, exp=0.0), LossWeights(pose=0.0, exp=0.0, face_warp=True)
    with torch.no_grad():
        l_avg = float(compute_losses(model, rgb, w_avg)["rec"])
        l_face = float(compute_losses(model, rgb, w_face)["rec"])
    assert l_avg != pytest.approx(l_face, rel=1e-7)
    assert load_config("no_pose_consistency").face_warp and not load_config("full").face_warp


# ---------------------------------------------------------------- the paper config and the switches


def test_paper_config_switches_every_departure_off():
    cfg = load_config("paper")
    assert (cfg.ssim, cfg.depth_norm, cfg.center, cfg.init_disp, cfg.fb_average) == (False, False, False, False, False)
    assert (cfg.pose_warmup_steps, cfg.sm_ramp_steps, cfg.incremental.stall_steps, cfg.stride) == (0, 0, 0, 1)
    assert (cfg.activation, cfg.decoder, cfg.rotation) == ("relu", "deconv", "euler")
    model = build_model(cfg)
    kinds = {type(m).__name__ for m in model.modules()}
    assert "ConvTranspose2d" in kinds and "ELU" not in kinds
    assert not model.dispnet.center
    rgb = torch.rand(1, 3, 6, 3, 32, 32)
    with torch.no_grad():
        parts = compute_losses(model, rgb, LossWeights(ssim=False, depth_norm=False))
    assert torch.isfinite(parts["loss"])


def test_euler_rotation_matches_sfmlearner_convention():
    a = torch.tensor([0.1, -0.2, 0.3], dtype=torch.float64)
    R = G.euler_to_matrix(a)
    rx = G.axis_angle_to_matrix(torch.tensor([0.1, 0, 0], dtype=torch.float64))
    ry = G.axis_angle_to_matrix(torch.tensor([0, -0.2, 0], dtype=torch.float64))
    rz = G.axis_angle_to_matrix(torch.tensor([0, 0, 0.3], dtype=torch.float64))
    assert torch.allclose(R, rx @ ry @ rz, atol=1e-12)


def test_relu_dispnet_and_deconv_decoder_keep_the_output_shapes():
    net = DispNet("cube", width_mult=0.25, levels=4, act="relu", decoder="deconv")
    out = net(torch.rand(6, 3, 16, 16))
    assert [tuple(d.shape) for d in out] == [(6, 1, 16 // 2**s, 16 // 2**s) for s in range(4)]


def test_noisy_pose_gt_at_a_larger_scale_and_validation_curves(tmp_path):
    from panosuncg.models.trainer import Trainer
    from panosuncg.testing import write_room_dataset
    from panosuncg.trajectories.noise import noisy_poses

    ds = write_room_dataset(tmp_path / "ds", {"train": 1, "val": 1}, frames=5, height=32)
    cfg = load_config("tiny", variant="noisy_pose_gt", dataset=str(ds), noise_scale=10.0, max_steps=2, val_every=1,
                      val_items=2, stride=1, pose_warmup_steps=0)
    trainer = Trainer(cfg, tmp_path / "run")
    batch = next(iter(trainer._epoch_loader()))
    T = trainer._pose_override(batch)
    meta = json.loads((ds / batch["scene"][0] / "traj_00" / "trajectory.json").read_text())
    _, gt = G.read_tum(ds / batch["scene"][0] / "traj_00" / "poses.txt")
    chain = noisy_poses(gt, np.arange(len(gt)) / meta["fps"], meta["noise_model"]["seed"], 10.0)
    f = batch["frames"][0].numpy()
    assert torch.allclose(T[0].double(), torch.from_numpy(np.linalg.inv(chain[f]) @ chain[f[1]]), atol=1e-5)
    assert not torch.allclose(T[0], batch["pose_noisy"][0], atol=1e-4)  # the built file is at scale 1
    chain1 = noisy_poses(gt, np.arange(len(gt)) / meta["fps"], meta["noise_model"]["seed"], 1.0)
    pair = torch.from_numpy(np.linalg.inv(chain1[f]) @ chain1[f[1]]).float()
    assert torch.allclose(batch["pose_noisy"][0], pair, atol=1e-5)  # (target, source) pairs of poses_noisy.txt
    trainer.train(progress=False)
    rows = (tmp_path / "run" / "val_log.csv").read_text().splitlines()
    assert rows[0].split(",") == ["step", "elapsed_s", "loss", "rec", "abs_rel", "rpe_t", "rpe_r"] and len(rows) == 3
    assert all(np.isfinite(float(x)) for x in rows[-1].split(","))
