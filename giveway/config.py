"""Typed configuration schemas, shared by Python construction and Hydra composition.

Field names are the ones of `../shared/SPEC.md` (`env.gap_width`, `env.noise.dropout`,
`reward.delay`, ...). `structured()` checks a Hydra/OmegaConf node against a schema, so a
misspelt or ill-typed field fails at start-up with the field's name.

The dataclass defaults are the SPEC's values (what `GiveWayEnv()` or `TrainConfig()` get in
Python); the tuned training defaults live in `conf/` (README, "Choices").
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

T = TypeVar("T")

# The SPEC's "reached the target": a periodic evaluation at the target gap with at least this
# success %. The training loop records when it first happens; the ablation summary reads it
# back from the logs.
TARGET_SUCCESS = 95.0


@dataclass
class NoiseConfig:
    """Sensor and actuation noise (SPEC section 3). `train`, `none` and `noisy` presets."""

    name: str = "train"
    dropout: float = 0.05  # each occupied cell drops out with this probability each step
    false_positive: float = 0.0  # each free cell turns occupied with this probability
    pose_std: list[float] = field(default_factory=lambda: [0.0, 0.0])  # map jitter [m, rad]
    action_scale: list[float] = field(default_factory=lambda: [1.0, 1.0])  # per episode, uniform
    latency_steps: int = 0  # the map the robot sees is this many control steps old
    # training robustness: each episode has this profile's noise with this probability, else
    # none at all (1.0: every episode); lets one run see clean and noisy episodes
    episode_fraction: float = 1.0
    # false: the episodes drawn with the env's randomisation (spreads, layout mix, heading
    # noise; see env.randomised_fraction) are noise-free, the nominal ones noisy as above (ours)
    on_randomised: bool = True


# EnvConfig's per-episode spreads (training robustness): each checked >= 0 by the env and
# zeroed by the periodic evaluation, which is the nominal task
SPREAD_FIELDS = (
    "gap_offset_spread",
    "start_distance_spread",
    "goal_distance_spread",
    "corridor_width_spread",
    "wall_thickness_spread",
)
# every EnvConfig field that draws training randomisation per episode: the periodic evaluation
# puts each back to its default (off), so a new field listed here cannot leak into it
RANDOMISATION_FIELDS = (
    *SPREAD_FIELDS,
    "heading_noise",
    "start_wall_fraction",
    "layout_mix",
    "randomised_gap_width",
)


@dataclass
class EnvConfig:
    """The give-way world (SPEC sections 1-3). Lengths in metres, angles in radians."""

    layout: str = "tunnel"
    num_envs: int = 16
    num_robots: int = 2
    tunnel_width: float = 4.5
    road_width: float = 3.0
    wall_thickness: float = 0.3
    gap_width: float = 0.85
    gap_offset: float = 0.0
    # training robustness: each episode moves the gap centre by uniform +-spread around
    # gap_offset (clamped so the opening stays inside the corridor); 0 keeps it fixed
    gap_offset_spread: float = 0.0
    # training robustness: each episode draws its layout from this list (empty: `layout`) and
    # moves the corridor's width (tunnel_width or road_width) by uniform +-corridor_width_spread
    layout_mix: list[str] = field(default_factory=list)
    corridor_width_spread: float = 0.0
    # training robustness: each episode draws the gap wall's thickness uniform in
    # +-wall_thickness_spread around wall_thickness, cut at 0.05 m (ours; 0 keeps it fixed)
    wall_thickness_spread: float = 0.0
    # both: the draw above; thicker: uniform in [wall_thickness, wall_thickness + spread], never
    # thinner than the nominal wall (ours)
    wall_thickness_draw: str = "both"
    start_distance: float = 4.0
    # training robustness: each episode draws the start and goal distances uniform in
    # +-spread around start_distance / goal_distance (0 keeps them fixed)
    start_distance_spread: float = 0.0
    start_separation: list[float] = field(default_factory=lambda: [1.0, 3.0])
    heading_noise: float = 0.0
    # training robustness: this share of episodes (nominal or randomised) pushes the row of
    # starts against one side wall, drawn at random, with the 0.1 m spare (ours; the uniform
    # draw puts ~5 % of starts within 2 cm of that; 0 keeps the SPEC's draw alone)
    start_wall_fraction: float = 0.0
    goal_distance: float = 4.0
    goal_distance_spread: float = 0.0
    # training robustness: each episode draws the randomisation above (layout mix, spreads,
    # heading noise) with this probability, else it is the nominal layout and starts
    randomised_fraction: float = 1.0
    # [low, high]: a randomised episode draws its gap width uniform in [max(low, the slot's
    # gap), high], so new geometry is met where the opening leaves room to learn it while the
    # nominal episodes keep the narrow gap (ours; empty: the slot's gap, e.g. the curriculum's)
    randomised_gap_width: list[float] = field(default_factory=list)
    goal_radius: float = 0.5
    goal_min_separation: float = 1.5  # our choice: goals this far apart laterally (clamped)
    corridor_margin: float = 3.0  # end walls this far behind the starts and past the goals
    # fixed: the end walls behind the farthest start and past the farthest goal the spreads
    # allow, in every episode; follow: corridor_margin behind this episode's starts and past its
    # goals, as in the nominal world (ours; only differs with start/goal distance spreads)
    end_walls: str = "fixed"
    episode_seconds: float = 40.0
    control_hz: float = 10.0
    physics_substeps: int = 2
    friction: float = 0.1
    privileged_info: bool = True  # per-robot ground truth under ("agents", "info")
    # the world bitmap the 0.1 m maps are read from: obstacle edges snap to it, so a moved gap
    # is mapped up to half of this off-centre (0.0125 m at 0.025, of the 0.035 m a side at
    # 0.85 m); policy files from before session 19 were trained at 0.05
    raster_resolution: float = 0.025
    prior_priority: str = "random"  # the bootstrap prior's give-way rule: random | right_first
    prior_weight_obs: bool = False  # also output ("agents", "prior_weight"): k/k0 per robot
    noise: NoiseConfig = field(default_factory=NoiseConfig)

    @property
    def corridor_width(self) -> float:
        return self.width_of(self.layout)

    def width_of(self, layout: str) -> float:
        """The corridor width of `layout` (before any training spread)."""
        return self.tunnel_width if layout == "tunnel" else self.road_width


@dataclass
class RewardConfig:
    """Per-robot reward (SPEC section 4), in the SPEC's units."""

    delay: float = 1.0  # per second while driving
    collision_scale: float = 0.3  # extra delay fraction per step touching an obstacle
    goal: float = 1000.0  # once, on arrival
    # optional shaping, off in the main result (SPEC section 4): this much per metre of
    # progress along the path to the goal via the gap's centre
    progress: float = 0.0
    # optional, off in the main result (SPEC section 4): this much once, to each robot still
    # driving, on the step of a robot-robot collision. The SPEC's collision ends the episode
    # unpenalised, so where obstacle contact costs more than the goal is worth (collision_scale
    # 300 on a hard layout) ending it early by a collision pays (results/probes, session 34)
    robot_collision: float = 0.0


