"""Benchmark harness: metric definitions, pose errors against evo, end-to-end scoring, reports."""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from panosuncg.errors import PanosuncgError
from panosuncg.geometry import cube_to_equi_np, equi_to_cube_np, make_pose
from panosuncg.scoring import Report, image_metrics, leaderboard_markdown, rank, score
from panosuncg.scoring.metrics import NAMES
from panosuncg.scoring.pose import ate_errors, lsq_scale, rpe, scale_positions, umeyama_sim3
from panosuncg.testing import synthetic_poses, write_gt_dataset, write_submission


def m(values: np.ndarray) -> dict[str, float]:
    return dict(zip(NAMES, values, strict=True))


# ---------------------------------------------------------------- depth metrics by hand

G = np.array([[1.0, 2.0], [4.0, 0.0]], np.float32)  # the 0 is invalid
P = np.array([[2.0, 2.0], [2.0, 7.0]], np.float32)


def test_hand_computed_values_align_none():
    v = m(image_metrics(P, G, align="none", seam_cols=1)[0])
    ln2 = math.log(2.0)
    # valid: p = (2, 2, 2), g = (1, 2, 4)
    assert v["abs_rel"] == pytest.approx((1 + 0 + 0.5) / 3)
    assert v["sq_rel"] == pytest.approx((1 + 0 + 1) / 3)
    assert v["rmse"] == pytest.approx(math.sqrt(5 / 3))
    assert v["rmse_log"] == pytest.approx(ln2 * math.sqrt(2 / 3))  # natural log, not log10
    assert v["log10"] == pytest.approx(2 * math.log10(2) / 3)
    assert v["silog"] == pytest.approx(100 * ln2 * math.sqrt(2 / 3))  # mean(d) = 0
    assert (v["delta1"], v["delta2"], v["delta3"]) == pytest.approx((1 / 3, 1 / 3, 1 / 3))  # ratio 2 > 1.25^3
    assert (v["delta_1.05"], v["delta_1.10"]) == pytest.approx((1 / 3, 1 / 3))


def test_delta_thresholds_are_strict_and_use_both_ratios():
    g = np.array([[1.0, 1.0, 1.0, 1.0]], np.float32)
    p = np.array([[1.25, 0.8, 1.2, 1.0 / 1.2]], np.float32)
    v = m(image_metrics(p, g, align="none")[0])
    # max(p/g, g/p): 1.25 (not < 1.25), 1.25 (from g/p), 1.2, 1.2
    assert v["delta1"] == pytest.approx(0.5)
    assert v["delta2"] == 1.0


def test_median_alignment_happens_before_clamping():
    g = np.array([[1.0, 2.0, 4.0]], np.float32)
    p = 10 * g  # a perfect prediction up to scale, beyond max_depth before alignment
    v, ratio = image_metrics(p, g, align="median", max_depth=10.0)
    assert ratio == pytest.approx(0.1)
    assert m(v)["abs_rel"] == pytest.approx(0.0, abs=1e-7)  # clamping first would give 0.5


def test_median_of_even_count_is_mean_of_middle_values():
    g = np.array([[1.0, 2.0, 3.0, 10.0]], np.float32)
    p = np.array([[1.0, 1.0, 1.0, 1.0]], np.float32)
    _, ratio = image_metrics(p, g)
    assert ratio == pytest.approx(np.median(g))  # 2.5


