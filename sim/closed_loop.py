"""The paper's dynamic simulations (Section IV-B) on the COMAN-like model: NMPC at 10 Hz + whole-body QP at 1 kHz
in MuJoCo, headless and deterministic; push-recovery verdicts and the per-push verdict used by the max-push search.

Scenarios (the CLI's names): ``step-in-place``, ``push``, ``walk``, ``stairs``, ``passage``, ``point-feet``.
``planner="nmpc"`` drives the controller with :class:`sim.nmpc_reference.NmpcReference`; ``planner="lip"`` with
the controller's built-in DCM/LIP stepping reference, the baseline (flat ground only).

Reproducibility: runs agree to round-off, not bit for bit. numpy's vectorised reductions depend on the alignment of
the arrays (so on the allocation history and address-space layout of the process), and stepping on contacts
amplifies those 1e-15 differences to about 0.1 mm within a second. OpenBLAS is pinned to one thread (``sim`` and
``run_sim.py`` set OPENBLAS_NUM_THREADS=1 before numpy loads), and the max-push search runs every verdict in a fresh
worker process, so a verdict never depends on what ran before it; a force within a few newtons of the threshold can
still flip between machines.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from controller.config import GaitConfig, SolverConfig, TaskWeights, WbcConfig
from planner import WEIGHT_PRESETS, GaitSchedule, NmpcConfig, Strategies
from sim.max_push import MaxPushQuery
from sim.nmpc_reference import NmpcLoopConfig, NmpcReference
from sim.scene import Terrain, TerrainBox, ceiling_terrain, stairs_terrain

STRATEGY_ALIASES = {"step": "stepping"}
"""CLI spellings of the planner's strategy names."""
DEFAULT_WEIGHTS = {"finite": "finite-feet-dynamic", "point": "point-feet-dynamic"}
"""Weights preset of the closed loop by foot type (names of ``planner.WEIGHT_PRESETS``)."""
RECOVERY_TIME_AFTER_PUSH = 4.0
"""A push counts as recovered only if the run continues this long (s) after it without a fall."""
RECOVERY_MAX_COM_SPEED = 0.15
"""... and the horizontal CoM speed averaged over the last step is below this (m/s)."""
DEFAULT_PUSH_TIME = 2.4
"""Push start (s) of the paper's stepping-in-place push tests."""
DEFAULT_PUSH_DURATION = 0.1
"""Push length (s)."""
DEFAULT_PUSH_FORCE = 150.0
"""Push of the ``push`` scenario when no force is given (N): the paper's Fig. 6."""
DOUBLE_SUPPORT_FRACTION = 0.2
"""Share of each step spent in double support (author implementation notes)."""
STEPPING_START_TIME = 0.6
"""Double support before the first step starts (s): the NMPC shifts the CoM over the first stance foot."""
NOMINAL_CROUCH_DEPTH = 0.0
"""The NMPC's nominal height h_c is this much (m) below the 'stand' keyframe's CoM height: the authors squat the
robot before walking, which leaves the knees room for the height strategy and for long recovery steps."""
HIP_STRATEGY_BODY = "torso"
"""The NMPC's body angles (the IPF flywheel) are realised by the torso through the waist joints, the pelvis level:
with pelvis and torso rotated together about the hips, the hip strategy cost 44 N of max forward push (measured with
Table II's finite-feet weights)."""
BODY_ANGLE_FEEDBACK = False
"""The flywheel angle of each NMPC update is the current reference's own, not a measurement. The torso's measured
pitch swings by ~15 deg when the pelvis is pushed (an inertial reaction the IPF model does not have); feeding it back
made the NMPC spend its hip strategy correcting it (max forward push below 165 N). Feeding back the pelvis attitude,
which the controller keeps level, measured 171.9 N but hands the NMPC an angle that is not the flywheel's; the
reference's own angle measured 162.5 N (all with Table II's finite-feet weights, before DYNAMIC_FINITE_FEET)."""
HEIGHT_TRACKING_LEG_POSTURE = 0.005
"""Leg posture weight of the whole-body QP on the stairs. With the default 0.05 the legs are held near the stand
keyframe and the CoM height lags its reference (2.0 cm steady error in a 4 cm crouch, 7.6 cm behind while
stepping up a stair): the stairs fell at 4.0 s. With 0.005 the crouch error is 3 mm and the stairs are climbed;
0.01 and 0.02 fell at 5.7 and 6.0 s. The other scenarios keep 0.05: with 0.005 forward pushes of 190 and 200 N that
0.05 recovers fell (150 and 180 N were recovered with both), and the passage walked 0.2-0.7 m less far with a
lateral drift of 0.1-0.3 m."""
COM_HEIGHT_BAND = 0.05
"""Half width (m) of the CoM height band about h_c: straight legs put the CoM only ~4 cm above the keyframe."""


