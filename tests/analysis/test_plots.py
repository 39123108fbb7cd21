"""Episode figures: the PNG, the GIF and the gallery index, on real recorded episodes."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.text import Text
from PIL import Image

from giveway.analysis.plots import animate_episode, plot_episode, plot_gallery_index

Label = namedtuple("Label", "name robot start end other")
LABELS = (Label("give-way", 0, 2.0, 5.0, 1), Label("close call", 1, 3.0, 3.0, 0))


def _episode(layout: str):
    from giveway.config import NoiseConfig
    from giveway.env import GiveWayEnv
    from giveway.evaluation.harness import run_trials
    from giveway.policies.base import ControllerPolicy
    from giveway.policies.rules import RR

    env = GiveWayEnv(
        num_envs=1,
        num_robots=2,
        gap_width=1.5,
        seed=0,
        noise=NoiseConfig(name="none", dropout=0.0),
        episode_seconds=12.0,
        layout=layout,
    )
    try:
        (trial,) = run_trials(env, ControllerPolicy(RR(1, 2)), 1, record=True)
        return trial.trajectory, env.scenes[0]
    finally:
        env.close()


@pytest.fixture(scope="module")
def tunnel():
    return _episode("tunnel")


@pytest.fixture(scope="module")
def road():
    return _episode("road")


def _texts(fig: Figure) -> list[str]:
    return [t.get_text() for t in fig.findobj(Text)]


def _check_png(path, colours=((31, 119, 180), (255, 127, 14))) -> None:
    assert path.stat().st_size > 10_000
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape[0] > 200 and img.shape[1] > 400
    flat = img.reshape(-1, 3)
    assert len(np.unique(flat, axis=0)) > 50  # walls, paths, footprints, text: not blank
    for c in colours:  # solid end footprints in the project's robot colours
        assert (flat == c).all(-1).any(), c


def test_png_written_with_behaviour_labels(tunnel, tmp_path):
    traj, scene = tunnel
    out = tmp_path / "sub" / "ep.png"
    fig = plot_episode(traj, scene, LABELS, title="RR, gap 1.5 m", path=out)
    assert isinstance(fig, Figure)
    _check_png(out)
    texts = _texts(fig)
    for name in ("give-way", "close call"):
        assert any(name in t for t in texts), name
    assert "RR, gap 1.5 m" in texts
    assert any("time [s]" in t for t in texts)


def test_gif_has_frames(tunnel, tmp_path):
    traj, scene = tunnel
    t = len(traj["time"])
    out = animate_episode(traj, scene, tmp_path / "ep.gif", behaviours=LABELS)
    with Image.open(out) as im:
        assert im.n_frames == t > 1
        assert im.width <= 500
    out2 = animate_episode(traj, scene, tmp_path / "ep2.gif", fps=5, every=3)
    with Image.open(out2) as im:
        assert im.n_frames == len(range(0, t, 3)) + ((t - 1) % 3 != 0)
        assert im.info["duration"] == 200


def test_road_layout(road, tmp_path):
    traj, scene = road
    assert scene.layout == "road" and scene.circles()
    plot_episode(traj, scene, LABELS, path=tmp_path / "road.png")
    _check_png(tmp_path / "road.png")
    with Image.open(animate_episode(traj, scene, tmp_path / "road.gif")) as im:
        assert im.n_frames > 1


def test_single_robot(tunnel, tmp_path):
    traj, scene = tunnel
    one = {k: (v if k == "time" else v[:, :1]) for k, v in traj.items()}
    fig = plot_episode(one, scene, [Label("stop", 0, 1.0, 2.0, None)], path=tmp_path / "one.png")
    _check_png(tmp_path / "one.png", colours=((31, 119, 180),))
    assert any("stop" in t for t in _texts(fig))
    with Image.open(animate_episode(one, scene, tmp_path / "one.gif")) as im:
        assert im.n_frames > 1
    with pytest.raises(ValueError, match="robot 1"):
        plot_episode(one, scene, LABELS)


def test_contacts_and_given_axes(tunnel, tmp_path):
    traj, scene = tunnel
    hit = dict(traj, contact=np.asarray(traj["contact"]).copy())
    hit["contact"][10:14, 0] = True
    fig = Figure()
    left, _ = fig.subplots(1, 2)
    assert plot_episode(hit, scene, ax=left) is fig
    crosses = [ln for ln in left.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and len(crosses[0].get_xdata()) == 4
    assert any(h.get_label() == "obstacle contact" for h in left.get_legend().legend_handles)
    assert isinstance(crosses[0], Line2D)
    animate_episode(hit, scene, tmp_path / "hit.gif")


def test_gallery_index(tmp_path):
    path = plot_gallery_index(
        [
            ("RR gap 1.5", "png/rr 1.5.png", "gif/rr_1.5.gif", "give-way by R0 at 2.0 s"),
            ("MAPPO gap 1.2", "png/mappo.png", None, ["close call R0/R1", "give-way R1"]),
        ],
        tmp_path / "behaviours" / "index.md",
    )
    text = path.read_text()
    assert text.startswith("# Behaviour gallery")
    assert "## RR gap 1.5" in text and "## MAPPO gap 1.2" in text
    assert "![RR gap 1.5](png/rr%201.5.png)" in text
    assert "(gif/rr_1.5.gif)" in text and text.count(".gif") == 1
    assert "give-way by R0 at 2.0 s" in text and "- close call R0/R1" in text


def test_repeated_behaviours_share_one_label(tunnel, tmp_path):
    traj, scene = tunnel
    # the same close call every 0.1 s (the robot moves under 0.5 m meanwhile): one
    # label with its count and time span, not one box stacked on another per repeat
    repeats = [Label("close call", 1, t, t, 0) for t in (0.0, 0.1, 0.2, 0.3)]
    fig = plot_episode(traj, scene, [*repeats, LABELS[0]], path=tmp_path / "rep.png")
    labels = [t for t in _texts(fig) if "close call" in t and "@" in t]  # not the legend's
    assert labels == ["R1 close call (with R0) ×4 @ 0.0–0.3 s"]
    assert any("give-way" in t for t in _texts(fig))