def structured(schema: type[T], node: Any, where: str) -> T:
    """Validate `node` (dict / DictConfig / dataclass / None) against `schema` and build it.

    Errors name the offending field as `where.field`, e.g. `env.gap_widht`.
    """
    if node is None:
        return schema()
    if isinstance(node, schema):
        return node
    base = OmegaConf.structured(schema)
    try:
        merged = OmegaConf.merge(base, node if isinstance(node, DictConfig) else dict(node))
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or getattr(err, "key", "")
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ValueError(f"{where}.{key}: {first}") from None
    return OmegaConf.to_object(merged)  # type: ignore[return-value]


def replace(cfg: T, **changes: Any) -> T:
    """A copy of a dataclass config with some fields changed; unknown names are refused."""
    names = {f.name for f in fields(cfg)}  # type: ignore[arg-type]
    unknown = set(changes) - names
    if unknown:
        raise ValueError(f"unknown config field(s) {sorted(unknown)}; known: {sorted(names)}")
    from dataclasses import replace as _replace

    return _replace(cfg, **changes)  # type: ignore[type-var]


@dataclass
class MapFusionConfig:
    """The robot's own map filter (`giveway.policies.map_fusion`): successive maps aligned by
    odometry and averaged before the networks see them; off by default."""

    enabled: bool = False
    alpha: float = 0.2  # weight of the newest map in the running average
    threshold: float = 0.5  # the averaged cell is occupied from here on
    # hand the networks the average itself (float in [0, 1]), not it thresholded: a wall's
    # edge between cell centres then reads as a fraction (sub-cell position); `threshold` unused
    soft: bool = False
    # sensor latency compensated by odometry, in control steps; null: the env's
    # env.noise.latency_steps (a robot knows its sensor's delay)
    latency_steps: int | None = None