@dataclass(frozen=True)
class ScenarioSpec:
    """One closed-loop scenario.

    Attributes:
        name: CLI name.
        description: one line for ``--help``.
        feet: ``finite`` or ``point``.
        step_period: step duration T (s).
        step_length: forward step (m).
        duration_s: default simulated time (s).
        terrain: static boxes added to the floor (stairs, ceiling).
        com_height_offsets: (t s, offset m) knots added to the nominal CoM height (low passages).
        push: default push (force N, direction deg, start s, duration s) or None.
        lip_supported: whether the LIP baseline can run it (flat ground).
        step_length_pattern: forward advances (m) repeated over the steps instead of ``step_length``.
        leg_posture_weight: the whole-body QP's leg posture weight (None: the controller default).
        relax_friction: the whole-body QP retries an infeasible tick without its friction rows
            (``SolverConfig.relax_friction_on_infeasibility``).
    """

    name: str
    description: str
    feet: str = "finite"
    step_period: float = 0.8
    step_length: float = 0.0
    duration_s: float = 10.0
    terrain: Terrain | None = None
    com_height_offsets: tuple[tuple[float, float], ...] = ()
    push: tuple[float, float, float, float] | None = None
    lip_supported: bool = True
    step_length_pattern: tuple[float, ...] | None = None
    leg_posture_weight: float | None = None
    relax_friction: bool = False

    def step_advance(self, step_index: int) -> float:
        """Forward advance (m) of step j >= 1 over step j - 1 (the planner's GaitSchedule rule)."""
        pattern = self.step_length_pattern
        return pattern[(step_index - 1) % len(pattern)] if pattern else self.step_length

    def foothold_heights(self, start_x: float, num_steps: int) -> tuple[float, ...]:
        """Ground height (m) under the nominal foothold of steps 0..num_steps, step 0 standing at ``start_x``:
        the terrain heights the planner is given, read off the same terrain MuJoCo simulates."""
        terrain = self.terrain or Terrain()
        x, heights = start_x, [terrain.ground_height(start_x)]
        for index in range(1, num_steps + 1):
            x += self.step_advance(index)
            heights.append(terrain.ground_height(x))
        return tuple(heights)

    @property
    def mean_step_length(self) -> float:
        """Average forward advance per step (m)."""
        pattern = self.step_length_pattern
        return float(np.mean(pattern)) if pattern else self.step_length


STAIRS_FIRST_EDGE = 0.45
"""x (m) of the first riser. With the step-to gait (advances 0.30, 0.0) both feet land side by side at the centre of
each 0.30 m tread (x = 0.6, 0.9, 1.2 m), after two flat steps to x = 0.3 m."""
STAIRS_STEP_PATTERN = (0.30, 0.0)
"""Forward advances (m) of the stairs' step-to gait: the leading foot climbs a tread, the trailing foot joins it."""
PASSAGE = {"ceiling_start": 0.55, "ceiling_end": 1.25, "clearance": 0.91, "step_edge": 1.55, "step_height": 0.02}
"""Passage geometry (m): a ceiling 0.91 m above the floor, then a 2 cm step up (paper IV-B2)."""


