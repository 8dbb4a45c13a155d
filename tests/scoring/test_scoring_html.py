"""HTML score report and the trivial reference submission."""

import numpy as np

from panosuncg.scoring import score
from panosuncg.scoring.html import worst_frames, write_html
from panosuncg.scoring.reference import write_constant_submission
from panosuncg.testing import write_gt_dataset, write_submission


def test_worst_frames_finds_the_corrupted_frame_and_page_embeds_it(tmp_path):
    gt = tmp_path / "gt"
    write_gt_dataset(gt, frames=3, height=16)

    target = []

    def corrupt(g, key, index):
        p = np.where(g > 0, g, 1).astype(np.float32)
        target.append(target[0] if target else key)
        if index == 1 and key == target[0]:
            p = p * np.linspace(0.3, 3.0, p.shape[1], dtype=np.float32)  # not fixable by a global scale
        return p

    sub = write_submission(gt, tmp_path / "sub", depth=corrupt)
    report = score(sub, gt)
    frames = worst_frames(report, sub, gt, count=2)
    assert frames[0]["index"] == 1 and frames[0]["key"] == target[0]
    assert frames[0]["abs_rel"] > 0.1 >= frames[1]["abs_rel"]
    page = write_html(report, tmp_path / "r.html", sub, gt, worst=2, private=True).read_text()
    assert page.count("<img") == 6 and "AbsRel" in page and "<table>" in page and "PRIVATE" in page


def test_constant_reference_is_scored_and_loses_to_the_truth(tmp_path):
    gt = tmp_path / "gt"
    write_gt_dataset(gt, frames=3, height=16)
    const = score(write_constant_submission(gt, tmp_path / "const"), gt)
    perfect = score(write_submission(gt, tmp_path / "perfect"), gt)
    assert perfect.metric("abs_rel") < 1e-6 < const.metric("abs_rel")
    assert const.metric("rpe_t") > 0
