import pytest

from giveway.config import AlgoConfig
from giveway.training.schedule import entropy_coeff, learning_rate, stalled


def test_the_weight_rises_only_after_enough_batches_mostly_timed_out():
    algo = AlgoConfig(entropy_coeff=0.005, entropy_coeff_stalled=0.02, stall_batches=3)
    assert not stalled(algo, [90.0, 90.0])  # too few batches to judge
    assert stalled(algo, [0.0, 60.0, 50.0, 45.0])  # the last three average 51.7 %
    assert not stalled(algo, [90.0, 60.0, 40.0, 45.0])  # older batches do not count
    assert entropy_coeff(algo, False, [100.0] * 3) == 0.02
    assert entropy_coeff(algo, False, [10.0] * 3) == 0.005


def test_the_target_weight_wins_over_the_stall_rule_and_off_means_off():
    algo = AlgoConfig(
        entropy_coeff=0.005, entropy_coeff_at_target=0.002, entropy_coeff_stalled=0.02
    )
    full = [100.0] * algo.stall_batches
    assert entropy_coeff(algo, False, full) == 0.02  # stalled before the target
    assert entropy_coeff(algo, True, full) == 0.002  # stalled at the target
    assert entropy_coeff(algo, True, [0.0] * algo.stall_batches) == 0.002
    # without a target weight the stall rule holds at the target too (session 21's runs)
    no_target = AlgoConfig(entropy_coeff=0.005, entropy_coeff_stalled=0.02)
    assert entropy_coeff(no_target, True, full) == 0.02
    off = AlgoConfig(entropy_coeff=0.005)
    assert entropy_coeff(off, False, full) == pytest.approx(0.005)


def test_the_learning_rate_changes_only_at_the_target_and_only_when_set():
    algo = AlgoConfig(lr=1e-4, lr_at_target=3e-4)
    assert learning_rate(algo, False) == 1e-4
    assert learning_rate(algo, True) == 3e-4
    assert learning_rate(AlgoConfig(lr=1e-4), True) == 1e-4
    wait = AlgoConfig(lr=1e-4, lr_at_target=3e-5, lr_at_target_after=1000)
    assert learning_rate(wait, True, 999) == 1e-4  # still the rise at the target gap
    assert learning_rate(wait, True, 1000) == 3e-5
    assert learning_rate(wait, False, 5000) == 1e-4  # not at the target: never
