"""Training loop: seeded, resumable, step or wall-clock budget, CSV + TensorBoard logs.

A run directory holds ``checkpoint.pt`` (networks, Adam state, step, data order and the
incremental-training state; written atomically every ``ckpt_every`` steps and at the
end), ``train_log.csv``, ``tb/`` (TensorBoard) and, at the end of every invocation, the
exported weights ``model.safetensors`` with their config ``model.toml``. The data order
is a function of (seed, epoch) only, so a resumed run continues exactly where it stopped.

Pose warm-up (``pose_warmup_steps``, not in the paper): for the first steps only PoseNet
is updated, against DispNet's flat initial depth. Until PoseNet predicts some
translation, the photometric loss carries no depth structure, and Adam lets the
smoothness term flatten DispNet for good within ~100 steps (measured on `small`); so
lambda_sm is also 0 during the warm-up and then ramps in over ``sm_ramp_steps``.

Validation (``val_every``): a fixed, evenly spaced subset of the val split is scored
every ``val_every`` steps into ``val_log.csv``: the objective (at full loss weights), the
depth AbsRel after per-panorama median scaling, and the relative-pose errors of the
target -> source motions (translation after a least-squares scale over the subset,
metres; rotation, degrees). These are the learning curves of the experiment records.

Incremental training (the paper's section 5.1): training starts on the first
``start_batches * batch_size`` items of a seeded permutation; after each pass over the
current subset, if the pass's mean loss is below gamma (or the stage has lasted
``stall_steps``), the subset doubles and gamma is multiplied by ``gamma_factor``.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import math
import os
import time
from pathlib import Path

import numpy as np
import torch
from pydantic import ValidationError
from torch.utils.data import DataLoader, Dataset, Subset

from panosuncg.errors import PanosuncgError
from panosuncg.fileio import atomic_path, write_text
from panosuncg.models.losses import LossWeights, compute_losses
from panosuncg.models.networks import DepthPoseModel
from panosuncg.models.options import TrainConfig, dump_config

CHECKPOINT = "checkpoint.pt"
LOG_FIELDS = ("step", "epoch", "subset", "gamma", "loss", "rec", "pose", "sm", "exp", "lr", "samples_per_s", "elapsed_s")
# settings that may change between a run and its resumption
RESUMABLE = {"max_steps", "max_minutes", "num_workers", "out_dir", "log_every", "ckpt_every", "device", "cache", "dataset", "amp", "threads", "channels_last"}
VAL_FIELDS = ("step", "elapsed_s", "loss", "rec", "abs_rel", "rpe_t", "rpe_r")


def resolve_device(name: str) -> torch.device:
    """``"auto"`` -> CUDA when available, else CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise PanosuncgError(f"device {name!r} requested but CUDA is not available")
    return torch.device(name)


def build_model(cfg: TrainConfig) -> DepthPoseModel:
    """The networks of ``cfg.variant`` (weights drawn from the current torch RNG)."""
    return DepthPoseModel(
        cfg.mode,
        n_src=cfg.snippet - 1,
        width_mult=cfg.width_mult,
        levels=cfg.levels,
        single_pose=cfg.variant == "single_pose",
        min_depth=cfg.min_depth,
        max_depth=cfg.max_depth,
        pose_width_mult=cfg.pose_width_mult,
        center_disp=cfg.center_disp,
        equi_pad=cfg.equi_pad,
        act=cfg.activation,
        rotation=cfg.rotation,
        init_disp=cfg.init_disp,
        decoder=cfg.decoder,
    )


def loss_weights(cfg: TrainConfig) -> LossWeights:
    return LossWeights(cfg.lambda_pose, cfg.lambdas.sm, cfg.lambdas.exp, cfg.ssim, cfg.min_reproj, cfg.automask, cfg.depth_norm, cfg.full_res, cfg.face_warp)