@dataclass
class ModelConfig:
    """Actor and critic networks (`conf/model/`)."""

    encoder: str = "patch"  # patch (8x8 patch embedding) | conv (3 x 5x5 stride-2)
    map_features: int = 64
    # features per 8 x 8 patch of the `patch` encoder: the encoder is most of an update's
    # arithmetic (README, "Performance"), and it scales with this; null: PatchEmbedding's
    # own (32) under `patch`, and the only value `conv` takes
    patch_channels: int | None = None
    # the encoder's arithmetic: float32 | bfloat16 (torch.autocast; ~2x on CPUs with native
    # bf16 such as AVX512-BF16, slower where it is emulated). Heads, log-probs and the loss
    # stay float32
    encoder_dtype: str = "float32"
    hidden: list[int] = field(default_factory=lambda: [256, 256])
    init_scale: float = 0.3  # initial policy scale (pre-tanh, biased softplus)
    tanh_loc: bool = True  # bound the TanhNormal's pre-squash mean (TorchRL's tanh_loc)
    distribution: str = "tanh_normal"  # tanh_normal | normal (Gaussian, clipped by the env)
    critic_prior_weight: bool = False  # the critic also reads the slot's bootstrap weight
    # also feed the goal as distance and bearing (computed from the state's goal x, y):
    # steering towards it is then linear in the inputs
    goal_polar: bool = False
    # the last N maps, oldest first (TorchRL `CatFrames` in training; the policy keeps its own
    # window in evaluation): cells that drop out of one map are still in the one before
    map_history: int = 1
    map_fusion: MapFusionConfig = field(default_factory=MapFusionConfig)


@dataclass
class AlgoConfig:
    """MAPPO from TorchRL parts (`conf/algo/`)."""

    frames_per_batch: int = 4096  # env-steps x robots are `frames_per_batch * num_robots`
    total_frames: int = 3_000_000  # env-steps
    epochs: int = 2
    minibatch_size: int = 2048  # samples (robot-steps) per gradient step
    lr: float = 3e-4
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.001
    # the entropy weight once every slot's curricula are done (all at the target gap; from
    # the start for `end_to_end`): passing 0.85 m untouched needs a narrower policy than
    # learning to drive does. None keeps `entropy_coeff` throughout
    entropy_coeff_at_target: float | None = None
    # ours: the entropy weight while the mean time-out share of the training episodes over the
    # last `stall_batches` batches is at least `stall_timeout` % (the robots stopped before
    # the wall; `giveway/training/schedule.py`). None: off
    entropy_coeff_stalled: float | None = None
    stall_timeout: float = 50.0
    stall_batches: int = 5
    # the learning rate once every slot's curricula are done (constant schedule only; None:
    # `lr` throughout; `giveway/training/schedule.py`)
    lr_at_target: float | None = None
    # env-steps after the curricula were first done before `lr_at_target` applies (0: at
    # once): the rise at the target gap at `lr`, then the finer rate on its plateau
    lr_at_target_after: int = 0
    critic_coeff: float = 1.0
    max_grad_norm: float = 1.0
    target_kl: float | None = 0.05  # stop a batch's update once a minibatch's KL exceeds it
    # constant | kl_adaptive: after each minibatch, lr / 1.5 when its KL > 2 x desired_kl,
    # x 1.5 when < desired_kl / 2, within [lr_min, lr_max] (the rsl_rl / legged_gym schedule)
    lr_schedule: str = "constant"
    desired_kl: float = 0.01
    lr_min: float = 1e-5
    lr_max: float = 1e-3
    reward_scale: float = 0.001  # rewards x this for the optimiser (logs stay in SPEC units)
    value_norm: bool = False  # RunningValueNorm inside MAPPOLoss
    # standardise the advantages per robot over each minibatch (MAPPOLoss's default)
    normalize_advantage: bool = True
    # decay a batch of an exponential moving average of the actor's weights, the policy the
    # periodic evaluation, best.pt and the shipped file hold (`giveway/training/averaging.py`;
    # None: off, the live actor)
    actor_ema: float | None = None
    # each robot's optimiser reward is the robots' mean (a cooperative objective; the SPEC's
    # rewards are per robot, so this is a reported deviation, off by default)
    team_reward: bool = False
    # ours, off (0): the weight of an auxiliary loss teaching the actor's map encoder where the
    # gap is, from the training env's ground truth (`giveway/training/aux_gap.py`; training
    # only: the shipped actor reads its own map as before)
    aux_gap_coeff: float = 0.0
    collector: str = "single"  # single | multi_sync (worker processes)
    workers: int = 2  # for multi_sync
    torch_threads: int = 2
    # glibc: large tensors from the heap, freed memory kept for reuse rather than unmapped and
    # faulted in afresh each minibatch (`giveway/training/malloc.py`; the same arithmetic)
    reuse_freed_memory: bool = True


