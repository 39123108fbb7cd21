import numpy as np
import pytest
import torch
from tensordict import TensorDict

from giveway.config import CurriculumConfig, EnvConfig, GapScheduleConfig
from giveway.curricula import Curriculum, Episode, Slots, finished_episodes, gap_schedule
from giveway.curricula.counter import SuccessCounter
from giveway.env import make_slot_params


def slots(n=4, instances=1):
    return Slots([make_slot_params(n, EnvConfig()) for _ in range(instances)])


def ep(slot, ok=True, step=0, gap=float("nan"), share=float("nan")):
    return Episode(slot, step, ok, ok, not ok, False, False, 10.0, gap, share)


def feed(cur, *episodes):
    for e in episodes:
        cur.on_episode(e)


def test_gap_schedule_is_exactly_the_specs():
    assert gap_schedule(GapScheduleConfig()) == [
        2.0,
        1.9,
        1.8,
        1.7,
        1.6,
        1.5,
        1.4,
        1.3,
        1.2,
        1.1,
        1.0,
        0.95,
        0.9,
        0.85,
    ]


def test_consecutive_rule_and_reset_on_failure():
    c = SuccessCounter(1, "consecutive", streak=5)
    assert [c.update(0, True) for _ in range(4)] == [False] * 4
    assert not c.update(0, False) and c.count[0] == 0  # any other ending resets C
    assert [c.update(0, True) for _ in range(5)] == [False] * 4 + [True]
    assert c.count[0] == 0  # C <- 0 when the rule fires


def test_window_rule():
    c = SuccessCounter(1, "window", window=10, window_rate=0.8)
    fired = [c.update(0, i % 5 != 0) for i in range(10)]  # 8 of 10
    assert fired == [False] * 9 + [True] and len(c.recent[0]) == 0
    with pytest.raises(ValueError, match="curriculum.advance"):
        SuccessCounter(1, "sometimes")


def test_bootstrap_k_decays_by_075_after_5_successes_then_gap_starts():
    s = slots(2)
    cur = Curriculum(CurriculumConfig(), s)
    assert np.allclose(s.get("bootstrap_weight"), 1.0) and np.allclose(s.get("gap_width"), 2.0)
    feed(cur, *[ep(0) for _ in range(5)])
    assert cur.bootstrap.k[0] == pytest.approx(300.0) and cur.bootstrap.k[1] == 400.0
    assert s.get("bootstrap_weight")[0] == pytest.approx(0.75)
    feed(cur, ep(0), ep(0), ep(0, ok=False), *[ep(0) for _ in range(4)])
    assert cur.bootstrap.k[0] == pytest.approx(300.0)  # the failure reset C
    # 400 * 0.75^n < 1 first at n = 21: then k = 0 and the gap curriculum takes over
    for _ in range(20):
        feed(cur, *[ep(0) for _ in range(5)])
    assert cur.bootstrap.k[0] == 0.0 and s.get("bootstrap_weight")[0] == 0.0
    assert cur.phase[0] == 1 and cur.gap.gap[0] == 2.0
    feed(cur, *[ep(0) for _ in range(5)])
    assert cur.gap.gap[0] == pytest.approx(1.9) and s.get("gap_width")[0] == pytest.approx(1.9)
    assert cur.gap.gap[1] == 2.0 and cur.phase[1] == 0  # slot 1 is on its own


@pytest.mark.parametrize(
    "field, value", [("k0", 0.0), ("decay", 1.0), ("decay", 0.0), ("k_min", -1.0)]
)
def test_bootstrap_settings_that_never_end_or_never_start_are_refused(field, value):
    cfg = CurriculumConfig()
    setattr(cfg.bootstrap, field, value)
    with pytest.raises(ValueError, match="curriculum.bootstrap needs k0 > 0, 0 < decay < 1"):
        Curriculum(cfg, slots(2))


