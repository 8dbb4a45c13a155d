"""The one configuration system (panosuncg.config): every loader's error format, ``extends``,
typed nested sections, and every shipped preset and example."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from panosuncg.cli.trajectory import _load_config as load_trajectory_config
from panosuncg.dataset.config import BuildConfig, config_from_dict, load_build_config
from panosuncg.errors import PanosuncgError
from panosuncg.models.options import load_config as load_train_config
from panosuncg.presets import BUILDS, FAMILIES, SCENES, TRAINING
from panosuncg.scenes.config import load_config as load_scene_config
from panosuncg.scenes.config import load_preset
from panosuncg.trajectories.waypoints import read_waypoints

ROOT = Path(__file__).resolve().parents[1]

# loader, a file with a wrong type and its key, a file with an unknown nested key and its key
LOADERS = {
    "scene": (load_scene_config, '[layout]\nrooms = [1, "2"]\n', "layout.rooms[1]",
              "[lighting]\nsun = 1.0\n", "lighting.sun"),
    "build": (load_build_config, "[render]\nspp = 1.5\n", "render.spp",
              "[trajectories]\nparams = { frames = 8, fsp = 5.0 }\n", "trajectories.params.fsp"),
    "train": (load_train_config, 'dataset = "synthetic"\nbatch_size = "4"\n', "batch_size",
              'dataset = "synthetic"\n[lambdas]\nposse = 1.0\n', "lambdas.posse"),
    "trajectory": (lambda p: load_trajectory_config(p, {}), "frames = 8.0\n", "frames",
                   "[trajectory]\nfps = 5.0\nspeeed = 1.0\n", "speeed"),
}


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _error(loader, path) -> str:
    with pytest.raises(PanosuncgError) as err:
        loader(path)
    msg = str(err.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("kind", LOADERS)
def test_every_loader_reports_file_dotted_key_and_problem(tmp_path, kind):
    loader, wrong_type, type_key, unknown, unknown_key = LOADERS[kind]
    p = _write(tmp_path / "wrong.toml", wrong_type)
    msg = _error(loader, p)
    assert msg.startswith(f"{p}: {type_key}: Input should be a valid "), msg
    p = _write(tmp_path / "unknown.toml", unknown)
    assert _error(loader, p) == f"{p}: {unknown_key}: unknown key"
    missing = tmp_path / "missing.toml"
    assert _error(loader, missing).startswith(f"{missing}: file not found")
    p = _write(tmp_path / "broken.toml", "[layout\n")
    assert _error(loader, p).startswith(f"{p}: invalid TOML (")


@pytest.mark.parametrize("kind", LOADERS)
def test_every_loader_refuses_bad_extends_and_cycles(tmp_path, kind):
    loader = LOADERS[kind][0]
    p = _write(tmp_path / "a.toml", 'extends = "nowhere.toml"\n')
    assert _error(loader, p) == f"{p}: extends: file not found: {tmp_path / 'nowhere.toml'}"
    p = _write(tmp_path / "n.toml", "extends = 3\n")
    assert _error(loader, p) == f"{p}: extends: must be a preset name or a path, got 3"
    a = _write(tmp_path / "c1.toml", 'extends = "c2.toml"\n')
    _write(tmp_path / "c2.toml", 'extends = "sub/c3.toml"\n')
    _write(tmp_path / "sub" / "c3.toml", 'extends = "../c1.toml"\n')
    msg = _error(loader, a)
    assert msg.endswith(": extends: cycle (c1.toml -> c2.toml -> c3.toml -> c1.toml)"), msg
    assert msg.startswith(str(tmp_path / "sub" / "c3.toml")), msg  # the file that closes the loop


@pytest.mark.parametrize("family, loader", [(SCENES, load_scene_config), (BUILDS, load_build_config),
                                            (TRAINING, load_train_config)])
def test_unknown_preset_names_list_the_family(tmp_path, family, loader):
    msg = _error(loader, "castle")
    assert msg == f"unknown {family.kind} 'castle' (available: {', '.join(family.names())})"
    p = _write(tmp_path / "x.toml", 'extends = "castle"\n')
    assert _error(loader, p) == f"{p}: extends: unknown {family.kind} 'castle' (available: {', '.join(family.names())})"


def test_extends_merges_tables_key_by_key_and_replaces_the_rest(tmp_path):
    _write(tmp_path / "base" / "parent.toml",
           'name = "parent"\n[layout]\nrooms = [2, 3]\nwindows_per_room = [0, 2]\n[furniture]\ndensity = 0.5\n')
    child = _write(tmp_path / "child.toml",
                   'extends = "base/parent.toml"\n[layout]\nwindows_per_room = [1, 1]\n[lighting]\nexposure = 2.0\n')
    cfg = load_scene_config(child)
    assert cfg.name == "child"  # the loaded file's stem, not the parent's name
    assert cfg.layout.rooms == (2, 3) and cfg.layout.windows_per_room == (1, 1)  # merged table, array replaced
    assert cfg.furniture.density == 0.5 and cfg.lighting.exposure == 2.0
    assert cfg.lighting.daylight is True and cfg.materials.texture_px == 256  # defaults under both
    # a chain of three, ending at a packaged preset; each level overrides the one below
    _write(tmp_path / "mid.toml", 'extends = "tiny"\n[lighting]\nexposure = 3.0\n[furniture]\ndensity = 0.1\n')
    top = load_scene_config(_write(tmp_path / "top.toml", 'extends = "mid.toml"\n[lighting]\nexposure = 4.0\n'))
    tiny = load_preset("tiny")
    assert top == tiny.model_copy(update={
        "name": "top", "lighting": tiny.lighting.model_copy(update={"exposure": 4.0}),
        "furniture": tiny.furniture.model_copy(update={"density": 0.1})})


def test_errors_name_the_file_in_the_chain_that_set_the_key(tmp_path):
    parent = _write(tmp_path / "parent.toml", "[furniture]\ndensity = 9.0\n")
    child = _write(tmp_path / "child.toml", 'extends = "parent.toml"\n[lighting]\nexposure = 2.0\n')
    assert _error(load_scene_config, child) == f"{parent}: furniture.density: Input should be less than or equal to 3"
    bad = _write(tmp_path / "bad.toml", 'extends = "parent.toml"\n[furniture]\ndensity = 1.0\nclutter = -1.0\n')
    assert _error(load_scene_config, bad) == f"{bad}: furniture.clutter: Input should be greater than or equal to 0"


def test_build_extends_a_preset_and_keeps_scene_files_relative_to_their_file(tmp_path):
    cfg = load_build_config(_write(tmp_path / "mine.toml", 'extends = "tiny"\n[render]\nheight = 32\n'))
    tiny = load_build_config("tiny")
    assert cfg.name == "mine" and cfg.render.height == 32
    assert cfg.model_dump() == {**tiny.model_dump(), "name": "mine",
                                "render": {**tiny.model_dump()["render"], "height": 32}}
    mesh = _write(tmp_path / "scans" / "room.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    _write(tmp_path / "scans" / "scans.toml", '[scenes]\nfiles = ["room.obj"]\n')
    cfg = load_build_config(_write(tmp_path / "build.toml", 'extends = "scans/scans.toml"\n'))
    assert cfg.scenes.files == (str(mesh.resolve()),) and cfg.scenes.count == 1


def test_training_ablations_extend_full_through_a_packaged_relative_path():
    full, l1 = load_train_config("full"), load_train_config("ablations/l1")
    assert l1 == full.model_copy(update={"ssim": False, "out_dir": "runs/abl_l1"})
    stall = load_train_config("ablations/no_stall")
    assert stall.incremental == full.incremental.model_copy(update={"stall_steps": 0})


def test_build_nested_sections_are_typed(tmp_path):
    cases = [
        ({"scenes": {"params": {"layout": {"rooms": [1, 2.5]}}}}, "scenes.params.layout.rooms[1]: Input should be a valid integer"),
        ({"scenes": {"params": {"lighting": {"sunn": 1.0}}}}, "scenes.params.lighting.sunn: unknown key"),
        ({"scenes": {"preset": "tiny", "params": {"layout": {"rooms": [3, 1]}}}},
         "scenes.params.layout: rooms: lower bound 3 exceeds upper bound 1"),
        ({"scenes": {"preset": "castle"}}, "scenes.preset: unknown scene preset 'castle'"),
        ({"scenes": {"import_params": {"upp": "y"}}}, "scenes.import_params.upp: unknown key"),
        ({"scenes": {"import_params": {"scale": "big"}}}, "scenes.import_params.scale: Input should be a valid number"),
        ({"trajectories": {"params": {"frames": 8.0}}}, "trajectories.params.frames: Input should be a valid integer"),
        ({"trajectories": {"params": {"frames": 4, "min_frames": 6}}}, "trajectories.params: min_frames must not exceed frames"),
        ({"render": {"hieght": 64}}, "render.hieght: unknown key"),
        ({"render": {"camera": "fisheye"}}, "render.camera: Input should be 'equirect' or 'cubemap'"),
        ({"render": {"denoise": 1}}, "render.denoise: Input should be a valid boolean"),
    ]
    for data, msg in cases:
        with pytest.raises(PanosuncgError) as err:
            config_from_dict(data, tmp_path / "b.toml")
        assert str(err.value).startswith(f"{tmp_path / 'b.toml'}: {msg}"), str(err.value)


def test_overrides_dump_only_what_was_given_and_round_trip():
    cfg = config_from_dict({"scenes": {"preset": "tiny", "params": {"lighting": {"exposure": 2.0}}},
                            "trajectories": {"params": {"frames": 12, "speed": 0.4}}})
    dump = cfg.model_dump(mode="json")
    assert dump["scenes"]["params"] == {"lighting": {"exposure": 2.0}} and dump["scenes"]["import_params"] == {}
    assert dump["trajectories"]["params"] == {"frames": 12, "speed": 0.4}
    assert BuildConfig.model_validate(dump) == cfg
    assert cfg.scene_config().lighting.exposure == 2.0 and cfg.scene_config().layout == load_preset("tiny").layout
    traj = cfg.trajectory_config()
    assert (traj.frames, traj.speed, traj.min_frames, traj.fps) == (12, 0.4, 10, 5.0)


def test_toml_dates_are_not_values(tmp_path):
    p = _write(tmp_path / "d.toml", "name = 1979-05-27\n")
    assert _error(load_scene_config, p).startswith(f"{p}: a TOML date/time (1979-05-27) is not a setting value")


def test_every_shipped_preset_loads():
    loaders = {SCENES: load_preset, BUILDS: load_build_config, TRAINING: load_train_config}
    assert set(loaders) == set(FAMILIES)
    for family, loader in loaders.items():
        names = family.names()
        assert names, family
        for name in names:
            cfg = loader(name)
            if hasattr(cfg, "name"):
                assert cfg.name == name.rsplit("/", 1)[-1]
    assert "ablations/l1" in TRAINING.names() and {"tiny", "small", "paper", "panosuncg"} <= set(BUILDS.names())
    assert load_train_config(ROOT / "panosuncg" / "weights" / "full.toml").variant == "full"


def test_every_example_loads():
    scenes = sorted((ROOT / "scenes").iterdir())
    assert scenes and all(p.suffix == ".toml" for p in scenes)
    for p in scenes:
        assert load_scene_config(p) == load_preset(p.stem)
    examples = [p for p in sorted((ROOT / "trajectories").iterdir()) if p.name != "README.md"]
    assert {p.suffix for p in examples} == {".json", ".csv"}
    for p in examples:  # all waypoint files (two_rooms_through_wall is refused only when planned)
        wp = read_waypoints(p)
        assert wp["position"].shape[0] >= 2 and np.isfinite(wp["position"][:, :2]).all(), p
