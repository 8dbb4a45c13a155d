"""Baseline training, checkpoints/resume, configs, prediction and the CLI on tiny synthetic rooms."""

import csv
import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from panosuncg import geometry as G
from panosuncg.cli import cli
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import write_json
from panosuncg.models.options import TrainConfig, dump_config, load_config
from panosuncg.models.predict import chain_poses, load_model, predict_dataset
from panosuncg.models.synthetic import SyntheticRoomDataset
from panosuncg.models.trainer import Trainer
from panosuncg.testing import write_room_dataset

torch.set_num_threads(1)


def tiny(**kw) -> TrainConfig:
    return load_config("tiny", **kw)


def test_packaged_configs_load_and_round_trip(tmp_path):
    for name in ["full", "no_pose_consistency", "single_pose", "equi", "pose_gt", "noisy_pose_gt", "tiny"]:
        cfg = load_config(name)
        assert load_config(_write(tmp_path / f"{name}.toml", dump_config(cfg))) == cfg
    assert load_config("equi").mode == "equi" and load_config("no_pose_consistency").lambda_pose == 0
    assert load_config("full").lambdas.pose == 0.1 and load_config("full").lr == 6e-4


def _write(path, text):
    path.write_text(text)
    return path


def test_config_errors_name_the_key(tmp_path):
    with pytest.raises(PanosuncgError, match="bogus"):
        load_config(_write(tmp_path / "a.toml", 'extends = "tiny"\nbogus = 1\n'))
    with pytest.raises(PanosuncgError, match="height"):
        load_config(_write(tmp_path / "b.toml", 'extends = "tiny"\nheight = 40\n'))
    with pytest.raises(PanosuncgError, match="not found"):
        load_config(tmp_path / "missing.toml")


def _losses(run) -> dict[int, float]:
    with open(run / "train_log.csv") as f:
        return {int(r["step"]): float(r["loss"]) for r in csv.DictReader(f)}


def test_short_training_run_lowers_the_loss(tmp_path):
    cfg = tiny(max_steps=40, log_every=1)
    summary = Trainer(cfg, tmp_path / "run").train(progress=False)
    losses = list(_losses(tmp_path / "run").values())
    assert summary["step"] == 40 and len(losses) == 40
    assert np.mean(losses[-5:]) < 0.8 * np.mean(losses[:5])
    assert (tmp_path / "run" / "model.safetensors").is_file() and (tmp_path / "run" / "model.toml").is_file()
    assert any((tmp_path / "run" / "tb").iterdir())


def test_resume_continues_exactly(tmp_path):
    cfg = tiny(max_steps=6, ckpt_every=2)
    Trainer(cfg, tmp_path / "a").train(progress=False)
    Trainer(cfg, tmp_path / "b").train(max_steps=3, progress=False)
    with pytest.raises(PanosuncgError, match="--resume"):
        Trainer(cfg, tmp_path / "b")
    with pytest.raises(PanosuncgError, match="lr"):
        Trainer(tiny(max_steps=6, lr=1e-3), tmp_path / "b", resume=True)
    Trainer(cfg, tmp_path / "b", resume=True).train(progress=False)
    a, b = (torch.load(tmp_path / r / "checkpoint.pt", weights_only=True) for r in "ab")
    assert a["state"] == b["state"]
    for k, v in a["model"].items():
        assert torch.equal(v, b["model"][k]), k
    la, lb = _losses(tmp_path / "a"), _losses(tmp_path / "b")
    assert set(la) <= set(lb) and all(la[k] == pytest.approx(lb[k]) for k in la)


def test_resuming_a_finished_run_trains_nothing_and_reports_valid_json(tmp_path):
    """experiments/run.py re-scores finished seeds by resuming them; the summary it writes must
    be strict JSON (no NaN loss) and the weights must not move."""
    cfg = tiny(max_steps=2)
    Trainer(cfg, tmp_path / "a").train(progress=False)
    before = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    summary = Trainer(cfg, tmp_path / "a", resume=True).train(progress=False)
    assert summary["step"] == 2 and summary["stopped"] == "max_steps" and summary["loss"] is None
    write_json(tmp_path / "summary.json", summary)
    after = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    assert after["state"]["step"] == before["state"]["step"]
    for k, v in before["model"].items():
        assert torch.equal(v, after["model"][k]), k


def test_a_restarted_run_logs_every_step_once(tmp_path):
    """A run stopped after its last checkpoint has logged steps beyond it; resuming (or
    starting again without a checkpoint) must not log those steps a second time."""
    cfg = tiny(max_steps=6, ckpt_every=2, log_every=1)
    Trainer(cfg, tmp_path / "a").train(progress=False)
    Trainer(cfg, tmp_path / "b").train(max_steps=3, progress=False)  # checkpoint at step 3
    log = tmp_path / "b" / "train_log.csv"
    rows = log.read_text().splitlines()
    log.write_text("\n".join([*rows, *(f"{k}," + r.split(",", 1)[1] for k, r in ((4, rows[-1]), (5, rows[-1])))]) + "\n")
    Trainer(cfg, tmp_path / "b", resume=True).train(progress=False)
    with open(log) as f:
        steps = [int(r["step"]) for r in csv.DictReader(f)]
    assert steps == [1, 2, 3, 4, 5, 6]
    assert _losses(tmp_path / "b") == pytest.approx(_losses(tmp_path / "a"))
    # no checkpoint at all (stopped before the first): a fresh start, fresh logs
    (tmp_path / "b" / "checkpoint.pt").unlink()
    Trainer(cfg, tmp_path / "b", resume=True).train(max_steps=2, progress=False)
    assert list(_losses(tmp_path / "b")) == [1, 2]