def test_a_gap_level_past_this_schedule_is_refused():
    state = Curriculum(CurriculumConfig(), slots(2)).state_dict()
    state["gap"]["level"] = [13, 20]
    with pytest.raises(ValueError, match="past this run's 14-width schedule"):
        Curriculum(CurriculumConfig(), slots(2)).load_state_dict(state)


def test_ablation_presets():
    for name, boot, gap, w, g in [
        ("gap_only", False, True, 0.0, 2.0),
        ("bootstrap_only", True, False, 1.0, 0.85),
        ("end_to_end", False, False, 0.0, 0.85),
    ]:
        cfg = CurriculumConfig(name=name)
        cfg.bootstrap.enabled, cfg.gap.enabled = boot, gap
        s = slots(2)
        cur = Curriculum(cfg, s)
        assert np.allclose(s.get("bootstrap_weight"), w) and np.allclose(s.get("gap_width"), g)
        feed(cur, *[ep(0) for _ in range(5)])
        if name == "gap_only":
            assert cur.gap.gap[0] == pytest.approx(1.9)
        if name == "end_to_end":
            assert cur.done


def test_global_scope_moves_every_slot_together():
    cfg = CurriculumConfig(scope="global")
    s = slots(3, instances=2)
    cur = Curriculum(cfg, s)
    feed(cur, ep(0), ep(4), ep(5), ep(1), ep(2))
    assert np.allclose(s.get("bootstrap_weight"), 0.75) and s.size == 6


def test_state_survives_save_and_load():
    s = slots(2)
    cur = Curriculum(CurriculumConfig(), s)
    feed(cur, *[ep(1) for _ in range(8)])
    state = cur.state_dict()
    s2 = slots(2)
    cur2 = Curriculum(CurriculumConfig(), s2)
    cur2.load_state_dict(state)
    assert np.allclose(cur2.bootstrap.k, cur.bootstrap.k)
    assert cur2.bootstrap.counter.count.tolist() == [0, 3]
    assert np.allclose(s2.get("bootstrap_weight"), s.get("bootstrap_weight"))
    with pytest.raises(ValueError, match="num_envs"):
        Curriculum(CurriculumConfig(), slots(3)).load_state_dict(state)


def at_target(**randomisation):
    """A curriculum at the target from the start, with the randomisation curriculum on."""
    cfg = CurriculumConfig(name="end_to_end", advance="window", window=10, window_rate=0.8)
    cfg.bootstrap.enabled = cfg.gap.enabled = False
    cfg.randomisation.enabled = True
    for name, value in randomisation.items():
        setattr(cfg.randomisation, name, value)
    return cfg