def _passage_terrain() -> Terrain:
    ceiling = ceiling_terrain(PASSAGE["ceiling_start"], PASSAGE["ceiling_end"], PASSAGE["clearance"])
    height = PASSAGE["step_height"]
    step = TerrainBox("step_up", (PASSAGE["step_edge"] + 1.0, 0.0, height / 2), (1.0, 0.5, height / 2))
    return Terrain(boxes=ceiling.boxes + (step,))


def _scenarios() -> dict[str, ScenarioSpec]:
    walk_length = 0.15
    passage_length, passage_period = 0.10, 0.3
    return {
        spec.name: spec
        for spec in (
            ScenarioSpec("step-in-place", "stepping in place, 0.8 s steps, finite feet, 10 s"),
            ScenarioSpec(
                "push", "stepping in place with a pelvis push (default 150 N forward at 2.4 s for 0.1 s)",
                push=(DEFAULT_PUSH_FORCE, 0.0, DEFAULT_PUSH_TIME, DEFAULT_PUSH_DURATION),
            ),
            ScenarioSpec("walk", "forward walking, 0.15 m steps, 12 steps", step_length=walk_length, duration_s=10.4),
            ScenarioSpec(
                "stairs", "walking up three 5 cm steps (0.30 m treads, step-to gait) and on",
                step_length_pattern=STAIRS_STEP_PATTERN, duration_s=10.4,
                terrain=stairs_terrain(STAIRS_FIRST_EDGE, 0.30, 0.05, 3), lip_supported=False,
                leg_posture_weight=HEIGHT_TRACKING_LEG_POSTURE, relax_friction=True,
            ),
            ScenarioSpec(
                "passage", "point feet: a 0.91 m ceiling with h_c lowered by 4 cm, then a 2 cm step up",
                feet="point", step_period=passage_period, step_length=passage_length, duration_s=9.0,
                terrain=_passage_terrain(),
                com_height_offsets=((0.0, 0.0), (1.0, 0.0), (1.6, -0.04), (7.0, -0.04), (7.6, 0.0)),
                lip_supported=False,
            ),
            ScenarioSpec("point-feet", "point-foot model stepping in place, 0.3 s steps", feet="point",
                         step_period=0.3, duration_s=10.0),
        )
    }


SCENARIOS: dict[str, ScenarioSpec] = _scenarios()
"""The closed-loop scenarios by CLI name."""


def parse_strategies(names: str) -> Strategies:
    """Strategies from a comma list such as ``ankle,hip,step,height`` (``step`` = the planner's ``stepping``)."""
    items = [STRATEGY_ALIASES.get(item.strip(), item.strip()) for item in names.split(",") if item.strip()]
    return Strategies.from_names(items)


def strategy_label(strategies: Strategies) -> str:
    """The CLI spelling of a strategy set."""
    inverse = {value: key for key, value in STRATEGY_ALIASES.items()}
    return ",".join(inverse.get(name, name) for name in strategies.names())