def make_dataset(cfg: TrainConfig, split: str = "train") -> Dataset:
    """Training items for ``cfg`` (PanoSequenceDataset, or the analytic rooms for ``"synthetic"``)."""
    mode = "cube" if cfg.mode == "cube" else "equirect"
    if cfg.dataset == "synthetic":
        from panosuncg.models.synthetic import SyntheticRoomDataset

        return SyntheticRoomDataset(cfg.synthetic_scenes, 12, cfg.snippet, cfg.height, mode, cfg.seed, split)
    from panosuncg.dataset import PanoSequenceDataset

    ds = PanoSequenceDataset(cfg.dataset, split=split, snippet=cfg.snippet, stride=cfg.stride, height=cfg.height, mode=mode, cache=cfg.cache)
    if len(ds) == 0:
        raise PanosuncgError(f"no {split} snippets of length {cfg.snippet}", cfg.dataset)
    return ds


def _collate(items: list[dict]) -> dict:
    out = {}
    for k, v in items[0].items():
        out[k] = torch.stack([it[k] for it in items]) if isinstance(v, torch.Tensor) else [it[k] for it in items]
    return out



def _trim_log(path: Path, step: int) -> None:
    """Keep only the rows of the CSV log ``path`` up to ``step`` (the one a run resumes
    from; 0 for a fresh start), the last one of each step, so a resumed or restarted run
    logs every step once."""
    if not path.is_file():
        return
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows, fields = list(reader), reader.fieldnames
    keep = list({int(r["step"]): r for r in rows if int(r["step"]) <= step}.values())
    if len(keep) == len(rows):
        return
    if not keep:
        path.unlink()
        return
    buf = io.StringIO()
    w = csv.DictWriter(buf, fields, lineterminator="\r\n")
    w.writeheader()
    w.writerows(keep)
    write_text(path, buf.getvalue())


