"""Figures of recorded episodes: a top-down still (Fig. 6 style), an animated GIF, and a
Markdown index of a gallery of both.

Inputs are what `run_trials(..., record=True)` keeps in `Trial.trajectory` (time [T], pose
[T, R, 3], goal [T, R, 2], contact [T, R], ...) and the episode's `Scene`. Behaviour labels are
duck-typed (`name`, `robot`, `start`, `end`, `other`) so this module does not depend on the
detector that produced them. Everything renders off-screen: the still through matplotlib's Agg
canvas (no pyplot, so no global backend change and no figure manager to leak), the GIF with
Pillow directly, which is an order of magnitude faster than re-drawing a matplotlib figure
per frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol
from urllib.parse import quote

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Patch, Polygon, Rectangle
from matplotlib.transforms import offset_copy
from PIL import Image, ImageDraw, ImageFont

from giveway.sim.geometry import Scene, footprint_corners
from giveway.sim.render import ROBOT_COLOURS, WALL, robot_colour

Trajectory = Mapping[str, np.ndarray]
ROAD_EDGE = (165, 165, 165)  # the road's verge: lighter than walls, it is drivable-looking
CONTACT = (214, 39, 40)
SIDE = 0.3  # side / end wall thickness, as `Scene.rects` draws them
BEHAVIOUR_MARKERS = ("*", "D", "P", "X", "^", "s", "v", "p")
GROUP_RADIUS = 0.5  # m: a behaviour repeated within this of its first label shares it


class Behaviour(Protocol):
    """What a behaviour label needs to carry (the detector's records satisfy it)."""

    name: str
    robot: int
    start: float
    end: float
    other: int | None


# --------------------------------------------------------------------------- shared helpers


def _arrays(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """time [T] and pose [T, R, 3], validated: every figure needs these two."""
    if "time" not in traj or "pose" not in traj:
        raise ValueError(
            "trajectory needs 'time' [T] and 'pose' [T, R, 3] (run_trials record=True)"
        )
    time = np.asarray(traj["time"], dtype=np.float64).reshape(-1)
    pose = np.asarray(traj["pose"], dtype=np.float64)
    if pose.ndim != 3 or pose.shape[-1] != 3 or pose.shape[0] != time.shape[0] or len(time) < 1:
        raise ValueError(
            f"trajectory: pose must be [T, R, 3] with T = len(time) >= 1, got pose "
            f"{pose.shape} and time {time.shape}"
        )
    return time, pose


def _goals(traj: Trajectory, r: int) -> list[np.ndarray]:
    """Distinct goals [k, 2] of each robot over the episode (usually one)."""
    if "goal" not in traj:
        return [np.zeros((0, 2)) for _ in range(r)]
    goal = np.asarray(traj["goal"], dtype=np.float64)
    return [np.unique(np.round(goal[:, i], 3), axis=0) for i in range(r)]


def _extent(
    scene: Scene, pose: np.ndarray, goals: list[np.ndarray], goal_radius: float, margin: float
) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1): the region the robots used (footprints and goals) and the gap, plus
    `margin`, along the corridor; the corridor's full width across it (it is narrow, and the
    side walls say what the robots were squeezed by)."""
    pts = [footprint_corners(pose).reshape(-1, 2)]
    for g in goals:
        if len(g):
            pts += [g - goal_radius, g + goal_radius]
    pts.append(np.array([[-0.5, scene.gap_edges[0]], [0.5, scene.gap_edges[1]]]))
    pts = np.concatenate(pts)
    lo_x, hi_x = scene.x_min - SIDE - 0.2, scene.x_max + SIDE + 0.2
    x0 = max(float(pts[:, 0].min()) - margin, lo_x)
    x1 = min(float(pts[:, 0].max()) + margin, hi_x)
    half = scene.half_width + SIDE + 0.2
    return x0, x1, -half, half


def _tint(col: Sequence[float], towards: float, amount: float) -> np.ndarray:
    """`col` mixed `amount` of the way towards grey level `towards` (same units as `col`)."""
    c = np.asarray(col, dtype=np.float64)
    return c + (towards - c) * amount


def _label(b: Any) -> str:
    other = getattr(b, "other", None)
    return f"R{b.robot} {b.name}" + ("" if other is None else f" (with R{other})")


def _frame_at(time: np.ndarray, t: float) -> int:
    return int(np.clip(np.searchsorted(time, t - 1e-9), 0, len(time) - 1))


def _check_behaviours(behaviours: Iterable[Any], r: int) -> list[Any]:
    out = list(behaviours)
    for b in out:
        if not 0 <= int(b.robot) < r:
            raise ValueError(f"behaviour {b.name!r}: robot {b.robot} not in this episode (R={r})")
    return out


# --------------------------------------------------------------------------- the still


def plot_episode(
    traj: Trajectory,
    scene: Scene,
    behaviours: Iterable[Behaviour] = (),
    title: str = "",
    path: str | Path | None = None,
    ax: Axes | None = None,
    *,
    goal_radius: float = 0.5,
    footprint_every: float = 2.0,
    margin: float = 1.0,
    dpi: int = 150,
) -> Figure:
    """Top-down figure of one episode, for reading a behaviour off at a glance.

    Walls and bollards grey; each robot's centre path coloured by time in its own colour
    ramp (pale at the start, dark at the end; the strip on the right is the time scale in
    seconds); its footprint every `footprint_every` s faded, start (light) and end (dark)
    footprints solid with a heading tick; goals as dashed circles; obstacle contacts as red
    x; each behaviour as a marker and label where it starts, its span highlighted along the
    path and a dotted line to the other robot involved. Saved as PNG to `path` if given.
    """
    time, pose = _arrays(traj)
    n_t, r = pose.shape[:2]
    goals = _goals(traj, r)
    behaviours = _check_behaviours(behaviours, r)
    x0, x1, y0, y1 = _extent(scene, pose, goals, goal_radius, margin)

    if ax is None:
        width = 8.0
        height = min(max(width * (y1 - y0) / (x1 - x0) + 1.4, 3.0), 9.0)
        fig = Figure(figsize=(width, height), dpi=dpi)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
    fig = ax.figure
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=10)

    _draw_scene(ax, scene, x0, x1)
    handles: list[Any] = []
    t0, t1 = float(time[0]), float(max(time[-1], time[0] + 1e-6))
    norm = Normalize(t0, t1)
    dt = float(np.median(np.diff(time))) if n_t > 1 else 0.1
    step = max(1, round(footprint_every / max(dt, 1e-6)))
    marks = sorted(set(range(0, n_t, step)) - {0, n_t - 1})
    cmaps = []
    for i in range(r):
        col = robot_colour(i) / 255.0
        cmap = LinearSegmentedColormap.from_list(
            f"robot{i}", [_tint(col * 255, 255, 0.6) / 255, col, _tint(col * 255, 0, 0.45) / 255]
        )
        cmaps.append(cmap)
        xy = pose[:, i, :2]
        if n_t > 1:
            seg = np.stack([xy[:-1], xy[1:]], axis=1)
            lc = LineCollection(seg, cmap=cmap, norm=norm, linewidths=2.2, zorder=4)
            lc.set_array((time[:-1] + time[1:]) / 2)
            ax.add_collection(lc)
        for k in marks:
            _footprint(ax, pose[k, i], col, face_alpha=0.10, edge_alpha=0.45, lw=0.7, zorder=2)
        _footprint(ax, pose[0, i], _tint(col, 1.0, 0.55), edge=col, lw=1.4, zorder=3, tick=True)
        _footprint(ax, pose[-1, i], col, edge=_tint(col, 0.0, 0.45), lw=1.4, zorder=3, tick=True)
        ax.text(
            *pose[0, i, :2],
            f"R{i}",
            ha="center",
            va="center",
            fontsize=7,
            zorder=6,
            color=_tint(col, 0.0, 0.6),
            fontweight="bold",
        )
        for g in goals[i]:
            ax.add_patch(CirclePatch(g, goal_radius, fill=False, ec=col, lw=1.4, ls="--", zorder=3))
            ax.plot(*g, marker="+", color=col, ms=6, zorder=3)
        handles.append(Patch(fc=col, ec=_tint(col, 0.0, 0.45), label=f"robot {i}"))

    handles += [
        Patch(fc=(0.85, 0.85, 0.85), ec=(0.5, 0.5, 0.5), label="start"),
        Patch(fc=(0.45, 0.45, 0.45), ec=(0.2, 0.2, 0.2), label="end"),
        Patch(
            fc=(0.5, 0.5, 0.5, 0.1), ec=(0.5, 0.5, 0.5, 0.45), label=f"every {footprint_every:g} s"
        ),
        Line2D([], [], ls="--", color="0.3", marker="+", label=f"goal (r = {goal_radius:g} m)"),
    ]
    if "contact" in traj:
        contact = np.asarray(traj["contact"], dtype=bool).reshape(n_t, r)
        hit = np.argwhere(contact)
        if len(hit):
            ax.plot(
                pose[hit[:, 0], hit[:, 1], 0],
                pose[hit[:, 0], hit[:, 1], 1],
                ls="none",
                marker="x",
                color=np.array(CONTACT) / 255,
                ms=4.5,
                mew=1.2,
                zorder=7,
            )
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="none",
                    marker="x",
                    color=np.array(CONTACT) / 255,
                    label="obstacle contact",
                )
            )
    handles += _draw_behaviours(ax, time, pose, behaviours)
    _time_strip(ax, cmaps, t0, t1)
    below = offset_copy(ax.transAxes, fig=fig, y=-30, units="points")  # under the x label
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=4,
        bbox_transform=below,
        fontsize=7,
        frameon=False,
    )
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return fig


def _draw_scene(ax: Axes, scene: Scene, x0: float, x1: float) -> None:
    """Walls (tunnel) or the verges past the road edges, then bollards; the verges reach past
    the crop so the road reads as a road, not a corridor."""
    road = scene.layout == "road"
    edge = np.array(ROAD_EDGE if road else WALL) / 255
    for k, rc in enumerate(scene.rects(outer=2.0 if road else 0.0)):
        col = edge if k < 4 else np.array(WALL) / 255
        ax.add_patch(
            Rectangle(
                (rc.cx - rc.hx, rc.cy - rc.hy), 2 * rc.hx, 2 * rc.hy, fc=col, ec="none", zorder=1
            )
        )
    for c in scene.circles():
        ax.add_patch(CirclePatch((c.cx, c.cy), c.r, fc=np.array(WALL) / 255, ec="none", zorder=1))


def _footprint(
    ax: Axes,
    pose: np.ndarray,
    face: np.ndarray,
    *,
    edge: np.ndarray | None = None,
    face_alpha: float = 1.0,
    edge_alpha: float = 1.0,
    lw: float = 1.0,
    zorder: float = 2,
    tick: bool = False,
) -> None:
    corners = footprint_corners(pose)
    edge = face if edge is None else edge
    ax.add_patch(
        Polygon(
            corners,
            closed=True,
            fc=(*face[:3], face_alpha),
            ec=(*edge[:3], edge_alpha),
            lw=lw,
            zorder=zorder,
        )
    )
    if tick:  # heading: centre to the middle of the front edge
        front = corners[:2].mean(0)
        ax.plot([pose[0], front[0]], [pose[1], front[1]], color=edge, lw=lw, zorder=zorder)


def _draw_behaviours(
    ax: Axes, time: np.ndarray, pose: np.ndarray, behaviours: list[Any]
) -> list[Any]:
    """Mark each behaviour where it starts and label it; a behaviour that repeats (the same
    name, robot and other robot, starting within GROUP_RADIUS of its first label) joins that
    label as "xN @ first-last s" instead of stacking one more (a deadlock's close calls, every
    second for 40 s, would run off the figure). Labels near each other step upwards so they
    stay legible. Returns legend handles, one per behaviour name."""
    markers: dict[str, str] = {}
    placed: list[np.ndarray] = []
    groups: list[tuple[tuple[Any, ...], np.ndarray, list[Any], Any]] = []  # key, xy, members, text
    for b in sorted(behaviours, key=lambda b: (b.start, b.robot)):
        mk = markers.setdefault(b.name, BEHAVIOUR_MARKERS[len(markers) % len(BEHAVIOUR_MARKERS)])
        i, k = int(b.robot), _frame_at(time, float(b.start))
        k_end = _frame_at(time, float(b.end))
        xy = pose[k, i, :2]
        if k_end > k:
            ax.plot(
                *pose[k : k_end + 1, i, :2].T,
                color="k",
                lw=7,
                alpha=0.13,
                solid_capstyle="round",
                zorder=3.5,
            )
        other = getattr(b, "other", None)
        if other is not None and 0 <= int(other) < pose.shape[1] and int(other) != i:
            oxy = pose[k, int(other), :2]
            ax.plot([xy[0], oxy[0]], [xy[1], oxy[1]], ls=":", color="0.2", lw=1.0, zorder=5)
        ax.plot(
            *xy, marker=mk, ms=9, mfc=robot_colour(i) / 255, mec="k", mew=0.8, ls="none", zorder=8
        )
        key = (b.name, i, None if other is None else int(other))
        group = next(
            (g for g in groups if g[0] == key and np.hypot(*(xy - g[1])) < GROUP_RADIUS), None
        )
        if group is not None:
            members, text = group[2], group[3]
            members.append(b)
            first, last = float(members[0].start), float(b.start)
            text.set_text(_label(b) + f" ×{len(members)} @ {first:.1f}–{last:.1f} s")
            continue
        near = sum(float(np.hypot(*(xy - p))) < 1.2 for p in placed)
        placed.append(xy)
        text = ax.annotate(
            _label(b) + f" @ {float(b.start):.1f} s",
            xy,
            xytext=(7, 7 + 11 * near),
            textcoords="offset points",
            fontsize=7,
            zorder=9,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6", "alpha": 0.85},
        )
        groups.append((key, xy, [b], text))
    return [
        Line2D([], [], ls="none", marker=m, mfc="0.8", mec="k", ms=8, label=n)
        for n, m in markers.items()
    ]


def _time_strip(ax: Axes, cmaps: list[LinearSegmentedColormap], t0: float, t1: float) -> None:
    """Colour scale in seconds, one column per robot ramp (a single colourbar cannot show
    several colour maps)."""
    r = len(cmaps)
    cax = ax.inset_axes([1.015, 0.0, 0.022 * r, 1.0])
    ramp = np.linspace(0.0, 1.0, 128)
    img = np.stack([cm(ramp)[:, :3] for cm in cmaps], axis=1)  # [128, R, 3]
    cax.imshow(img, origin="lower", aspect="auto", extent=(0, r, t0, t1), interpolation="nearest")
    cax.set_xticks(np.arange(r) + 0.5, [f"R{i}" for i in range(r)], fontsize=6)
    cax.yaxis.tick_right()
    cax.yaxis.set_label_position("right")
    cax.tick_params(axis="y", labelsize=7)
    cax.set_ylabel("time [s]", fontsize=8)


# --------------------------------------------------------------------------- the animation


def animate_episode(
    traj: Trajectory,
    scene: Scene,
    path: str | Path,
    fps: int = 10,
    every: int | None = None,
    behaviours: Iterable[Behaviour] = (),
    *,
    goal_radius: float = 0.5,
    width: int = 480,
    margin: float = 1.0,
) -> Path:
    """Animated GIF of one episode: moving footprints (darker front half, red outline while
    touching an obstacle), trails, goals, a time stamp, and each behaviour's label while it
    is active (at least 1 s, so instantaneous ones are seen).

    Drawn with Pillow on a shared background, one fixed palette for all frames: a 200-frame
    episode writes in well under a second and stays small. `fps` is the playback rate;
    `every` keeps every n-th frame (default: 1, or enough to keep about 150 frames of long
    episodes, which then play faster than real time). `width` is in pixels.
    """
    time, pose = _arrays(traj)
    n_t, r = pose.shape[:2]
    goals = _goals(traj, r)
    behaviours = _check_behaviours(behaviours, r)
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    if every is None:
        every = max(1, math.ceil(n_t / 150))
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    x0, x1, y0, y1 = _extent(scene, pose, goals, goal_radius, margin)
    scale = min(width / (x1 - x0), 2.0 * width / (y1 - y0))  # pixels per metre
    w, band = round((x1 - x0) * scale), 20
    h = round((y1 - y0) * scale) + band

    def px(xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64)
        return np.stack([(xy[..., 0] - x0) * scale, band + (y1 - xy[..., 1]) * scale], axis=-1)

    font = _font(12)
    small = _font(10)
    bg = _background(scene, goals, goal_radius, pose, (w, h), px, scale)
    contact = (
        np.asarray(traj["contact"], dtype=bool).reshape(n_t, r)
        if "contact" in traj
        else np.zeros((n_t, r), dtype=bool)
    )
    cols = [tuple(int(c) for c in robot_colour(i)) for i in range(r)]
    dark = [tuple(int(c) for c in _tint(robot_colour(i), 0, 0.45)) for i in range(r)]
    idx = list(range(0, n_t, every))
    if idx[-1] != n_t - 1:
        idx.append(n_t - 1)

    frames = []
    for k in idx:
        im = bg.copy()
        d = ImageDraw.Draw(im)
        for i in range(r):
            trail = px(pose[: k + 1, i, :2])
            if len(trail) > 1:
                d.line([tuple(p) for p in trail], fill=cols[i], width=2)
        for i in range(r):
            corners = px(footprint_corners(pose[k, i]))
            front = np.stack(
                [
                    corners[0],
                    corners[1],
                    (corners[1] + corners[2]) / 2,
                    (corners[0] + corners[3]) / 2,
                ]
            )
            hit = bool(contact[k, i])
            d.polygon(
                [tuple(p) for p in corners],
                fill=cols[i],
                outline=CONTACT if hit else dark[i],
                width=3 if hit else 1,
            )
            d.polygon([tuple(p) for p in front], fill=dark[i])
        t = float(time[k])
        d.text((4, 3), f"t = {t:4.1f} s", fill=(0, 0, 0), font=font)
        active = [
            b
            for b in behaviours
            if float(b.start) <= t + 1e-9 <= max(float(b.end), float(b.start) + 1.0)
        ]
        stacked = [0] * r
        for b in active:  # above the robot, stacked per robot
            i = int(b.robot)
            cx, cy = px(pose[k, i, :2])
            text = _label(b)
            left, top, right, bottom = d.textbbox((0, 0), text, font=small)
            tw, th = right - left, bottom - top
            stacked[i] += 1
            tx = float(np.clip(cx - tw / 2, 3, w - tw - 3))
            ty = float(np.clip(cy - 0.8 * scale - (th + 6) * stacked[i], band + 3, h - th - 3))
            d.rectangle(
                (tx - 2, ty - 2, tx + tw + 2, ty + th + 2), fill=(255, 255, 255), outline=cols[i]
            )
            d.text((tx - left, ty - top), text, fill=(0, 0, 0), font=small)
        if active:
            names = ", ".join(dict.fromkeys(_label(b) for b in active))
            d.text((90, 4), names[:80], fill=(60, 60, 60), font=small)
        frames.append(im)

    palette = _palette(frames, r)
    out = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    ms = max(20, round(1000 / fps / 10) * 10)  # GIF delays are in 10 ms steps
    durations = [ms] * len(out)
    durations[-1] = max(ms, 1500)  # hold the outcome before looping
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=out[1:],
        duration=durations,
        loop=0,
        optimize=False,
        disposal=1,
    )
    return path


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _background(
    scene: Scene,
    goals: list[np.ndarray],
    goal_radius: float,
    pose: np.ndarray,
    size: tuple[int, int],
    px: Any,
    scale: float,
) -> Image.Image:
    """White road/corridor, grey walls and bollards, goal rings, each full path faint (so
    the viewer sees where a robot is heading), and the time-stamp band on top."""
    im = Image.new("RGB", size, (255, 255, 255))
    d = ImageDraw.Draw(im)
    road = scene.layout == "road"
    for k, rc in enumerate(scene.rects(outer=2.0 if road else 0.0)):
        (ax0, ay0), (ax1, ay1) = px(
            np.array([[rc.cx - rc.hx, rc.cy + rc.hy], [rc.cx + rc.hx, rc.cy - rc.hy]])
        )
        d.rectangle((ax0, ay0, ax1, ay1), fill=ROAD_EDGE if road and k < 4 else WALL)
    for c in scene.circles():
        (cx, cy), rr = px(np.array([c.cx, c.cy])), c.r * scale
        d.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), fill=WALL)
    for i, gs in enumerate(goals):
        col = tuple(int(v) for v in robot_colour(i))
        for g in gs:
            (cx, cy), rr = px(g), goal_radius * scale
            d.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), outline=col, width=2)
    for i in range(pose.shape[1]):
        faint = tuple(int(v) for v in _tint(robot_colour(i), 255, 0.7))
        path = px(pose[:, i, :2])
        if len(path) > 1:
            d.line([tuple(p) for p in path], fill=faint, width=1)
    d.rectangle((0, 0, size[0], 19), fill=(255, 255, 255))
    d.line((0, 19, size[0], 19), fill=(200, 200, 200))
    return im


def _palette(frames: list[Image.Image], r: int) -> Image.Image:
    """One adaptive palette for every frame, from the first and last frames plus a swatch of
    every colour a frame may draw (so a colour that appears mid-episode is in it)."""
    swatch = [(255, 255, 255), (0, 0, 0), (60, 60, 60), (120, 120, 120), CONTACT, WALL, ROAD_EDGE]
    for i in range(r):
        c = robot_colour(i)
        swatch += [
            tuple(int(v) for v in c),
            tuple(int(v) for v in _tint(c, 0, 0.45)),
            tuple(int(v) for v in _tint(c, 255, 0.7)),
        ]
    sw = Image.new("RGB", (len(swatch) * 4, frames[0].height))
    for j, c in enumerate(swatch):
        sw.paste(c, (j * 4, 0, j * 4 + 4, sw.height))
    first, last = frames[0], frames[-1]
    src = Image.new("RGB", (first.width * 2 + sw.width, first.height))
    src.paste(first, (0, 0))
    src.paste(last, (first.width, 0))
    src.paste(sw, (first.width * 2, 0))
    return src.quantize(colors=min(256, 48 + 8 * len(ROBOT_COLOURS)), dither=Image.Dither.NONE)


# --------------------------------------------------------------------------- the index


def plot_gallery_index(
    entries: Iterable[tuple[str, str | Path, str | Path | None, str | Sequence[str]]],
    path: str | Path,
    *,
    title: str = "Behaviour gallery",
    intro: str = "",
) -> Path:
    """Markdown page (e.g. `results/behaviours/index.md`) with one section per entry
    `(title, png_relpath, gif_relpath, behaviours_text)`: the still, a link to the
    animation, and the behaviour text (a string, or a list of lines shown as bullets).
    Paths are written relative, as given, so the page renders wherever the folder goes."""
    entries = list(entries)
    lines = [f"# {title}", ""]
    if intro:
        lines += [intro, ""]
    if entries:
        lines += [f"{n + 1}. [{e[0]}](#{_anchor(e[0])})" for n, e in enumerate(entries)] + [""]
    for name, png, gif, text in entries:
        lines += [f"## {name}", "", f"![{name}]({_rel(png)})", ""]
        if gif:
            lines += [f"[animation (GIF)]({_rel(gif)})", ""]
        if isinstance(text, str):
            lines += [text.strip(), ""] if text.strip() else []
        else:
            lines += [f"- {t}" for t in text] + ([""] if text else [])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def _rel(p: str | Path) -> str:
    return quote(Path(p).as_posix(), safe="/._-~")


def _anchor(heading: str) -> str:
    """GitHub's heading anchor: lower case, punctuation dropped, spaces to hyphens."""
    keep = "".join(ch for ch in heading.lower() if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")
