"""Every scenario of the stack, in one registry: the paper's closed-loop and IPF simulations and the whole-body
controller's own tests.

Three kinds:

* :class:`SteppingScenario` - the closed loop of the paper (Section IV-B): NMPC at 10 Hz (or the LIP/DCM baseline)
  and the whole-body QP at 1 kHz in MuJoCo: ``step-in-place``, ``push``, ``walk``, ``stairs``, ``passage``,
  ``point-feet``;
* :class:`StandingScenario` - the whole-body QP alone with a standing reference: ``stand``, ``sway``;
* :class:`IpfScenario` (in :mod:`scenarios.ipf`) - the NMPC on the nonlinear IPF plant (Section IV-A):
  ``ipf-stairs-push``, ``ipf-point-feet``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner import Strategies
from scenarios.errors import ConfigError
from scenarios.scenario import Scenario
from sim.push import Push
from sim.scene import Terrain, TerrainBox, ceiling_terrain, stairs_terrain

DEFAULT_PUSH = Push(force_N=150.0, direction_deg=0.0, time_s=2.4, duration_s=0.1)
"""The ``push`` scenario's push: the paper's Fig. 6, 150 N forward on the pelvis at 2.4 s for 0.1 s."""
PUSH_TEST_TIME_S = DEFAULT_PUSH.time_s
"""Push start of the paper's stepping-in-place push tests [s]."""
PUSH_TEST_DURATION_S = DEFAULT_PUSH.duration_s
"""Push length of the paper's push tests [s]."""
PAPER_STRATEGIES = Strategies()
"""The paper's four strategies with its fixed step timing."""
WITH_TIMING = Strategies(timing=True)
"""The four strategies and step timing: the default of the flat-ground stepping scenarios, where it recovers
larger pushes than fixed timing in every direction measured (README, docs/tuning.md)."""


@dataclass(frozen=True)
class SteppingScenario(Scenario):
    """A closed-loop stepping scenario (NMPC or LIP baseline + whole-body QP in MuJoCo).

    Attributes:
        step_period: step duration T [s].
        step_length: forward step [m].
        terrain: static boxes added to the floor (stairs, ceiling).
        com_height_offsets: (t [s], offset [m]) knots added to the nominal CoM height (low passages).
        lip_supported: whether the LIP baseline can run it (flat ground).
        step_length_pattern: forward advances [m] repeated over the steps instead of ``step_length``.
        preset: name of the closed-loop configuration (``scenarios.config.CLOSED_LOOP_PRESETS``).
        strategies: the NMPC's balance strategies when the run asks for none.
    """

    step_period: float = 0.8
    step_length: float = 0.0
    terrain: Terrain | None = None
    com_height_offsets: tuple[tuple[float, float], ...] = ()
    lip_supported: bool = True
    step_length_pattern: tuple[float, ...] | None = None
    preset: str = "finite-feet"
    strategies: Strategies = PAPER_STRATEGIES

    def step_advance(self, step_index: int) -> float:
        """Forward advance [m] of step j >= 1 over step j - 1 (the planner's GaitSchedule rule)."""
        pattern = self.step_length_pattern
        return pattern[(step_index - 1) % len(pattern)] if pattern else self.step_length

    def foothold_heights(self, start_x: float, num_steps: int) -> tuple[float, ...]:
        """Ground height [m] under the nominal foothold of steps 0..num_steps, step 0 standing at ``start_x``:
        the terrain heights the planner is given, read off the same terrain MuJoCo simulates."""
        terrain = self.terrain or Terrain()
        x, heights = start_x, [terrain.ground_height(start_x)]
        for index in range(1, num_steps + 1):
            x += self.step_advance(index)
            heights.append(terrain.ground_height(x))
        return tuple(heights)

    @property
    def mean_step_length(self) -> float:
        """Average forward advance per step [m]."""
        pattern = self.step_length_pattern
        return float(np.mean(pattern)) if pattern else self.step_length


@dataclass(frozen=True)
class StandingScenario(Scenario):
    """The whole-body QP alone, holding a standing reference.

    Attributes:
        sway: lateral CoM sway of +-3 cm at 0.5 Hz (``controller.SwayConfig``).
    """

    sway: bool = False