@dataclass
class _NmpcFactory:
    """Builds the NMPC reference source from the robot's initial CoM and soles (called by the loop)."""

    spec: ScenarioSpec
    strategies: Strategies
    mass: float
    num_steps: int
    weights_preset: str | None = None
    source: NmpcReference | None = field(default=None, init=False)

    def __call__(self, initial_com: np.ndarray, initial_soles: np.ndarray) -> NmpcReference:
        spec = self.spec
        ground = float(np.mean(initial_soles[:, 2]))
        com_height = float(initial_com[2] - ground) - NOMINAL_CROUCH_DEPTH
        knots = tuple((t, com_height + offset) for t, offset in spec.com_height_offsets) or None
        gait = GaitSchedule(
            step_period=spec.step_period,
            double_support_fraction=DOUBLE_SUPPORT_FRACTION,
            step_length=spec.step_length,
            step_length_pattern=spec.step_length_pattern,
            step_width=float(initial_soles[0, 1] - initial_soles[1, 1]),
            first_support_foot="left",
            terrain_heights=tuple(
                ground + height
                for height in spec.foothold_heights(float(np.mean(initial_soles[:, 0])), self.num_steps)
            ),
            com_height_schedule=knots,
            start_time=STEPPING_START_TIME,
        )
        preset = NmpcConfig.point_feet if spec.feet == "point" else NmpcConfig.finite_feet
        base = preset(com_height=com_height, mass=self.mass, strategies=self.strategies)
        weights = WEIGHT_PRESETS[self.weights_preset or DEFAULT_WEIGHTS[spec.feet]]
        base = base.with_(weights=weights, limits=replace(base.limits, com_height_band=COM_HEIGHT_BAND))
        # Every step inside the horizon gets its own footstep (the paper's N_f = 2 covers T = 0.8 s).
        num_future = max(base.num_future_steps, math.ceil(base.horizon_steps * base.dt / spec.step_period - 1e-9))
        config = base.with_(num_future_steps=num_future)
        self.source = NmpcReference(config, gait, initial_soles, self.num_steps,
                                    loop=NmpcLoopConfig(body_angle_feedback=BODY_ANGLE_FEEDBACK))
        return self.source


def run_closed_loop(
    scenario: str,
    *,
    planner: str = "nmpc",
    feet: str | None = None,
    strategies: str = "ankle,hip,step,height",
    duration_s: float | None = None,
    push: dict[str, float] | None = None,
    seed: int = 0,
    record_series: bool = True,
    progress: Callable[[float], None] | None = None,
    step_period: float | None = None,
    step_length: float | None = None,
    weights_preset: str | None = None,
) -> dict:
    """Run a closed-loop scenario and return its JSON-ready figures with the push-recovery verdict.

    Args:
        scenario: one of :data:`SCENARIOS`.
        planner: ``nmpc`` or ``lip`` (baseline).
        feet: override of the scenario's foot type.
        strategies: comma list of the NMPC's balance strategies.
        duration_s: simulated time (s); default: the scenario's, extended to 4 s after a push.
        push: {"force_N", "direction_deg", "time_s", "duration_s"}; default: the scenario's push.
        seed: seed of the small initial perturbation (0 = none); runs are deterministic for a seed.
        record_series: include the time series (off for max-push searches).
        progress: called with the completed fraction.
        step_period: override of the scenario's step period T (s).
        step_length: override of the scenario's forward step length (m).
        weights_preset: a ``planner.WEIGHT_PRESETS`` name; default :data:`DEFAULT_WEIGHTS` of the feet.
    """
    from sim.loop import POINT_FEET_GAIT, run_wbc_scenario

    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {', '.join(SCENARIOS)}")
    if planner not in ("nmpc", "lip"):
        raise ValueError(f"unknown planner {planner!r}; choose nmpc or lip")
    spec = SCENARIOS[scenario]
    feet = feet or spec.feet
    overrides = {"feet": feet, "step_period": step_period, "step_length": step_length}
    overrides = {key: value for key, value in overrides.items() if value is not None}
    if overrides.get("step_period", 1.0) <= 0.0:
        raise ValueError(f"step period must be positive, got {step_period!r} s")
    if weights_preset is not None and weights_preset not in WEIGHT_PRESETS:
        raise ValueError(f"unknown weights preset {weights_preset!r}; choose one of {', '.join(WEIGHT_PRESETS)}")
    spec = replace(spec, **overrides)
    strategy_set = parse_strategies(strategies)
    if push is None and spec.push is not None:
        force, direction, start, length = spec.push
        push = {"force_N": force, "direction_deg": direction, "time_s": start, "duration_s": length}
    if push is not None and push.get("force_N", 0.0) == 0.0:
        push = None
    if duration_s is None:
        duration_s = spec.duration_s
        if push is not None:
            duration_s = max(duration_s, push["time_s"] + push["duration_s"] + RECOVERY_TIME_AFTER_PUSH)
    num_steps = math.ceil((duration_s - STEPPING_START_TIME) / spec.step_period) + 1
    if planner == "lip":
        if not spec.lip_supported:
            raise ValueError(f"the LIP baseline has no terrain model; scenario {scenario!r} needs --planner nmpc")
        lip_scenario = "walk" if spec.step_length > 0.0 else "step-in-place"
        if feet == "finite":
            gait = GaitConfig(step_period=spec.step_period, step_length=spec.step_length, n_steps=num_steps)
        else:  # the LIP baseline's point-foot gait, stepping until the end of the run (point feet cannot stand)
            gait = replace(POINT_FEET_GAIT, step_length=spec.step_length,
                           n_steps=math.ceil(duration_s / POINT_FEET_GAIT.step_period) + 1)
        result = run_wbc_scenario(lip_scenario, planner="lip", feet=feet, duration_s=duration_s, push=push,
                                  seed=seed, gait=gait, record_series=True, terrain=spec.terrain,
                                  progress=progress)
    else:
        from sim.scene import load_model

        mass = float(load_model(feet=feet).body_subtreemass[1])
        factory = _NmpcFactory(spec, strategy_set, mass, num_steps, weights_preset)
        wbc_config = WbcConfig(body_rotation=HIP_STRATEGY_BODY,
                               weights=TaskWeights(leg_posture=spec.leg_posture_weight),
                               solver=SolverConfig(relax_friction_on_infeasibility=spec.relax_friction))
        result = run_wbc_scenario(scenario, planner="nmpc", feet=feet, duration_s=duration_s, push=push, seed=seed,
                                  reference_source=factory, record_series=True, terrain=spec.terrain,
                                  progress=progress, config=wbc_config)
    result["scenario"] = scenario
    result["planner"] = planner
    result["strategies"] = strategy_label(strategy_set) if planner == "nmpc" else None
    result["push"] = push and {"force_N": push["force_N"], "direction_deg": push["direction_deg"],
                               "time_s": push["time_s"], "duration_s": push["duration_s"]}
    result.update(_verdict(result, spec, push))
    if not record_series:
        result.pop("series", None)
        result.pop("nmpc", None)
    return result


