"""The CNN: its size, shapes and dtypes, that it can fit, and that a seed fixes it."""

from __future__ import annotations

import pytest
import torch

from diagnose.models.cnn import SpallNet, count_macs, count_parameters
from diagnose.models.cnn_train import CNNSettings, _losses, augment, deterministic


@pytest.fixture
def net():
    m = SpallNet(n_channels=4, length=2048, n_classes=5)
    m.reset_parameters(torch.Generator().manual_seed(0))
    return m


def test_the_network_is_small_and_wdcnn_like(net):
    # WDCNN: 54.5 k parameters on one channel; the bound is 60 k
    assert count_parameters(net) <= 60_000
    first = net.trunk[0]
    assert first.kernel_size == (64,) and first.stride == (16,)
    # convolutions + linears, counted analytically: 1.131 M multiply-accumulates
    conv1 = 128 * 16 * 4 * 64
    convs = 64 * 32 * 16 * 3 + 32 * 64 * 32 * 3 + 16 * 64 * 64 * 3 + 8 * 64 * 64 * 3
    fc = 256 * 64 + 64 * (1 + 5 + 4)
    assert count_macs(net) == conv1 + convs + fc


def test_shapes_and_dtypes(net):
    x = torch.randn(3, 4, 2048)
    det, sev, size = net(x)
    assert det.shape == (3,) and sev.shape == (3, 5) and size.shape == (3, 4)
    assert det.dtype == sev.dtype == size.dtype == torch.float32
    with pytest.raises(ValueError, match="multiple of 512"):
        SpallNet(4, 1000, 5)


def test_output_does_not_depend_on_the_window_level(net):
    net.eval()
    x = torch.randn(2, 4, 2048)
    for a, b in zip(net(x), net(37.0 * x), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-4)


def test_the_cnn_drives_the_loss_near_zero_on_a_tiny_batch(net):
    g = torch.Generator().manual_seed(1)
    x = torch.randn(8, 4, 2048, generator=g)
    det = torch.tensor([0, 1, 1, 0, 1, 1, 0, 1], dtype=torch.float32)
    sev = torch.tensor([0, 1, 2, 0, 3, 4, 0, 2])
    size = torch.randn(8, 4, generator=g) * (det[:, None] > 0)
    mask = (det[:, None] > 0).expand(8, 4)
    batch = (x, det, sev, size, mask, torch.arange(8))
    weights = {"pos": torch.tensor(1.0), "class": torch.ones(5)}
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    with deterministic(1):
        first = float(_losses(net(x), batch, ("detect", "severity", "size"), weights))
        for _ in range(150):
            loss = _losses(net(x), batch, ("detect", "severity", "size"), weights)
            opt.zero_grad()
            loss.backward()
            opt.step()
    assert first > 1.0
    assert float(loss) < 0.01


def test_the_same_generator_seed_gives_the_same_weights():
    a, b, c = (SpallNet(4, 2048, 5) for _ in range(3))
    a.reset_parameters(torch.Generator().manual_seed(7))
    b.reset_parameters(torch.Generator().manual_seed(7))
    c.reset_parameters(torch.Generator().manual_seed(8))
    for pa, pb, pc in zip(a.parameters(), b.parameters(), c.parameters(), strict=True):
        assert torch.equal(pa, pb)
        assert pa.numel() <= 64 or not torch.equal(pa, pc)


def test_augmentation_is_seeded_and_does_what_it_says():
    s = CNNSettings(
        noise_prob=1.0, snr_db=(10.0, 10.0), gain=(1.0, 1.0), dropout_prob=0.0
    )
    x = torch.randn(64, 4, 2048, generator=torch.Generator().manual_seed(0))
    y1 = augment(x, s, torch.Generator().manual_seed(3))
    y2 = augment(x, s, torch.Generator().manual_seed(3))
    assert torch.equal(y1, y2)
    snr = 10 * torch.log10(x.pow(2).mean() / (y1 - x).pow(2).mean())
    assert abs(float(snr) - 10.0) < 0.2
    drop = CNNSettings(noise_prob=0.0, gain=(1.0, 1.0), dropout_prob=0.9)
    y = augment(x, drop, torch.Generator().manual_seed(4))
    zeroed = (y.abs().sum(dim=2) == 0).float()
    assert 0.6 < float(zeroed.mean()) < 0.9
    assert bool((zeroed.sum(dim=1) < 4).all())  # never every channel
    gain = CNNSettings(noise_prob=0.0, gain=(0.5, 2.0), dropout_prob=0.0)
    ratio = augment(x, gain, torch.Generator().manual_seed(5)) / x
    r = ratio[:, :, 0]
    assert float(r.min()) >= 0.5 - 1e-6 and float(r.max()) <= 2.0 + 1e-6
    torch.testing.assert_close(ratio, r[:, :, None].expand_as(ratio))
