"""Shared fixtures, built with the test kit :mod:`panosuncg.testing`: a session-scoped tiny
rendered dataset, the labelled box room as a Mitsuba scene, the Mitsuba module with its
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


@pytest.fixture(scope="module")
def box_room_scene(mi):
    """``(scene_dict, shape_labels, twin_mesh)`` of :func:`panosuncg.testing.box_room_mitsuba`
    (6 x 4 x 2.8 m, three labelled boxes, a ceiling light), loaded once per test module."""
    from panosuncg.testing import box_room_mitsuba

    return box_room_mitsuba(mi)


def _devices() -> list[str]:
    import torch

    return ["cpu", *(["cuda"] if torch.cuda.is_available() else [])]


@pytest.fixture(params=_devices())
def device(request) -> str:
    """A torch device name: each test using it runs on the CPU and, when present, on CUDA."""
    return request.param