@dataclass
class BootstrapConfig:
    enabled: bool = True
    k0: float = 400.0
    k_min: float = 1.0
    decay: float = 0.75


@dataclass
class GapScheduleConfig:
    enabled: bool = True
    start: float = 2.0
    target: float = 0.85
    coarse_step: float = 0.1  # while gap > coarse_until
    coarse_until: float = 1.0
    fine_step: float = 0.05
    # ours, off: after a step, the episodes still finishing at the width the unit has left
    # (drawn before the step) are not counted. Off, every finished episode counts (the SPEC's
    # counter, and every measured run's)
    skip_stale: bool = False


@dataclass
class RandomisationScheduleConfig:
    """Our addition, off by default: once the gap is at its target, the share of the
    training randomisation (`env.*_spread`, `env.heading_noise`, `env.layout_mix`) rises from
    `start` by `step` each time the curriculum's rule fires on clean successes (goal, no
    contact of any kind), so a policy widens its geometry without losing the narrow gap."""

    enabled: bool = False
    start: float = 0.0
    step: float = 0.1
    # the rate the window rule needs here (None: curriculum.window_rate); clean successes
    # are rarer than the gap rule's, which counts scraping through (the stochastic policy
    # scrapes in ~25 % of its episodes at 0.85 m)
    window_rate: float | None = None
    # with the window rule: a full window at or below this clean rate steps the share back
    # down (not below `start`), as automatic domain randomisation does; None: never down
    window_rate_down: float | None = None


@dataclass
class RandomisedBootstrapConfig:
    """Our addition, off by default: MA_bootstrap again, for the randomised episodes alone.

    A randomised episode of one of `layouts` executes clip(a_policy + w · a_prior) with
    w = max(the SPEC's k, this k) / bootstrap.k0; this k starts at `k` and decays by
    bootstrap.decay each time the curriculum's rule fires on those episodes (the SPEC's
    curriculum success), to 0 below bootstrap.k_min. A run that has learned the nominal task
    can so be shown a layout it fails (the road: the scripted prior passes it) without
    touching the SPEC's curricula on the nominal episodes."""

    enabled: bool = False
    k: float = 400.0  # the start, in bootstrap.k0's units (400: the prior's full action)
    layouts: list[str] = field(default_factory=list)  # empty: every layout
    window_rate: float | None = None  # the window rule's rate here (None: window_rate)


@dataclass
class CurriculumConfig:
    """The MA_bootstrap and gap curricula (SPEC section 5, `conf/curriculum/`)."""

    name: str = "bootstrap_gap"
    scope: str = "per_env"  # per_env | global
    advance: str = "consecutive"  # consecutive | window
    streak: int = 5
    window: int = 100
    window_rate: float = 0.8
    # ours: which finished episodes the bootstrap and gap rules count. all (the SPEC's);
    # nominal: only those `env.randomised_fraction` kept nominal, so extra randomised
    # episodes, which the SPEC's task does not hold, do not stall the SPEC's rules on its own
    count_episodes: str = "all"
    bootstrap: BootstrapConfig = field(default_factory=BootstrapConfig)
    gap: GapScheduleConfig = field(default_factory=GapScheduleConfig)
    randomisation: RandomisationScheduleConfig = field(default_factory=RandomisationScheduleConfig)
    randomised_bootstrap: RandomisedBootstrapConfig = field(
        default_factory=RandomisedBootstrapConfig
    )


@dataclass
class LoggerConfig:
    backend: str = "csv"  # csv | wandb
    project: str = "giveway"
    mode: str = "offline"  # wandb mode unless the user says otherwise


@dataclass
class EvalConfig:
    """The periodic deterministic evaluation at the target gap during training."""

    every_batches: int = 10
    episodes: int = 32
    gap_width: float = 0.85
    num_envs: int = 16
    # also evaluate with the training's sensor-noise profile in every episode
    # (`eval_noisy/*`); the nominal evaluation stays what curves and best.pt use
    noisy: bool = False
    # with algo.actor_ema: also evaluate the live actor (`eval_live/*`), to compare the two
    live: bool = False