def test_cos_latitude_weighted_and_seam_values():
    rng = np.random.default_rng(3)
    h, w = 4, 8
    g = rng.uniform(1, 5, (h, w)).astype(np.float32)
    p = (g * rng.uniform(0.7, 1.3, (h, w))).astype(np.float32)
    g[1, 2] = 0.0
    v = m(image_metrics(p, g, align="none", seam_cols=2)[0])
    lat = np.pi * (np.arange(h) + 0.5) / h - np.pi / 2
    wgt = np.broadcast_to(np.cos(lat)[:, None], (h, w))
    valid = g > 0
    rel = np.abs(p.astype(np.float64) - g) / np.where(valid, g, 1)
    assert v["abs_rel_wcos"] == pytest.approx((rel * wgt)[valid].sum() / wgt[valid].sum())
    thr = np.maximum(p / np.where(valid, g, 1), np.where(valid, g, 1) / p)
    assert v["delta1_wcos"] == pytest.approx(((thr < 1.25) * wgt)[valid].sum() / wgt[valid].sum())
    seam = np.zeros((h, w), bool)
    seam[:, :2] = seam[:, -2:] = True
    assert v["seam_abs_rel"] == pytest.approx(rel[valid & seam].mean())
    assert v["abs_rel"] == pytest.approx(rel[valid].mean())


def test_image_without_valid_pixels_is_nan_and_not_averaged():
    v, ratio = image_metrics(np.ones((2, 4), np.float32), np.zeros((2, 4), np.float32))
    assert np.all(np.isnan(v)) and math.isnan(ratio)


def _field(h=32, w=64, seed=0):
    rng = np.random.default_rng(seed)
    g = rng.uniform(0.5, 9.0, (h, w)).astype(np.float32)
    g[rng.random((h, w)) < 0.05] = 0.0
    g[rng.random((h, w)) < 0.05] = 11.0  # beyond max_depth
    g[rng.random((h, w)) < 0.02] = 1e-4  # below min_depth
    return g, rng


def test_invalid_pixels_do_not_move_any_metric():
    g, rng = _field()
    p = (np.where(g > 0, g, 1) * rng.uniform(0.8, 1.2, g.shape)).astype(np.float32)
    invalid = ~((g > 1e-3) & (g <= 10))
    q = p.copy()
    q[invalid] = rng.uniform(1e-3, 1e3, invalid.sum()).astype(np.float32)
    for align in ("median", "none"):
        a, ra = image_metrics(p, g, align=align)
        b, rb = image_metrics(q, g, align=align)
        np.testing.assert_array_equal(a, b)
        assert ra == rb


def test_global_scale_is_removed_by_median_alignment():
    g, rng = _field(seed=1)
    p = (np.where(g > 0, g, 1) * rng.uniform(0.8, 1.25, g.shape)).astype(np.float32)
    a, _ = image_metrics(p, g, align="median")
    b, _ = image_metrics((p * 3.7).astype(np.float32), g, align="median")
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)


def test_metrics_worsen_monotonically_with_noise():
    g, rng = _field(seed=2)
    noise = rng.standard_normal(g.shape).astype(np.float32)
    base = np.where(g > 0, g, 1).astype(np.float32)
    rows = [m(image_metrics((base * np.exp(s * noise)).astype(np.float32), g, align="none")[0]) for s in (0.0, 0.05, 0.1, 0.2, 0.4)]
    for name in NAMES:
        seq = [r[name] for r in rows]
        if name.startswith("delta"):
            assert all(a >= b for a, b in zip(seq, seq[1:], strict=False)), name
            assert seq[0] == pytest.approx(1.0) and seq[-1] < 1.0, name
        else:
            assert all(a < b for a, b in zip(seq, seq[1:], strict=False)), name
            assert seq[0] == pytest.approx(0.0, abs=1e-6), name


