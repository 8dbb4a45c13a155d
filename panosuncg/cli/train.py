"""CLI: ``panosuncg train`` and ``panosuncg predict`` (the paper's baseline)."""

from __future__ import annotations

import click


@click.command("train")
@click.argument("config")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None, help="Run directory (default: the config's out_dir).")
@click.option("--resume", is_flag=True, help="Continue from the run directory's checkpoint.")
@click.option("--max-steps", type=click.IntRange(min=1), default=None, help="Total step budget (overrides the config).")
@click.option("--max-minutes", type=click.FloatRange(min=0, min_open=True), default=None, help="Wall-clock budget of this invocation.")
@click.option("--dataset", type=str, default=None, help='Dataset root (overrides the config; "synthetic" for box rooms).')
@click.option("--device", type=str, default=None, help='"auto", "cpu" or "cuda".')
@click.option("--seed", type=int, default=None, help="Seed (overrides the config).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def train(config: str, out_dir: str | None, resume: bool, max_steps: int | None, max_minutes: float | None, dataset: str | None, device: str | None, seed: int | None, quiet: bool) -> None:
    """Train the depth and pose networks with the TOML training CONFIG (a path or a packaged name: full, equi, ...).

    Writes checkpoint.pt, train_log.csv, tb/ (TensorBoard) and model.safetensors + model.toml.
    """
    from panosuncg.models.options import load_config
    from panosuncg.models.trainer import Trainer

    cfg = load_config(config, dataset=dataset, device=device, seed=seed, max_steps=max_steps, max_minutes=max_minutes)
    trainer = Trainer(cfg, out_dir, resume=resume)
    click.echo(f"training {cfg.variant} on {cfg.dataset} ({len(trainer.data)} snippets, {trainer.device}) -> {trainer.out}", err=True)
    summary = trainer.train(progress=not quiet)
    loss = "no step run (already finished)" if summary["loss"] is None else f"loss {summary['loss']:.4f}"
    click.echo(
        f"step {summary['step']} ({summary['stopped']}), {loss}, subset {summary['subset']}, "
        f"{summary['elapsed_s'] / 60:.1f} min total; weights: {trainer.out / 'model.safetensors'}"
    )


@click.command("predict")
@click.argument("dataset", type=click.Path(exists=True, file_okay=False))
@click.option("--checkpoint", type=click.Path(exists=True), default=None, help="Run directory, model.safetensors or checkpoint.pt (default: the shipped weights).")
@click.option("--split", default="test", show_default=True)
@click.option("--out", "out", type=click.Path(), required=True, help="Submission directory (new or empty) or .zip.")
@click.option("--device", default="auto", show_default=True)
@click.option("--batch-size", type=click.IntRange(min=1), default=16, show_default=True)
@click.option("--quiet", is_flag=True, help="No progress bar.")
def predict(dataset: str, checkpoint: str | None, split: str, out: str, device: str, batch_size: int, quiet: bool) -> None:
    """Predict depth and camera motion for a DATASET split and write a submission (SPEC section 6)."""
    from panosuncg.models.predict import predict_dataset

    path = predict_dataset(dataset, out, checkpoint, split, device, batch_size, progress=not quiet)
    click.echo(f"submission written to {path}")


COMMANDS = [train, predict]