def test_randomisation_rises_at_the_target_on_clean_successes_only():
    """`curriculum.randomisation`: off, every slot draws the env's randomisation in full;
    on, the share starts at `start` and rises by `step` only at the target gap, each time the
    rule fires on episodes with no contact (a goal reached while scraping does not count)."""
    off = slots(2)
    Curriculum(CurriculumConfig(), off)
    assert np.allclose(off.get("randomisation"), 1.0)

    cfg = at_target(step=0.4)
    cfg.advance, cfg.streak = "consecutive", 5
    s = slots(2)
    cur = Curriculum(cfg, s)
    assert np.allclose(s.get("randomisation"), 0.0)
    scraped = Episode(0, 0, True, False, False, True, False, 10.0)  # goal, but a wall contact
    feed(cur, *[scraped for _ in range(10)])
    assert cur.randomisation.scale[0] == 0.0
    feed(cur, *[ep(0) for _ in range(5)])
    assert cur.randomisation.scale.tolist() == [0.4, 0.0]
    assert s.get("randomisation").tolist() == [0.4, 0.0]
    # the episode running at the step was drawn at 0: not counted; 0.8 after 5 drawn at 0.4
    feed(cur, ep(0, share=0.0), *[ep(0, share=0.4) for _ in range(4)])
    assert cur.randomisation.scale[0] == pytest.approx(0.4) and cur.randomisation.stale == 1
    # one kept nominal by env.randomised_fraction (-1) is the same at any share: counted
    feed(cur, ep(0, share=-1.0))
    assert cur.randomisation.scale[0] == pytest.approx(0.8)
    assert cur.log()["curriculum/randomisation_stale"] == 1.0
    feed(cur, *[ep(0) for _ in range(12)])
    assert cur.randomisation.scale[0] == 1.0  # capped
    assert cur.log()["curriculum/randomisation_mean"] == pytest.approx(0.5)

    before = CurriculumConfig()  # the gap curriculum keeps the share where it starts
    before.randomisation.enabled = True
    cur4 = Curriculum(before, slots(1))
    cur4.bootstrap.k[:] = 0.0  # past the bootstrap
    feed(cur4, *[ep(0) for _ in range(5)])
    assert cur4.gap.gap[0] == pytest.approx(1.9) and cur4.randomisation.scale[0] == 0.0

    own = at_target(window_rate=0.6)  # the curriculum's own rate is 0.8
    cur5 = Curriculum(own, slots(1))
    feed(cur5, *[ep(0, ok=i % 3 != 0) for i in range(10)])  # 6 clean of 10
    assert cur5.randomisation.scale[0] == pytest.approx(0.1)

    for bad in ({"step": 0.0}, {"start": 1.5}, {"window_rate_down": 0.9}):
        with pytest.raises(ValueError, match="curriculum.randomisation"):
            Curriculum(at_target(**bad), slots(1))
    quiet = CurriculumConfig()  # off: its fields are not checked
    quiet.randomisation.window_rate_down = 0.9
    Curriculum(quiet, slots(1))


def test_randomisation_counts_only_episodes_drawn_at_the_units_share_in_global_scope():
    """One unit over 6 slots: after a step, the episodes still drawn at the old share (one
    running in each slot at the step, or more: a slot may finish twice before another once)
    are not counted, so the next window holds only episodes of the new share."""
    cfg = at_target(step=0.5)
    cfg.scope = "global"
    cur = Curriculum(cfg, slots(3, instances=2))
    feed(cur, *[ep(i % 6, share=0.0) for i in range(10)])
    assert cur.randomisation.scale[0] == 0.5
    feed(cur, *[ep(i % 6, share=0.0) for i in range(7)])  # slot 0 twice
    feed(cur, *[ep(i % 6, share=0.5) for i in range(9)])
    assert cur.randomisation.scale[0] == 0.5 and cur.randomisation.stale == 7
    feed(cur, ep(0, share=0.5))
    assert cur.randomisation.scale[0] == 1.0


def test_randomisation_steps_down_with_window_rate_down_never_below_start():
    cur = Curriculum(at_target(start=0.2, window_rate_down=0.3), slots(1))
    feed(cur, *[ep(0) for _ in range(20)])  # two clean windows
    assert cur.randomisation.scale[0] == pytest.approx(0.4)
    feed(cur, ep(0, share=0.3))  # drawn before the step: not counted
    feed(cur, *[ep(0, ok=i % 2 == 0) for i in range(10)])  # 5 of 10: between, nothing
    assert cur.randomisation.scale[0] == pytest.approx(0.4)
    feed(cur, *[ep(0, ok=i == 0) for i in range(7)])  # the window: 3 of the last 10 = 0.3
    assert cur.randomisation.scale[0] == pytest.approx(0.3)
    feed(cur, *[ep(0, ok=False) for _ in range(40)])
    assert cur.randomisation.scale[0] == pytest.approx(0.2)