@dataclass
class TrainConfig:
    """Everything `experiments/train.py` composes (`conf/config.yaml`)."""

    seed: int = 0
    run_dir: str = "runs/${curriculum.name}/seed${seed}"
    resume: str | None = None  # a checkpoint.pt, or auto: run_dir's own checkpoint if any
    # false: resume the weights, optimiser and counters but start the curriculum as configured
    # (e.g. `curriculum=gap_only` re-runs the gap curriculum under new randomisation)
    resume_curriculum: bool = True
    checkpoint_every: int = 10  # batches
    # also keep a copy each time the slowest slot's k or gap steps (run_dir/milestones/)
    keep_milestones: bool = True
    # a resumable copy as best.pt whenever the periodic evaluation matches or beats its best
    keep_best: bool = True
    progress: bool = True
    max_minutes: float | None = None  # stop (and checkpoint) after this wall-clock time
    env: EnvConfig = field(default_factory=EnvConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)


@dataclass
class PolicyConfig:
    """The evaluated method (`conf/policy/`): a controller name, or `mappo` + a checkpoint."""

    name: str = "mappo"
    checkpoint: str | None = "checkpoints/giveway_mappo.pt"  # for `mappo`
    params: dict[str, Any] = field(default_factory=dict)  # a controller's keyword arguments
    # the method's own default evaluation, used unless eval.trials / eval.gaps are given
    # (SPEC 7: Hybrid A* is slow, the paper ran it 30 times at 1.5 m)
    eval_trials: int | None = None
    eval_gaps: list[float] | None = None


@dataclass
class EvaluationConfig:
    """`experiments/evaluate.py`'s trials (SPEC section 8)."""

    gaps: list[float] = field(default_factory=lambda: [1.5, 1.0, 0.85])
    trials: int = 100  # per gap
    seed: int = 0  # the env's draws: every method meets the same starts and goals
    num_envs: int = 20  # trials run this many at a time (slots of batched envs)
    workers: int = 1  # processes the slots are spread over (TorchRL ParallelEnv); 1: in-process
    out: str | None = None  # JSON results file
    progress: bool = True
    torch_threads: int = 1  # the env bounds evaluation; a second thread fights it for a core


@dataclass
class EvaluateConfig:
    """Everything `experiments/evaluate.py` composes (`conf/evaluate.yaml`)."""

    env: EnvConfig = field(default_factory=lambda: EnvConfig(noise=NoiseConfig("none", 0.0)))
    reward: RewardConfig = field(default_factory=RewardConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    eval: EvaluationConfig = field(default_factory=EvaluationConfig)


@dataclass
class ScriptConfig:
    """One scripted window of a scenario: `robot` (an index, or `leader` / `follower`: the
    robot nearer / farther from the gap when the window opens) does `action` (reverse, stop,
    straight) at `speed` from `start` to `end` seconds; the policy drives it otherwise."""

    robot: str = "leader"
    start: float = 0.0
    end: float = 0.0
    action: str = "stop"
    speed: float = 0.5


@dataclass
class ScenarioConfig:
    """A behaviour scenario of SPEC section 9 (`conf/scenario/`)."""

    name: str = "A"
    description: str = ""
    separation: float | None = None  # fixed start: side by side, this far apart (centres)
    poses: list[list[float]] | None = None  # or explicit starts [[x, y, yaw], ...]
    goals: list[list[float]] | None = None  # default with a fixed start: crossing, +-1.2 m
    script: list[ScriptConfig] = field(default_factory=list)
    expect: list[str] = field(default_factory=list)  # what the paper saw here


@dataclass
class StatsConfig:
    """Behaviour frequencies over evaluation trials and the scenarios."""

    enabled: bool = False
    policies: list[str] = field(default_factory=lambda: ["mappo", "brw", "rr"])
    trials: int = 100
    gap: float = 0.85


@dataclass
class BehavioursConfig:
    """Everything `experiments/behaviours.py` composes (`conf/behaviours.yaml`)."""

    env: EnvConfig = field(default_factory=lambda: EnvConfig(noise=NoiseConfig("none", 0.0)))
    reward: RewardConfig = field(default_factory=RewardConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    seed: int = 0
    out_dir: str = "results/behaviours"
    gif: bool = True
    stats: StatsConfig = field(default_factory=StatsConfig)