def test_matches_a_float64_reference_implementation():
    g, rng = _field(seed=4)
    p = (np.where(g > 0, g, 1) * np.exp(0.3 * rng.standard_normal(g.shape))).astype(np.float32)
    v = m(image_metrics(p, g, align="median")[0])
    valid = (g > 1e-3) & (g <= 10)
    gg, pp = g[valid].astype(np.float64), p[valid].astype(np.float64)
    pp = np.clip(pp * np.median(gg) / np.median(pp), 1e-3, 10)
    thr = np.maximum(gg / pp, pp / gg)
    ref = {
        "abs_rel": np.mean(np.abs(pp - gg) / gg),
        "sq_rel": np.mean((pp - gg) ** 2 / gg),
        "rmse": np.sqrt(np.mean((pp - gg) ** 2)),
        "rmse_log": np.sqrt(np.mean((np.log(pp) - np.log(gg)) ** 2)),
        "log10": np.mean(np.abs(np.log10(pp) - np.log10(gg))),
        "delta1": np.mean(thr < 1.25),
        "delta2": np.mean(thr < 1.25**2),
        "delta3": np.mean(thr < 1.25**3),
    }
    for k, x in ref.items():
        assert v[k] == pytest.approx(x, rel=1e-5), k


# ---------------------------------------------------------------- pose metrics against evo


def _evo_traj(T: np.ndarray):
    from evo.core.trajectory import PoseTrajectory3D

    return PoseTrajectory3D(poses_se3=list(T.copy()), timestamps=np.arange(len(T), dtype=float))


def _random_poses(n: int, seed: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    R = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.2, (n, 3)), 0)).as_matrix()
    return make_pose(R, np.cumsum(rng.normal(0, 0.3, (n, 3)), 0))


@pytest.mark.parametrize("relative", [False, True])
def test_rpe_matches_evo(relative):
    from evo.core import metrics

    Q = _random_poses(40, 0)
    noise = _random_poses(40, 1)
    P = Q @ noise  # noise's rotations are a random walk, not small: RPE-R is far from 0
    P[:, :3, 3] = Q[:, :3, 3] * 0.3 + noise[:, :3, 3] * 0.01  # correlated positions at another scale
    s = lsq_scale(P, Q) if relative else 1.0
    Ps = scale_positions(P, s)
    rt, rr = rpe(Ps, Q)
    est = _evo_traj(P)
    if relative:
        est.scale(s)
    for relation, ours in ((metrics.PoseRelation.translation_part, rt), (metrics.PoseRelation.rotation_angle_deg, rr)):
        r = metrics.RPE(relation, delta=1, delta_unit=metrics.Unit.frames, all_pairs=False)
        r.process_data((_evo_traj(Q), est))
        np.testing.assert_allclose(ours, r.error, rtol=1e-9, atol=1e-9)
    if relative:
        from panosuncg.scoring.pose import relative_motions

        tp, tq = relative_motions(P)[:, :3, 3], relative_motions(Q)[:, :3, 3]
        cost = [np.sum((x * tp - tq) ** 2) for x in (s * 0.99, s, s * 1.01)]
        assert cost[1] < cost[0] and cost[1] < cost[2]  # s is the least-squares factor


def test_lsq_scale_recovers_a_global_scale_exactly():
    Q = _random_poses(20, 2)
    P = scale_positions(Q, 0.25)
    s = lsq_scale(P, Q)
    assert s == pytest.approx(4.0)
    rt, rr = rpe(scale_positions(P, s), Q)
    assert rt.max() < 1e-9 and rr.max() < 1e-6


def test_ate_matches_evo_sim3():
    from evo.core import metrics

    Q = _random_poses(30, 3)
    P = _random_poses(30, 4)
    P[:, :3, 3] = 2.5 * Q[:, :3, 3] @ np.linalg.qr(np.random.default_rng(5).normal(size=(3, 3)))[0].T + P[:, :3, 3] * 0.1
    ours = ate_errors(P, Q)
    est = _evo_traj(P)
    est.align(_evo_traj(Q), correct_scale=True)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((_evo_traj(Q), est))
    np.testing.assert_allclose(ours, ape.error, rtol=1e-7, atol=1e-9)


def test_umeyama_recovers_a_similarity():
    rng = np.random.default_rng(6)
    x = rng.normal(size=(50, 3))
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    y = 1.7 * x @ R.T + [1.0, -2.0, 0.5]
    R2, t2, c2 = umeyama_sim3(x, y)
    np.testing.assert_allclose(R2, R, atol=1e-9)
    assert c2 == pytest.approx(1.7)
    np.testing.assert_allclose(t2, [1.0, -2.0, 0.5], atol=1e-9)