def test_randomisation_state_resumes_only_a_run_that_had_it_on():
    cfg = at_target(step=0.25)
    cur = Curriculum(cfg, slots(2))
    feed(cur, *[ep(0) for _ in range(21)])
    assert cur.randomisation.scale.tolist() == [0.5, 0.0]
    s2 = slots(2)
    cur2 = Curriculum(cfg, s2)
    cur2.load_state_dict(cur.state_dict())
    assert s2.get("randomisation").tolist() == [0.5, 0.0]
    # a run that had it off (share 1 everywhere) continued with it on starts at `start`
    was_off = Curriculum(at_target(enabled=False), slots(2)).state_dict()
    assert was_off["randomisation"]["scale"] == [1.0, 1.0]
    cur3 = Curriculum(cfg, slots(2))
    cur3.load_state_dict(was_off)
    assert cur3.randomisation.scale.tolist() == [0.0, 0.0]
    older = cur.state_dict()
    del older["randomisation"]  # a checkpoint from before it
    cur4 = Curriculum(cfg, slots(2))
    cur4.load_state_dict(older)
    assert cur4.randomisation.scale.tolist() == [0.0, 0.0]
    # continued with another step: the share is kept, on the new grid (rounded up)
    cur5 = Curriculum(at_target(step=0.2), slots(2))
    cur5.load_state_dict(cur.state_dict())
    assert cur5.randomisation.scale.tolist() == [pytest.approx(0.6), 0.0]


def test_count_episodes_nominal_leaves_the_randomised_ones_out_of_the_gap_rule():
    """`curriculum.count_episodes=nominal`: randomised episodes (share >= 0) failing at the
    narrow gap do not hold the gap curriculum back; the nominal ones (-1) step it, and the
    count survives a checkpoint."""
    cfg = CurriculumConfig(name="gap_only", advance="window", window=10, window_rate=0.8)
    cfg.bootstrap.enabled = False
    mixed = [ep(0, ok=i % 2 == 0, share=1.0 if i % 2 else -1.0) for i in range(20)]
    every = Curriculum(cfg, slots(1))
    feed(every, *mixed)  # half fail: 50 % < 80 %, no step
    assert (
        every.gap.gap[0] == pytest.approx(2.0) and every.log()["curriculum/skipped_randomised"] == 0
    )
    cfg.count_episodes = "nominal"
    nominal = Curriculum(cfg, slots(1))
    feed(nominal, *mixed)  # the 10 nominal ones all succeed
    assert nominal.gap.gap[0] == pytest.approx(1.9)
    assert nominal.log()["curriculum/skipped_randomised"] == 10.0
    again = Curriculum(cfg, slots(1))
    again.load_state_dict(nominal.state_dict())
    assert again.skipped == 10
    cfg.count_episodes = "randomised"
    with pytest.raises(ValueError, match="curriculum.count_episodes"):
        Curriculum(cfg, slots(1))


def test_finished_episodes_in_finishing_order():
    e, t = 3, 4
    done = torch.zeros(e, t, 1, dtype=torch.bool)
    done[2, 1] = done[0, 3] = done[1, 1] = True
    info = {
        k: torch.zeros(e, t, 1, dtype=torch.bool)
        for k in ("all_reached", "robot_collision", "obstacle_contact", "success")
    }
    info["all_reached"][1, 1] = info["success"][1, 1] = True
    info["all_reached"][2, 1] = info["robot_collision"][2, 1] = True
    info["time"] = torch.full((e, t, 1), 7.5)
    info["gap_width"] = torch.full((e, t, 1), 1.3)
    info["randomisation"] = torch.full((e, t, 1), 0.25)
    info["layout"] = torch.zeros(e, t, 1, dtype=torch.int64)
    info["layout"][2] = 1  # slot 2 drives the road
    batch = TensorDict(
        {"next": {"done": done, "truncated": done & False, "info": info}}, batch_size=[e, t]
    )
    eps = finished_episodes(batch)
    assert [(x.slot, x.step) for x in eps] == [(1, 1), (2, 1), (0, 3)]
    assert [x.curriculum_success for x in eps] == [True, False, False]
    assert eps[1].robot_collision and eps[0].success and eps[0].seconds == 7.5
    assert eps[0].gap_width == pytest.approx(1.3) and eps[0].randomisation == 0.25
    assert [x.layout for x in eps] == ["tunnel", "road", "tunnel"]


