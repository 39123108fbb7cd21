"""The actor average's checkpoint state: kept once, resumed to the same average."""

import torch

from giveway.training.averaging import average_state, make_average, restore_average


def _step(net: torch.nn.Module) -> None:
    with torch.no_grad():
        for p in net.parameters():
            p.add_(1.0)


def test_a_resumed_average_continues_where_it_stopped():
    torch.manual_seed(0)
    live = torch.nn.Linear(3, 2)
    average = make_average(live, 0.5)
    for _ in range(3):
        _step(live)
        average.update_parameters(live)
    state = {"actor": average.module.state_dict(), "actor_ema": average_state(average)}
    assert state["actor_ema"].keys() == {"n_averaged"}

    resumed = make_average(live, 0.5)  # a fresh start copies the live actor, not the average
    restore_average(resumed, state)
    assert int(resumed.n_averaged) == 3
    _step(live)
    average.update_parameters(live)
    resumed.update_parameters(live)
    for a, b in zip(average.module.parameters(), resumed.module.parameters(), strict=True):
        assert torch.equal(a, b)


def test_older_checkpoints_with_the_weights_twice_still_resume():
    live = torch.nn.Linear(3, 2)
    average = make_average(live, 0.9)
    _step(live)
    average.update_parameters(live)
    _step(live)
    average.update_parameters(live)
    old = {"actor": average.module.state_dict(), "actor_ema": average.state_dict()}
    resumed = make_average(torch.nn.Linear(3, 2), 0.9)
    restore_average(resumed, old)
    assert int(resumed.n_averaged) == 2
    for a, b in zip(average.module.parameters(), resumed.module.parameters(), strict=True):
        assert torch.equal(a, b)
