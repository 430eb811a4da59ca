"""berHu and the metrics against worked numbers."""

import pytest
import torch

from cleannav.fcrno2.losses import berhu, dice, dirt_loss, focal
from cleannav.fcrno2.metrics import DepthMetrics, DirtMetrics


def test_berhu_worked_numbers():
    pred, target = torch.tensor([0.0, 1.0, 3.0]), torch.zeros(3)
    # c = 0.2 * 3 = 0.6: 0 -> 0; 1 -> (1 + 0.36) / 1.2; 3 -> (9 + 0.36) / 1.2
    assert berhu(pred, target).item() == pytest.approx((0 + 1.36 / 1.2 + 9.36 / 1.2) / 3)
    # masking the 3 out: c = 0.2, 0 -> 0, 1 -> (1 + 0.04) / 0.4
    mask = torch.tensor([True, True, False])
    assert berhu(pred, target, mask).item() == pytest.approx((0 + 1.04 / 0.4) / 2)
    # c = 0.2: the 0.1 error is L1, the 1.0 error quadratic
    assert berhu(torch.tensor([1.0, 0.1]), torch.zeros(2)).item() == pytest.approx((1.04 / 0.4 + 0.1) / 2)


def test_berhu_with_no_valid_pixel_is_zero():
    assert berhu(torch.ones(3), torch.zeros(3), torch.zeros(3, dtype=torch.bool)).item() == 0.0


def test_sparse_mask_losses():
    target = torch.tensor([1.0, 0.0])
    good, bad = torch.tensor([5.0, -5.0]), torch.tensor([-5.0, 5.0])
    for name in ("bce", "focal", "dice", "bce_dice"):
        assert dirt_loss(name)(good, target) < dirt_loss(name)(bad, target)
    assert dice(torch.tensor([100.0, -100.0]), target).item() == pytest.approx(0.0, abs=1e-6)
    assert focal(torch.zeros(1), torch.ones(1)).item() == pytest.approx(0.25 * 0.25 * 0.6931, rel=1e-3)
    with pytest.raises(ValueError, match="dirt_loss.name: unknown dirt loss"):
        dirt_loss("hinge")


def test_depth_metrics_hand_example():
    m = DepthMetrics()
    m.update(torch.tensor([1.0, 2.0, 4.0, 7.0]), torch.tensor([1.0, 1.0, 4.0, 0.0]))  # the 0 is invalid
    s = m.summary()
    assert s["abs_rel"] == pytest.approx(1 / 3)
    assert s["rmse"] == pytest.approx((1 / 3) ** 0.5)
    assert (s["delta1"], s["delta2"], s["delta3"]) == pytest.approx((2 / 3, 2 / 3, 2 / 3))
    m.update(torch.tensor([1.5]), torch.tensor([1.0]))  # ratio 1.5: fails delta1, passes delta2
    assert m.summary()["delta2"] == pytest.approx(3 / 4) and m.summary()["delta1"] == pytest.approx(2 / 4)


def test_dirt_metrics_hand_example():
    truth = torch.zeros(1, 8, 8, dtype=torch.bool)
    truth[0, 0:2, 0:2] = True  # spot A
    truth[0, 5:7, 5:7] = True  # spot B
    pred = torch.zeros_like(truth)
    pred[0, 0:2, 0:2] = True  # finds A
    pred[0, 0:2, 5:7] = True  # a false spot
    m = DirtMetrics()
    m.update(pred, truth)
    s = m.summary()
    assert (s["precision"], s["recall"], s["f1"]) == pytest.approx((0.5, 0.5, 0.5))
    assert s["iou"] == pytest.approx(4 / 12)
    assert s["spot_recall"] == pytest.approx(0.5) and s["spot_fp_rate"] == pytest.approx(0.5)
    assert s["spots"] == 2