# ---------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def gt_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("gt") / "dataset"
    write_gt_dataset(root, splits={"train": 1, "val": 1, "test": 2}, trajectories=2, frames=4, height=16)
    return root


def test_ground_truth_as_prediction_scores_perfectly(gt_root, tmp_path):
    r = score(write_submission(gt_root, tmp_path / "sub"), gt_root)
    d = r.depth["metrics"]
    for name in NAMES:
        ideal = 1.0 if name.startswith("delta") else 0.0
        assert d[name] == pytest.approx(ideal, abs=1e-6), name
    assert r.depth["frames"] == r.depth["frames_scored"] == 16
    assert r.depth["scale_ratio"]["min"] == pytest.approx(1.0) == r.depth["scale_ratio"]["max"]
    p = r.pose["metrics"]
    assert p["rpe_t"] < 1e-8 and p["rpe_r"] < 1e-5 and p["ate"] < 1e-8
    assert r.pose["pairs"] == 4 * 3


def test_scaled_relative_submission_scores_like_the_unscaled_one(gt_root, tmp_path):
    rng = np.random.default_rng(0)
    noise = {}

    def noisy(g, key, i):
        n = noise.setdefault((key, i), rng.uniform(0.8, 1.25, g.shape).astype(np.float32))
        return (np.where(g > 0, g, 1) * n).astype(np.float32)

    def jitter(T, key):
        out = T.copy()
        out[:, :3, 3] += np.random.default_rng(len(key)).normal(0, 0.01, (len(T), 3))
        return out

    a = score(write_submission(gt_root, tmp_path / "a", depth=noisy, poses=jitter), gt_root)
    b = score(write_submission(gt_root, tmp_path / "b", depth=lambda g, k, i: 5.0 * noisy(g, k, i), poses=lambda T, k: scale_positions(jitter(T, k), 0.2)), gt_root)
    for name in NAMES:
        assert b.depth["metrics"][name] == pytest.approx(a.depth["metrics"][name], rel=1e-5, abs=1e-7), name
    for name in ("rpe_t", "rpe_r", "ate"):
        assert b.pose["metrics"][name] == pytest.approx(a.pose["metrics"][name], rel=1e-6), name
    assert a.depth["metrics"]["abs_rel"] > 0.01
    ratio = b.depth["scale_ratio"]
    assert 0.19 < ratio["min"] <= ratio["median"] <= ratio["max"] < 0.21
    # the same files declared metric are neither median-aligned nor pose-scaled
    meta = tmp_path / "b" / "meta.json"
    meta.write_text(json.dumps({"method": "b", "depth_scale": "metric"}))
    c = score(tmp_path / "b", gt_root)
    assert c.options["align"] == "none" and c.depth["metrics"]["abs_rel"] > 1.0
    assert c.pose["metrics"]["rpe_t"] > b.pose["metrics"]["rpe_t"]


def test_breakdowns_average_to_the_overall_value(gt_root, tmp_path):
    def noisy(g, key, i):
        rng = np.random.default_rng([len(key), i])
        return (np.where(g > 0, g, 1) * rng.uniform(0.7, 1.3, g.shape)).astype(np.float32)

    r = score(write_submission(gt_root, tmp_path / "s", depth=noisy, with_poses=False), gt_root)
    assert r.pose is None and set(r.depth["per_scene"]) == {"scene_00002", "scene_00003"}
    for scope in ("per_scene", "per_trajectory"):
        parts = r.depth[scope].values()
        total = sum(p["frames"] * p["metrics"]["abs_rel"] for p in parts) / sum(p["frames"] for p in parts)
        assert total == pytest.approx(r.depth["metrics"]["abs_rel"])
    values = [v["metrics"]["abs_rel"] for v in r.depth["per_trajectory"].values()]
    assert len(set(values)) == 4  # really per trajectory, not copies of the overall value