def test_incremental_training_doubles_the_subset(tmp_path):
    cfg = tiny(max_steps=16, incremental={"start_batches": 1, "gamma": 10.0})  # every epoch qualifies
    tr = Trainer(cfg, tmp_path / "run")
    assert tr.state["subset"] == cfg.batch_size
    tr.train(progress=False)
    assert tr.state["subset"] == len(tr.data)
    assert [reason for _, reason in tr.state["doublings"]] == ["gamma"] * len(tr.state["doublings"])
    assert tr.state["gamma"] == pytest.approx(10.0 * 1.2 ** len(tr.state["doublings"]))


@pytest.mark.parametrize("variant", ["single_pose", "equi", "noisy_pose_gt"])
def test_variants_train(tmp_path, variant, device):
    summary = Trainer(tiny(variant=variant, max_steps=2), tmp_path / variant).train(progress=False)
    assert np.isfinite(summary["loss"])
    model, cfg = load_model(tmp_path / variant, device=device)
    assert next(model.parameters()).device.type == device
    assert cfg.variant == variant and model.mode == ("equi" if variant == "equi" else "cube")


def test_chain_poses_recovers_trajectory():
    room = SyntheticRoomDataset(1, 6).rooms[0]
    T_wc = room.T_wc
    rel = np.stack([np.linalg.inv(T_wc[i + 1]) @ T_wc[i] for i in range(5)])  # T_{i+1, i}
    chained = chain_poses(rel)
    assert np.allclose(chained, np.linalg.inv(T_wc[0]) @ T_wc, atol=1e-9)


@pytest.fixture(scope="module")
def synthetic_dataset(tmp_path_factory):
    return write_room_dataset(tmp_path_factory.mktemp("ds"), {"train": 1, "test": 2}, frames=5, height=32)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    Trainer(tiny(max_steps=2), out).train(progress=False)
    return out


def test_predict_writes_a_valid_submission(synthetic_dataset, tiny_run, tmp_path, device):
    out = predict_dataset(synthetic_dataset, tmp_path / "sub", tiny_run, device=device, progress=False)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["depth_scale"] == "relative" and meta["method"].startswith("panosuncg-baseline/full")
    manifest = json.loads((synthetic_dataset / "dataset.json").read_text())
    for scene in manifest["splits"]["test"]:
        tdir = out / scene / "traj_00"
        depth = [np.load(tdir / "depth" / f"{f:06d}.npy", allow_pickle=False) for f in range(5)]
        assert all(d.shape == (32, 64) and d.dtype == np.float32 and np.isfinite(d).all() and (d > 0).all() for d in depth)
        ts, T = G.read_tum(tdir / "poses.txt")
        assert len(ts) == 5 and np.allclose(T[0], np.eye(4)) and np.allclose(ts, np.arange(5) / 5.0)
    assert not (out / manifest["splits"]["train"][0]).exists()
    with pytest.raises(PanosuncgError, match="not empty"):
        predict_dataset(synthetic_dataset, out, tiny_run, device=device, progress=False)


def test_cli_train_and_predict_zip(synthetic_dataset, tmp_path):
    runner = CliRunner()
    res = runner.invoke(cli, ["train", "tiny", "--out", str(tmp_path / "run"), "--max-steps", "2", "--quiet"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(cli, ["train", "tiny", "--out", str(tmp_path / "run"), "--max-steps", "2", "--quiet", "--resume"])
    assert res.exit_code == 0 and "already finished" in res.output, res.output
    res = runner.invoke(cli, ["predict", str(synthetic_dataset), "--checkpoint", str(tmp_path / "run" / "checkpoint.pt"), "--out", str(tmp_path / "sub.zip"), "--quiet"])
    assert res.exit_code == 0, res.output
    import zipfile

    names = zipfile.ZipFile(tmp_path / "sub.zip").namelist()
    assert "meta.json" in names and sum(n.endswith(".npy") for n in names) == 10 and sum(n.endswith("poses.txt") for n in names) == 2


@pytest.mark.parametrize("variant,frozen", [("full", True), ("pose_gt", False)])
def test_pose_warmup_freezes_dispnet_only_where_poses_drive_the_warp(tmp_path, variant, frozen):
    tr = Trainer(tiny(variant=variant, max_steps=3, pose_warmup_steps=3), tmp_path / variant)
    before = {k: v.clone() for k, v in tr.model.state_dict().items()}
    tr.train(progress=False)
    after = tr.model.state_dict()
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    assert any(k.startswith("posenet.") for k in changed)
    assert any(k.startswith("dispnet.") for k in changed) != frozen


def test_smoothness_weight_is_off_in_the_warmup_then_ramps_in(tmp_path):
    tr = Trainer(tiny(max_steps=1, pose_warmup_steps=4, sm_ramp_steps=10), tmp_path / "ramp")
    sm = [tr._weights_at(step).sm for step in (0, 3, 4, 9, 14, 100)]
    full = tr.weights.sm
    assert full > 0
    assert sm == pytest.approx([0, 0, 0, full / 2, full, full])