def _verdict(result: dict, spec: ScenarioSpec, push: dict[str, float] | None) -> dict:
    """recovered = no fall until the end, the run lasting >= 4 s after the push, CoM speed low over the last step."""
    series = result.get("series") or {}
    times = np.asarray(series.get("t", []), dtype=float)
    com = np.asarray(series.get("com", []), dtype=float)
    speed = None
    if times.size > 2:
        window = times >= times[-1] - spec.step_period
        if np.count_nonzero(window) >= 2:
            travelled = com[window][-1, :2] - com[window][0, :2]
            elapsed = times[window][-1] - times[window][0]
            nominal = spec.mean_step_length / spec.step_period
            # Walking moves on purpose: the speed that counts is the deviation from the nominal walking speed.
            speed = float(np.linalg.norm(travelled / elapsed - np.array([nominal, 0.0])))
    long_enough = push is None or result["sim_time_s"] >= push["time_s"] + push["duration_s"] + RECOVERY_TIME_AFTER_PUSH - 1e-6
    recovered = (not result["fell"]) and long_enough and speed is not None and speed < RECOVERY_MAX_COM_SPEED
    return {"recovered": bool(recovered), "final_com_speed_mps": speed}


def push_verdict(query: MaxPushQuery, force: float) -> bool:
    """Run the query's scenario with a push of ``force`` (N) and return whether it was recovered (for the search)."""
    options = dict(query.options)
    result = run_closed_loop(
        options.get("scenario", "push"),
        planner=query.planner,
        feet=query.feet,
        strategies=query.strategies,
        push={"force_N": force, "direction_deg": query.direction_deg, "time_s": query.push_time_s,
              "duration_s": query.push_duration_s},
        seed=int(options.get("seed", 0)),
        record_series=False,
    )
    return bool(result["recovered"])