class Trainer:
    """One training run of ``cfg`` in ``out_dir`` (default ``cfg.out_dir``).

    Args:
        resume: continue from ``out_dir/checkpoint.pt`` if it exists. Without it an
            existing checkpoint is an error (never silently overwritten).
    """

    def __init__(self, cfg: TrainConfig, out_dir: str | os.PathLike | None = None, resume: bool = False):
        self.cfg = cfg
        self.out = Path(out_dir or cfg.out_dir)
        ckpt = self.out / CHECKPOINT
        if ckpt.exists() and not resume:
            raise PanosuncgError("run directory already has a checkpoint; pass --resume or choose another --out", self.out)
        self.device = resolve_device(cfg.device)
        if cfg.threads is not None:
            torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.model = build_model(cfg).to(self.device)
        if cfg.channels_last:
            self.model = self.model.to(memory_format=torch.channels_last)
        self.optim = torch.optim.Adam(self.model.parameters(), lr=cfg.lr, betas=cfg.betas)
        self.weights = loss_weights(cfg)
        # the pose warm-up matters only where PoseNet's poses drive the warp
        self.warmup = 0 if cfg.uses_gt_pose else cfg.pose_warmup_steps
        self.data = make_dataset(cfg)
        self.val = self._val_subset() if cfg.val_every else None
        self._noisy = self._noisy_chains() if cfg.variant == "noisy_pose_gt" and cfg.noise_scale is not None else None
        n = len(self.data)
        self.order = torch.randperm(n, generator=torch.Generator().manual_seed(cfg.seed)).tolist()
        inc = cfg.incremental
        self.state = {
            "step": 0,
            "epoch": 0,
            "batch_in_epoch": 0,
            "subset": min(n, inc.start_batches * cfg.batch_size) if inc.enabled else n,
            "gamma": inc.gamma,
            "stage_start": 0,
            "epoch_loss_sum": 0.0,
            "epoch_batches": 0,
            "doublings": [],
        }
        self.elapsed = 0.0
        if resume and ckpt.exists():
            self._load(ckpt)
        for log in ("train_log.csv", "val_log.csv"):  # rows a stopped run wrote after its checkpoint
            _trim_log(self.out / log, self.state["step"])

    # ------------------------------------------------------------ checkpoints

    def _save(self, elapsed: float) -> None:
        blob = {
            "config": self.cfg.model_dump(mode="json"),
            "model": self.model.state_dict(),
            "optim": self.optim.state_dict(),
            "state": {**self.state, "doublings": list(self.state["doublings"])},
            "order": torch.tensor(self.order),
            "elapsed": elapsed,
        }
        with atomic_path(self.out / CHECKPOINT) as tmp:
            torch.save(blob, tmp)

    def _load(self, path: Path) -> None:
        blob = torch.load(path, map_location=self.device, weights_only=True)
        try:  # re-validated, so keys added to TrainConfig since the checkpoint take their defaults
            stored = TrainConfig(**blob["config"]).model_dump(mode="json")
        except ValidationError:
            stored = blob["config"]
        old = {k: v for k, v in stored.items() if k not in RESUMABLE}
        new = {k: v for k, v in self.cfg.model_dump(mode="json").items() if k not in RESUMABLE}
        changed = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
        if changed:
            raise PanosuncgError(f"config differs from the checkpoint's in {changed}; use a new --out", path)
        self.model.load_state_dict(blob["model"])
        self.optim.load_state_dict(blob["optim"])
        self.state = dict(blob["state"])
        self.order = blob["order"].tolist()
        if len(self.order) != len(self.data):
            raise PanosuncgError(f"dataset has {len(self.data)} items but the checkpoint was trained on {len(self.order)}", path)
        self.elapsed = float(blob["elapsed"])

    def export(self) -> Path:
        """Write ``model.safetensors`` and ``model.toml`` (the config) into the run directory."""
        from safetensors.torch import save_file

        path = self.out / "model.safetensors"
        tensors = {k: v.detach().cpu().contiguous() for k, v in self.model.state_dict().items()}
        meta = {"variant": self.cfg.variant, "step": str(self.state["step"]), "format": "panosuncg.models/1"}
        with atomic_path(path) as tmp:
            save_file(tensors, str(tmp), metadata=meta)
        write_text(self.out / "model.toml", dump_config(self.cfg))
        return path

    # ------------------------------------------------------------ loop

    def _epoch_loader(self) -> DataLoader:
        sub = self.order[: self.state["subset"]]
        g = torch.Generator().manual_seed(self.cfg.seed * 100003 + self.state["epoch"])
        perm = [sub[i] for i in torch.randperm(len(sub), generator=g).tolist()]
        rest = perm[self.state["batch_in_epoch"] * self.cfg.batch_size :]
        return DataLoader(Subset(self.data, rest), batch_size=self.cfg.batch_size, shuffle=False, num_workers=self.cfg.num_workers, collate_fn=_collate)

    def _end_epoch(self) -> None:
        st, inc = self.state, self.cfg.incremental
        mean = st["epoch_loss_sum"] / max(st["epoch_batches"], 1)
        st.update(epoch=st["epoch"] + 1, batch_in_epoch=0, epoch_loss_sum=0.0, epoch_batches=0)
        if not inc.enabled or st["subset"] >= len(self.order):
            return
        stalled = inc.stall_steps > 0 and st["step"] - st["stage_start"] >= inc.stall_steps
        if mean < st["gamma"] or stalled:
            st["doublings"].append([st["step"], "stall" if mean >= st["gamma"] else "gamma"])
            st["subset"] = min(2 * st["subset"], len(self.order))
            st["gamma"] *= inc.gamma_factor
            st["stage_start"] = st["step"]

    def _weights_at(self, step: int) -> LossWeights:
        """Loss weights of a step: lambda_sm off during the pose warm-up, then ramped in."""
        since, ramp = step - self.warmup, self.cfg.sm_ramp_steps
        frac = 0.0 if since < 0 else min(1.0, since / ramp) if ramp else 1.0
        return dataclasses.replace(self.weights, sm=self.weights.sm * frac)

    def _pose_override(self, batch: dict) -> torch.Tensor | None:
        if self._noisy is not None:
            rows = []
            for scene, traj, frames in zip(batch["scene"], batch["traj"], batch["frames"], strict=True):
                chain, f = self._noisy[(scene, traj)], frames.numpy()
                rows.append(torch.from_numpy(np.linalg.inv(chain[f]) @ chain[f[len(f) // 2]]))
            return torch.stack(rows).float().to(self.device)
        key = {"pose_gt": "pose_gt", "noisy_pose_gt": "pose_noisy"}.get(self.cfg.variant)
        return batch[key].to(self.device) if key else None

    def _noisy_chains(self) -> dict[tuple[str, str], np.ndarray]:
        """SPEC section 7 noisy poses at ``cfg.noise_scale`` per training trajectory (same seeds as the build)."""
        from panosuncg.fileio import read_json
        from panosuncg.trajectories.noise import noisy_poses

        trajs = getattr(self.data, "_trajs", None)
        if trajs is None:
            raise PanosuncgError("noise_scale needs a built dataset (its trajectories' noise seeds)", self.cfg.dataset)
        out = {}
        for tr in trajs:
            meta = read_json(Path(self.cfg.dataset) / tr.scene / tr.traj / "trajectory.json")
            seed, fps = meta.get("noise_model", {}).get("seed"), float(meta.get("fps", 5.0))
            if seed is None:
                raise PanosuncgError("trajectory.json has no noise_model seed", Path(self.cfg.dataset) / tr.scene / tr.traj)
            out[(tr.scene, tr.traj)] = noisy_poses(tr.poses, np.arange(len(tr.poses)) / fps, int(seed), self.cfg.noise_scale)
        return out

    def _val_subset(self) -> Dataset:
        ds = make_dataset(self.cfg, "val")
        n = min(self.cfg.val_items, len(ds))
        return Subset(ds, np.linspace(0, len(ds) - 1, n).round().astype(int).tolist())

    def _autocast(self):
        on = self.cfg.amp and self.device.type == "cuda"
        return torch.autocast("cuda", dtype=torch.bfloat16, enabled=on) if on else contextlib.nullcontext()

    @torch.no_grad()
    def validate(self) -> dict[str, float]:
        """Scores of the val subset (see the module docstring); the model is left in train mode."""
        from panosuncg.geometry import matrix_to_axis_angle

        self.model.eval()
        sums, n_batches, abs_rel, tp, tq, rot = {"loss": 0.0, "rec": 0.0}, 0, [], [], [], []
        loader = DataLoader(self.val, batch_size=self.cfg.batch_size, shuffle=False, num_workers=0, collate_fn=_collate)
        for batch in loader:
            rgb = batch["rgb"].to(self.device)
            with self._autocast():
                parts = compute_losses(self.model, rgb, self.weights, self._val_override(batch))
            for k in sums:
                sums[k] += float(parts[k])
            n_batches += 1
            t = rgb.shape[1] // 2
            pred = self.model.disp_to_depth(self.model.depth(rgb[:, t])[0]).float().cpu()
            gt, valid = batch["depth"], batch["valid"]
            for p, g, v in zip(pred, gt, valid, strict=True):
                if v.any():
                    p, g = p[v], g[v]
                    p = p * (g.median() / p.median())
                    abs_rel.append(float(((p - g).abs() / g).mean()))
            src = [i for i in range(rgb.shape[1]) if i != t]
            T = self.model.pose(rgb[:, t], rgb[:, src])["pose"].double().cpu()
            G = batch["pose_gt"][:, src].double()
            tp.append(T[..., :3, 3].reshape(-1, 3))
            tq.append(G[..., :3, 3].reshape(-1, 3))
            rot.append(matrix_to_axis_angle(G[..., :3, :3].transpose(-1, -2) @ T[..., :3, :3]).norm(dim=-1).reshape(-1))
        self.model.train()
        tp_, tq_ = torch.cat(tp), torch.cat(tq)
        den = float((tp_ * tp_).sum())
        scale = float((tp_ * tq_).sum()) / den if den > 0 else 1.0
        return {
            "loss": sums["loss"] / max(n_batches, 1),
            "rec": sums["rec"] / max(n_batches, 1),
            "abs_rel": float(np.mean(abs_rel)) if abs_rel else math.nan,
            "rpe_t": float((scale * tp_ - tq_).norm(dim=-1).mean()),
            "rpe_r": float(torch.rad2deg(torch.cat(rot)).mean()),
        }

    def _val_override(self, batch: dict) -> torch.Tensor | None:
        if self.cfg.variant == "noisy_pose_gt":  # val trajectories have no training chain: their built noisy poses
            return batch["pose_noisy"].to(self.device)
        return self._pose_override(batch)

    def _log_val(self, elapsed: float) -> None:
        path = self.out / "val_log.csv"
        new = not path.exists()
        row = {"step": self.state["step"], "elapsed_s": elapsed, **self.validate()}
        with open(path, "a", newline="") as f:
            w = csv.DictWriter(f, VAL_FIELDS)
            if new:
                w.writeheader()
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})

    def train(self, max_steps: int | None = None, max_minutes: float | None = None, progress: bool = True) -> dict:
        """Train until ``max_steps`` (total, default cfg.max_steps) or ``max_minutes`` of this call.

        Returns:
            summary ``{"step", "subset", "gamma", "loss", "elapsed_s", "stopped"}``; ``loss``
            is the last step's total loss, None when the call ran no step (a finished run).
        """
        from torch.utils.tensorboard import SummaryWriter
        from tqdm import tqdm

        cfg, st = self.cfg, self.state
        max_steps = max_steps or cfg.max_steps
        max_minutes = max_minutes or cfg.max_minutes
        self.out.mkdir(parents=True, exist_ok=True)
        write_text(self.out / "config.toml", dump_config(cfg))
        log_path = self.out / "train_log.csv"
        new_log = not log_path.exists()
        start, rate, last = time.perf_counter(), None, {}
        stopped = "max_steps"
        self.model.train()
        bar = tqdm(total=max_steps, initial=st["step"], disable=not progress, unit="step", dynamic_ncols=True)
        with open(log_path, "a", newline="") as f, SummaryWriter(str(self.out / "tb"), purge_step=st["step"] + 1) as tb:
            writer = csv.DictWriter(f, LOG_FIELDS)
            if new_log:
                writer.writeheader()
            while st["step"] < max_steps and stopped == "max_steps":
                for batch in self._epoch_loader():
                    t0 = time.perf_counter()
                    with self._autocast():
                        parts = compute_losses(self.model, batch["rgb"].to(self.device), self._weights_at(st["step"]), self._pose_override(batch))
                    loss = parts["loss"]
                    if not torch.isfinite(loss):
                        raise PanosuncgError(f"loss became {float(loss)} at step {st['step'] + 1}", self.out)
                    self.optim.zero_grad(set_to_none=True)
                    loss.backward()
                    if st["step"] < self.warmup:  # Adam skips parameters without gradients
                        for p in self.model.dispnet.parameters():
                            p.grad = None
                    self.optim.step()
                    st["step"] += 1
                    st["batch_in_epoch"] += 1
                    st["epoch_loss_sum"] += float(loss.detach())
                    st["epoch_batches"] += 1
                    dt = time.perf_counter() - t0
                    rate = len(batch["rgb"]) / dt if rate is None else 0.9 * rate + 0.1 * len(batch["rgb"]) / dt
                    last = {k: float(v.detach()) for k, v in parts.items()}
                    bar.update(1)
                    bar.set_postfix(loss=f"{last['loss']:.4f}", rec=f"{last['rec']:.4f}", n=st["subset"], sps=f"{rate:.1f}")
                    elapsed = self.elapsed + time.perf_counter() - start
                    if st["step"] % cfg.log_every == 0 or st["step"] == max_steps:
                        row = {"step": st["step"], "epoch": st["epoch"], "subset": st["subset"], "gamma": st["gamma"], **last, "lr": cfg.lr, "samples_per_s": rate, "elapsed_s": elapsed}
                        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
                        f.flush()
                        for k in ("loss", "rec", "pose", "sm", "exp"):
                            tb.add_scalar(f"train/{k}", last[k], st["step"])
                        tb.add_scalar("train/subset", st["subset"], st["step"])
                        tb.add_scalar("train/samples_per_s", rate, st["step"])
                    if self.val is not None and (st["step"] % cfg.val_every == 0 or st["step"] == max_steps):
                        self._log_val(elapsed)
                    if st["step"] >= max_steps:
                        break
                    if max_minutes is not None and time.perf_counter() - start >= 60 * max_minutes:
                        stopped = "max_minutes"
                        break
                    if st["step"] % cfg.ckpt_every == 0:
                        self._save(elapsed)
                else:
                    self._end_epoch()
        bar.close()
        self.elapsed += time.perf_counter() - start
        self._save(self.elapsed)
        self.export()
        return {"step": st["step"], "subset": st["subset"], "gamma": st["gamma"], "loss": last.get("loss"), "elapsed_s": self.elapsed, "stopped": stopped}
