"""PanoSequenceDataset on a tiny Mitsuba-rendered dataset: items, poses, resizing, cubemaps, errors."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from panosuncg.dataset import PanoSequenceDataset, list_frames, read_manifest, resize_image
from panosuncg.errors import PanosuncgError
from panosuncg.fileio import read_depth_exr, read_png
from panosuncg.geometry import equi_to_cube, read_tum, warp_equi
from panosuncg.testing import copy_dataset

H = 64


def test_item_shapes_dtypes_and_values(tiny_dataset):
    ds = PanoSequenceDataset(tiny_dataset, "train", modalities=("normal", "semantic", "instance"))
    assert len(ds) == 2 * (6 - 2)  # two trajectories of 6 frames, targets 1..4
    item = ds[0]
    assert item["rgb"].shape == (3, 3, H, 2 * H) and item["rgb"].dtype == torch.float32
    assert item["depth"].shape == (1, H, 2 * H) and item["depth"].dtype == torch.float32
    assert item["valid"].dtype == torch.bool and torch.equal(item["valid"], item["depth"] > 0)
    assert item["pose_gt"].shape == item["pose_noisy"].shape == (3, 4, 4)
    assert item["frames"].tolist() == [0, 1, 2] and item["frames"].dtype == torch.int64
    assert (item["scene"], item["traj"]) == ("scene_00000", "traj_00")
    assert item["normal"].shape == (3, H, 2 * H)
    assert item["semantic"].dtype == item["instance"].dtype == torch.int64
    # values are the files': sRGB / 255 (not linearised), range depth in metres, labels
    png = read_png(tiny_dataset / "scene_00000/traj_00/rgb/000002.png")
    assert torch.allclose(item["rgb"][2], torch.tensor(png).permute(2, 0, 1).float() / 255)
    exr = read_depth_exr(tiny_dataset / "scene_00000/traj_00/depth/000001.exr")
    assert torch.equal(item["depth"][0], torch.from_numpy(exr))
    sem = read_png(tiny_dataset / "scene_00000/traj_00/semantic/000001.png")
    assert torch.equal(item["semantic"][0], torch.from_numpy(sem.astype(np.int64)))
    assert torch.allclose(item["normal"].norm(dim=0)[item["valid"][0]], torch.tensor(1.0), atol=1e-4)


def test_pose_composition_matches_poses_txt(tiny_dataset):
    ds = PanoSequenceDataset(tiny_dataset, "train", snippet=5, stride=1)
    _, T = read_tum(tiny_dataset / "scene_00000/traj_00/poses.txt")
    _, Tn = read_tum(tiny_dataset / "scene_00000/traj_00/poses_noisy.txt")
    item = ds[0]  # target frame 2, sources 0..4
    assert item["frames"].tolist() == [0, 1, 2, 3, 4]
    for k, f in enumerate(item["frames"].tolist()):
        np.testing.assert_allclose(item["pose_gt"][k].numpy(), np.linalg.inv(T[f]) @ T[2], atol=1e-6)
        np.testing.assert_allclose(item["pose_noisy"][k].numpy(), np.linalg.inv(Tn[f]) @ Tn[2], atol=1e-6)
    assert torch.allclose(item["pose_gt"][2], torch.eye(4), atol=1e-6)
    assert not torch.allclose(item["pose_gt"], item["pose_noisy"], atol=1e-4)  # the noise is there


def test_pose_gt_explains_the_images(tiny_dataset):
    """Warping a source frame with pose_gt[k] and the target depth reproduces the target."""
    item = PanoSequenceDataset(tiny_dataset, "val")[1]
    tgt, depth = item["rgb"][1:2], item["depth"][None]
    err = {}
    for name, T in (("gt", item["pose_gt"][2]), ("identity", torch.eye(4))):
        warped = warp_equi(item["rgb"][2:3], depth, T[None])
        err[name] = (warped - tgt).abs().mean().item()
    assert err["gt"] < 0.6 * err["identity"]


def test_stride_snippet_and_subset(tiny_dataset):
    ds = PanoSequenceDataset(tiny_dataset, "train", snippet=3, stride=2)
    assert len(ds) == 2 * 2 and ds[0]["frames"].tolist() == [0, 2, 4]
    assert ds.samples[-1] == ("scene_00000", "traj_01", 3)
    even = PanoSequenceDataset(tiny_dataset, "train", snippet=2)
    assert even[0]["frames"].tolist() == [0, 1] and torch.allclose(even[0]["pose_gt"][1], torch.eye(4), atol=1e-6)
    sub = PanoSequenceDataset(tiny_dataset, "train", subset=3)
    assert len(sub) == 3 and sub.samples[0] == ("scene_00000", "traj_00", 1) and sub.samples[-1] == ("scene_00000", "traj_01", 4)
    one = PanoSequenceDataset(tiny_dataset, "train", subset=["scene_00000/traj_01"])
    assert {s[1] for s in one.samples} == {"traj_01"}
    with pytest.raises(PanosuncgError, match="scene_00009"):
        PanoSequenceDataset(tiny_dataset, "train", subset=["scene_00009"])
    with pytest.raises(PanosuncgError, match="no snippets"):
        PanoSequenceDataset(tiny_dataset, "train", snippet=7)


def test_resize_per_modality(tiny_dataset):
    full = PanoSequenceDataset(tiny_dataset, "test", modalities=("semantic", "normal"))[0]
    half = PanoSequenceDataset(tiny_dataset, "test", height=H // 2, modalities=("semantic", "normal"))[0]
    assert half["rgb"].shape == (3, 3, H // 2, H) and half["depth"].shape == (1, H // 2, H)
    # RGB: 2x2 block means (area)
    blocks = full["rgb"].reshape(3, 3, H // 2, 2, H, 2).mean((3, 5))
    assert torch.allclose(half["rgb"], blocks, atol=1e-6)
    # depth, labels and normals: nearest, picking one source pixel of each block (no mixing)
    for key in ("depth", "semantic", "normal"):
        cands = full[key].reshape(full[key].shape[0], H // 2, 2, H, 2).permute(0, 1, 3, 2, 4).flatten(3)
        assert (cands == half[key][..., None]).all(dim=0).any(dim=-1).all(), key
    assert torch.equal(half["valid"], half["depth"] > 0)
    # non-integer factors still give the requested shape
    odd = PanoSequenceDataset(tiny_dataset, "test", height=24)[0]
    assert odd["rgb"].shape == (3, 3, 24, 48) and odd["depth"].shape == (1, 24, 48)
    up = resize_image(full["rgb"], 2 * H)
    assert up.shape == (3, 3, 2 * H, 4 * H)


def test_cube_mode_equals_converting_the_equirect_item(tiny_dataset):
    kw = dict(height=32, modalities=("normal", "semantic"))
    eq = PanoSequenceDataset(tiny_dataset, "train", **kw)[3]
    cube = PanoSequenceDataset(tiny_dataset, "train", mode="cube", **kw)[3]
    w = 16
    assert cube["rgb"].shape == (3, 6, 3, w, w) and cube["depth"].shape == (6, 1, w, w)
    assert torch.equal(cube["rgb"], equi_to_cube(eq["rgb"]))
    assert torch.equal(cube["depth"], equi_to_cube(eq["depth"][None], mode="nearest")[0])
    assert torch.equal(cube["valid"], cube["depth"] > 0)
    assert torch.equal(cube["normal"], equi_to_cube(eq["normal"][None], mode="nearest")[0])
    assert torch.equal(cube["semantic"], equi_to_cube(eq["semantic"][None].float(), mode="nearest")[0].long())
    assert torch.equal(cube["pose_gt"], eq["pose_gt"])


def test_memory_and_disk_cache_serve_identical_items(tiny_dataset, tmp_path, monkeypatch):
    plain = PanoSequenceDataset(tiny_dataset, "val", height=32, modalities=("semantic",))
    mem = PanoSequenceDataset(tiny_dataset, "val", height=32, modalities=("semantic",), cache=True)
    disk = PanoSequenceDataset(tiny_dataset, "val", height=32, modalities=("semantic",), cache=tmp_path / "cache")
    for i in range(len(plain)):
        a, b, c = plain[i], mem[i], disk[i]
        for k in ("rgb", "depth", "valid", "semantic", "pose_gt"):
            assert torch.equal(a[k], b[k]) and torch.equal(a[k], c[k]), k
    assert len(list((tmp_path / "cache").rglob("*.npy"))) == 6 + 4 + 4  # rgb of frames 0..5, depth and semantic of 1..4

    def no_decoding(*args):
        raise AssertionError("decoded although cached")

    again = PanoSequenceDataset(tiny_dataset, "val", height=32, modalities=("semantic",), cache=tmp_path / "cache")
    monkeypatch.setattr(again, "_decode", no_decoding)
    monkeypatch.setattr(mem, "_decode", no_decoding)
    assert torch.equal(again[2]["rgb"], plain[2]["rgb"]) and torch.equal(mem[2]["depth"], plain[2]["depth"])
    mem[2]["depth"].zero_()  # callers may modify items without corrupting the cache
    assert torch.equal(mem[2]["depth"], plain[2]["depth"])


def test_dataloader_workers_collate(tiny_dataset):
    ds = PanoSequenceDataset(tiny_dataset, "train", height=32)
    loader = torch.utils.data.DataLoader(ds, batch_size=3, num_workers=2, shuffle=False)
    batches = list(loader)
    assert [len(b["scene"]) for b in batches] == [3, 3, 2]
    assert batches[0]["rgb"].shape == (3, 3, 3, 32, 64) and batches[0]["pose_gt"].shape == (3, 3, 4, 4)
    assert torch.equal(batches[1]["depth"][0], ds[3]["depth"])


def test_helpers(tiny_dataset):
    m = read_manifest(tiny_dataset)
    assert m["splits"]["train"] == ["scene_00000"]
    assert list_frames(tiny_dataset, "scene_00001", "traj_00") == list(range(6))


def _edit_manifest(root, fn):
    path = root / "dataset.json"
    m = json.loads(path.read_text())
    fn(m)
    path.write_text(json.dumps(m))


def test_clear_errors(tiny_dataset, tmp_path):
    root = copy_dataset(tiny_dataset, tmp_path / "ds")
    with pytest.raises(PanosuncgError, match="unknown split 'training'"):
        PanoSequenceDataset(root, "training")
    with pytest.raises(PanosuncgError, match="not in this dataset"):
        _edit_manifest(root, lambda m: m.update(modalities=["rgb", "depth"]))
        PanoSequenceDataset(root, "train", modalities=("normal",))
    (root / "splits/val.txt").unlink()
    with pytest.raises(PanosuncgError, match="split 'val' not found") as e:
        PanoSequenceDataset(root, "val")
    assert e.value.path.endswith("splits/val.txt")
    # a frame missing from a trajectory
    (root / "scene_00002/traj_00/rgb/000003.png").unlink()
    (root / "scene_00002/traj_00/depth/000003.exr").unlink()
    with pytest.raises(PanosuncgError, match="frame 000003 missing from trajectory scene_00002/traj_00") as e:
        PanoSequenceDataset(root, "test")
    assert e.value.path.endswith("scene_00002/traj_00/rgb/000003.png")
    # one modality lacking a frame the others have
    (root / "scene_00000/traj_01/depth/000004.exr").unlink()
    with pytest.raises(PanosuncgError, match="frame 000004 missing") as e:
        PanoSequenceDataset(root, "train")
    assert e.value.path.endswith("traj_01/depth/000004.exr")


def test_manifest_mismatch_and_empty_scene_errors(tiny_dataset, tmp_path):
    root = copy_dataset(tiny_dataset, tmp_path / "ds")
    (root / "splits/test.txt").write_text("scene_00002\nscene_00001\n")
    with pytest.raises(PanosuncgError, match="manifest mismatch: splits/test.txt"):
        PanoSequenceDataset(root, "test")
    lines = (root / "scene_00001/traj_00/poses.txt").read_text().splitlines()
    (root / "scene_00001/traj_00/poses.txt").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(PanosuncgError, match="manifest mismatch: 5 poses, dataset.json lists 6 frames"):
        PanoSequenceDataset(root, "val")
    _edit_manifest(root, lambda m: m["trajectories"]["scene_00000/traj_00"].update(frames=7))
    with pytest.raises(PanosuncgError, match="frame 000006 missing"):
        PanoSequenceDataset(root, "train")
    # a scene in the split whose trajectory has no frames on disk
    root2 = copy_dataset(tiny_dataset, tmp_path / "ds2")
    for mod in ("rgb", "depth"):
        shutil.rmtree(root2 / "scene_00001/traj_00" / mod)
    with pytest.raises(PanosuncgError, match="scene_00001/traj_00 of split 'val' has no frames"):
        PanoSequenceDataset(root2, "val")
    # a scene in the split without any trajectory in the manifest
    _edit_manifest(root2, lambda m: m["trajectories"].pop("scene_00002/traj_00"))
    with pytest.raises(PanosuncgError, match="scene scene_00002 of split 'test' has no trajectories"):
        PanoSequenceDataset(root2, "test")
    with pytest.raises(PanosuncgError, match="schema"):
        _edit_manifest(root2, lambda m: m.update(schema=2))
        read_manifest(root2)
