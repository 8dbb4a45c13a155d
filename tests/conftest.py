"""Shared fixtures: a session-scoped tiny rendered dataset, the Mitsuba module with its
variant chosen, and the torch devices to run on (the CPU, and CUDA when present)."""

from __future__ import annotations

from pathlib import Path

import pytest

from panosuncg.testing import shared_tiny_dataset


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, worker_id) -> Path:
    """The rendered tiny dataset (:func:`panosuncg.testing.write_tiny_dataset`), built once per
    run and shared by the xdist workers; read-only (copy it with ``copy_dataset``)."""
    return shared_tiny_dataset(tmp_path_factory, worker_id)


@pytest.fixture(scope="session")
def mi():
    """The ``mitsuba`` module with panosuncg's variant set (``cuda_ad_rgb`` when usable)."""
    from panosuncg._mitsuba import mitsuba

    return mitsuba()


def _devices() -> list[str]:
    import torch

    return ["cpu", *(["cuda"] if torch.cuda.is_available() else [])]


@pytest.fixture(params=_devices())
def device(request) -> str:
    """A torch device name: each test using it runs on the CPU and, when present, on CUDA."""
    return request.param
