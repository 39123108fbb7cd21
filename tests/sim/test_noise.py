import numpy as np

from giveway.sim.noise import corrupt_maps


def full_maps(worlds=4):
    maps = np.zeros((worlds, 2, 80, 80), dtype=np.uint8)
    maps[:, :, :40] = 1  # half occupied
    return maps


def test_dropout_rate_and_only_occupied_cells():
    rngs = [np.random.default_rng(i) for i in range(4)]
    maps = corrupt_maps(full_maps(), rngs, np.array([0.0, 0.05, 0.15, 0.5]), np.zeros(4))
    kept = maps[:, :, :40].mean(axis=(1, 2, 3))
    assert kept[0] == 1.0
    assert np.allclose(kept[1:], [0.95, 0.85, 0.5], atol=0.01)
    assert maps[:, :, 40:].sum() == 0  # free cells stay free without false positives


def test_false_positive_rate():
    rngs = [np.random.default_rng(i) for i in range(2)]
    maps = corrupt_maps(full_maps(2), rngs, np.zeros(2), np.array([0.0, 0.005]))
    assert maps[0, :, 40:].sum() == 0
    assert abs(maps[1, :, 40:].mean() - 0.005) < 0.002


def test_same_seed_same_noise_and_worlds_independent():
    a = corrupt_maps(
        full_maps(2), [np.random.default_rng(s) for s in (1, 2)], np.full(2, 0.1), np.full(2, 0.01)
    )
    b = corrupt_maps(
        full_maps(2), [np.random.default_rng(s) for s in (1, 3)], np.full(2, 0.1), np.full(2, 0.01)
    )
    assert np.array_equal(a[0], b[0]) and not np.array_equal(a[1], b[1])