def test_poses_only_and_zip_submissions(gt_root, tmp_path):
    sub = write_submission(gt_root, tmp_path / "p", with_depth=False, depth_scale="metric")
    r = score(sub, gt_root)
    assert r.depth is None and r.pose["metrics"]["rpe_t"] < 1e-8 and r.options["pose_scale"] == "none"
    full = write_submission(gt_root, tmp_path / "full")
    from panosuncg.fileio import write_depth_exr

    one = full / "scene_00003" / "traj_01" / "depth" / "000002.npy"
    write_depth_exr(one.with_suffix(".exr"), np.load(one))  # EXR members are read from the zip too
    one.unlink()
    zpath = tmp_path / "full.zip"
    with zipfile.ZipFile(zpath, "w") as zf:  # one top folder, as `zip -r full.zip full/` makes
        for f in sorted(full.rglob("*")):
            zf.write(f, f.relative_to(tmp_path).as_posix())
    a, b = score(full, gt_root), score(zpath, gt_root)
    assert b.submission["format"] == "zip"
    assert a.depth["metrics"] == b.depth["metrics"] and a.pose["metrics"] == b.pose["metrics"]


def test_frames_are_paired_by_name(gt_root, tmp_path):
    sub = write_submission(gt_root, tmp_path / "s", with_poses=False)
    depth = sub / "scene_00002" / "traj_01" / "depth"
    a, b = np.load(depth / "000000.npy"), np.load(depth / "000003.npy")
    np.save(depth / "000000.npy", b)
    np.save(depth / "000003.npy", a)
    r = score(sub, gt_root)
    per = {k: v["metrics"]["abs_rel"] for k, v in r.depth["per_trajectory"].items()}
    assert per.pop("scene_00002/traj_01") > 0.01 and max(per.values()) < 1e-6


def test_cubemap_and_exr_predictions(gt_root, tmp_path):
    from panosuncg.fileio import write_depth_exr

    sub = write_submission(gt_root, tmp_path / "c", with_poses=False)
    key, i = "scene_00002/traj_00", 1
    eq = np.load(sub / key / "depth" / f"{i:06d}.npy")
    cube = equi_to_cube_np(eq, mode="nearest")
    np.save(sub / key / "depth" / f"{i:06d}.npy", cube)
    write_depth_exr(sub / key / "depth" / "000002.exr", np.load(sub / key / "depth" / "000002.npy"))
    (sub / key / "depth" / "000002.npy").unlink()
    r = score(sub, gt_root)
    from panosuncg.scoring.gt import load_ground_truth

    g = load_ground_truth(gt_root).read_depth(key, i)
    expected = image_metrics(cube_to_equi_np(cube, mode="nearest"), g)[0]
    traj = r.depth["per_trajectory"][key]["metrics"]
    assert traj["abs_rel"] == pytest.approx(expected[NAMES.index("abs_rel")] / 4)  # 3 of 4 frames are perfect
    assert 0 < traj["abs_rel"] < 0.05