STAIRS_FIRST_EDGE = 0.45
"""x of the first riser [m]. With the step-to gait (advances 0.30, 0.0) both feet land side by side at the centre
of each 0.30 m tread (x = 0.6, 0.9, 1.2 m), after two flat steps to x = 0.3 m."""
STAIRS_STEP_PATTERN = (0.30, 0.0)
"""Forward advances [m] of the stairs' step-to gait: the leading foot climbs a tread, the trailing foot joins it."""
STAIRS = {"tread": 0.30, "rise": 0.05, "steps": 3}
"""Stair geometry [m, m, -]."""
PASSAGE = {"ceiling_start": 0.55, "ceiling_end": 1.25, "clearance": 0.91, "step_edge": 1.55, "step_height": 0.02}
"""Passage geometry [m]: a ceiling 0.91 m above the floor, then a 2 cm step up (paper IV-B2)."""
PASSAGE_HEIGHT_OFFSETS = ((0.0, 0.0), (1.0, 0.0), (1.6, -0.04), (7.0, -0.04), (7.6, 0.0))
"""The passage's h_c schedule: lowered 4 cm under the ceiling [(s, m)]."""


def _passage_terrain() -> Terrain:
    ceiling = ceiling_terrain(PASSAGE["ceiling_start"], PASSAGE["ceiling_end"], PASSAGE["clearance"])
    height = PASSAGE["step_height"]
    step = TerrainBox("step_up", (PASSAGE["step_edge"] + 1.0, 0.0, height / 2), (1.0, 0.5, height / 2))
    return Terrain(boxes=ceiling.boxes + (step,))


def _registry() -> dict[str, Scenario]:
    from scenarios.ipf import ipf_scenarios

    stairs = stairs_terrain(STAIRS_FIRST_EDGE, STAIRS["tread"], STAIRS["rise"], STAIRS["steps"])
    scenarios: list[Scenario] = [
        SteppingScenario("push", "stepping in place with a pelvis push (default 150 N forward at 2.4 s for 0.1 s)",
                         push=DEFAULT_PUSH, strategies=WITH_TIMING),
        SteppingScenario("step-in-place", "stepping in place, 0.8 s steps, finite feet, 10 s", strategies=WITH_TIMING),
        SteppingScenario("walk", "forward walking, 0.15 m steps, 12 steps", step_length=0.15, duration_s=10.4,
                         strategies=WITH_TIMING),
        SteppingScenario("stairs", "walking up three 5 cm steps (0.30 m treads, step-to gait) and on",
                         step_length_pattern=STAIRS_STEP_PATTERN, duration_s=10.4, terrain=stairs,
                         lip_supported=False, preset="stairs"),
        SteppingScenario("passage", "point feet: a 0.91 m ceiling with h_c lowered by 4 cm, then a 2 cm step up",
                         feet="point", step_period=0.3, step_length=0.10, duration_s=9.0, terrain=_passage_terrain(),
                         com_height_offsets=PASSAGE_HEIGHT_OFFSETS, lip_supported=False, preset="point-feet"),
        SteppingScenario("point-feet", "point-foot model stepping in place, 0.3 s steps", feet="point",
                         step_period=0.3, preset="point-feet"),
        StandingScenario("stand", "stand on both feet from the 'stand' keyframe (whole-body QP alone)"),
        StandingScenario("sway", "lateral CoM sway +-3 cm at 0.5 Hz in double support (whole-body QP alone)",
                         duration_s=6.0, sway=True),
        *ipf_scenarios(),
    ]
    return {scenario.name: scenario for scenario in scenarios}


SCENARIOS: dict[str, Scenario] = _registry()
"""Every scenario by its command-line name."""
DEFAULT_SCENARIO = "push"
"""What ``python run_sim.py`` runs."""


def scenario(name: str) -> Scenario:
    """The scenario called ``name``."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ConfigError(f"unknown scenario {name!r}; choose one of {', '.join(SCENARIOS)}") from None