@pytest.mark.parametrize("skip", [False, True])
def test_episodes_drawn_at_the_wider_gap_count_at_the_new_one_unless_skipped(skip):
    cfg = CurriculumConfig(name="gap_only")
    cfg.bootstrap.enabled = False
    cfg.gap.skip_stale = skip
    cur = Curriculum(cfg, slots(2))
    feed(cur, *[ep(0, gap=2.0) for _ in range(5)])
    assert cur.gap.gap[0] == pytest.approx(1.9)
    feed(cur, *[ep(0, gap=2.0) for _ in range(5)])  # still running when the rule fired
    assert cur.gap.stale == 5
    if not skip:  # the SPEC's counter: every finished episode counts
        assert cur.gap.gap[0] == pytest.approx(1.8)
        return
    assert cur.gap.gap[0] == pytest.approx(1.9)
    feed(cur, *[ep(0, gap=1.9) for _ in range(5)])
    assert cur.gap.gap[0] == pytest.approx(1.8)
    assert cur.log()["curriculum/gap_stale"] == 5.0


def test_randomised_bootstrap_decays_on_its_layouts_randomised_episodes_only():
    """`curriculum.randomised_bootstrap` (ours): off, no weight; on, k starts at `k` in the
    slots' `randomised_bootstrap_<layout>` of its layouts only, and decays by the bootstrap's
    0.75 each time the rule fires on randomised episodes of those layouts, to 0 below k_min;
    nominal episodes and other layouts leave it alone; its state survives a checkpoint."""
    off = slots(2)
    Curriculum(CurriculumConfig(), off)
    assert not off.get("randomised_bootstrap_road").any()

    cfg = CurriculumConfig(scope="global", advance="consecutive", streak=5)
    cfg.randomised_bootstrap.enabled = True
    cfg.randomised_bootstrap.layouts = ["road"]
    cfg.randomised_bootstrap.k = 2.0
    s = slots(2)
    cur = Curriculum(cfg, s)
    assert np.allclose(s.get("randomised_bootstrap_road"), 2.0 / 400)
    assert not s.get("randomised_bootstrap_tunnel").any()

    def road(ok=True, share=1.0, layout="road"):
        return Episode(0, 0, ok, ok, not ok, False, False, 10.0, 2.0, share, layout)

    feed(cur, *[road(share=-1.0) for _ in range(5)], *[road(layout="tunnel") for _ in range(5)])
    assert cur.randomised_bootstrap.k.tolist() == [2.0]  # nominal, or not its layout
    assert cur.bootstrap.k.tolist() == [225.0]  # the SPEC's bootstrap: two streaks, as before
    feed(cur, *[road() for _ in range(4)], road(ok=False), *[road() for _ in range(5)])
    assert cur.randomised_bootstrap.k.tolist() == [1.5]  # one streak of five
    assert np.allclose(s.get("randomised_bootstrap_road"), 1.5 / 400)
    assert cur.log()["curriculum/randomised_k_mean"] == 1.5

    state = cur.state_dict()
    s2 = slots(2)
    cur2 = Curriculum(cfg, s2)
    cur2.load_state_dict(state)
    assert cur2.randomised_bootstrap.k.tolist() == [1.5]
    assert np.allclose(s2.get("randomised_bootstrap_road"), 1.5 / 400)

    feed(cur, *[road() for _ in range(5)])  # 1.125, then 0.84 < k_min: off
    feed(cur, *[road() for _ in range(5)])
    assert cur.randomised_bootstrap.k.tolist() == [0.0]
    assert not s.get("randomised_bootstrap_road").any()
    cfg.randomised_bootstrap.layouts = ["maze"]
    with pytest.raises(ValueError, match="randomised_bootstrap.layouts"):
        Curriculum(cfg, slots(2))