def test_report_formats_and_leaderboard(gt_root, tmp_path):
    reports = []
    for name, sigma in (("good", 0.05), ("bad", 0.3), ("worse", 0.6)):
        def noisy(g, key, i, sigma=sigma):
            rng = np.random.default_rng([len(key), i])
            return (np.where(g > 0, g, 1) * np.exp(sigma * rng.standard_normal(g.shape))).astype(np.float32)

        sub = write_submission(gt_root, tmp_path / name, depth=noisy, method=name)
        r = score(sub, gt_root)
        r.write(tmp_path / f"{name}.json")
        reports.append(tmp_path / f"{name}.json")
    back = Report.from_json(reports[1])
    d = json.loads((tmp_path / "bad.json").read_text())
    assert d["schema"] == 1 and d["harness"]["version"] and len(d["dataset"]["manifest_sha256"]) == 64
    assert d["options"] == {"align": "median", "min_depth": 1e-3, "max_depth": 10.0, "seam_cols": 8, "pose_scale": "lsq"}
    assert back.metric("abs_rel") == d["depth"]["metrics"]["abs_rel"]
    md = (tmp_path / "bad.md").read_text()
    assert "| Method | AbsRel | SqRel | RMSE | RMSElog | δ<1.25 | δ<1.25² | δ<1.25³ |" in md
    assert "| Method | RPE-R (deg) | RPE-T (m) |" in md
    rows = list(csv.DictReader(io.StringIO((tmp_path / "bad.csv").read_text())))
    assert [r["scope"] for r in rows].count("trajectory") == 4
    assert float(rows[0]["abs_rel"]) == pytest.approx(d["depth"]["metrics"]["abs_rel"])

    loaded = [Report.from_json(p) for p in reversed(reports)]
    assert [r.method for _, r in rank(loaded, "abs_rel")] == ["good", "bad", "worse"]
    assert [r.method for _, r in rank(loaded, "delta1")] == ["good", "bad", "worse"]  # higher is better
    board = leaderboard_markdown(loaded, "rmse")
    assert board.index("| 1 | good") < board.index("| 2 | bad") < board.index("| 3 | worse")
    assert "**RMSE** (lower is better)" in board and "rmse" not in board.splitlines()[2]  # the paper's names
    assert [pos for pos, _ in rank(loaded, "rpe_t")] == [1, 1, 1]  # identical poses share the rank
    loaded[0].dataset["manifest_sha256"] = "0" * 64
    with pytest.raises(PanosuncgError, match="only reports of the same ground truth can be ranked"):
        rank(loaded, "abs_rel")
    with pytest.raises(PanosuncgError, match="unknown metric 'abs_rell'"):
        rank(loaded, "abs_rell")


def test_cli_score_and_leaderboard(gt_root, tmp_path, capsys):
    from panosuncg.cli import main

    sub = write_submission(gt_root, tmp_path / "s", method="cli-method")
    with pytest.raises(SystemExit) as exc:
        main(["score", str(sub), "--gt", str(gt_root), "--out", str(tmp_path / "r.json")])
    assert exc.value.code == 0
    assert "| cli-method | 0.000 |" in capsys.readouterr().out
    assert (tmp_path / "r.md").is_file() and (tmp_path / "r.csv").is_file()
    with pytest.raises(SystemExit) as exc:
        main(["leaderboard", str(tmp_path / "r.json"), "--metric", "rpe_t", "--out", str(tmp_path / "lb.md")])
    assert exc.value.code == 0 and "cli-method" in (tmp_path / "lb.md").read_text()
    shutil.rmtree(sub / "scene_00002")
    with pytest.raises(SystemExit) as exc:
        main(["score", str(sub), "--gt", str(gt_root), "--out", str(tmp_path / "r2.json")])
    err = capsys.readouterr().err
    assert exc.value.code == 1 and "Traceback" not in err
    assert "error: submission rejected: 4 problems" in err.splitlines()  # 2 trajectories x (depth, poses)
    assert not (tmp_path / "r2.json").exists()


def test_synthetic_poses_are_smooth():
    T = synthetic_poses(10, 0)
    step = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1)
    assert np.all((step > 0.04) & (step < 0.06))


@pytest.mark.parametrize("n", [1, 2, 7, 1000, 1001])
def test_median_matches_numpy_for_positive_and_signed_arrays(n):
    from panosuncg.scoring.metrics import _median

    rng = np.random.default_rng(n)
    for x in (rng.lognormal(size=n).astype(np.float32), rng.standard_normal(n).astype(np.float32), rng.integers(1, 4, n).astype(np.float32)):
        assert _median(x.copy()) == pytest.approx(float(np.median(x)), rel=1e-7)
