"""The typed result of one closed-loop run, read by the recorder, the plotter, the summary and the tests.

:meth:`RunResult.to_json` writes the JSON of ``run_sim.py --json``: the field names of the untyped dict the
runner used to return are kept where they exist, so saved results and scripts keep working (the README lists what
changed, with ``schema_version``).
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import dataclass, field
from enum import Enum
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.nmpc_report import NmpcReport
from sim.closed_loop import Ending, LoopOutcome
from sim.observers import SlipFigures, SolverFigures, SupportCopFigures, TimingFigures, TorqueFigures
from sim.series import LoopSeries
from sim.push import Push

SCHEMA_VERSION = 2
"""Version of the run JSON: 1 was the untyped dict; 2 adds verdict, provenance and the applied push."""


class Verdict(str, Enum):
    """How a run ended."""

    RECOVERED = "recovered"
    """No fall until the end, long enough after the push, and the CoM came to rest."""
    FELL = "fell"
    """The pelvis dropped, the torso tilted over, or a body other than the soles touched the environment."""
    DIVERGED = "diverged"
    """A numerical blow-up: MuJoCo reset the simulation, or a state or torque became non-finite."""
    NOT_RECOVERED = "not_recovered"
    """No fall, but the robot did not come to rest (or the run was too short after the push, or interrupted)."""


class PushSide(str, Enum):
    """Direction of a push relative to the stance foot at the push (the nearest of four)."""

    FORWARD = "forward"
    BACKWARD = "backward"
    INWARD = "inward"
    """Toward the stance-foot side."""
    OUTWARD = "outward"
    """Away from the stance-foot side (toward the swing foot)."""


@dataclass(frozen=True)
class AppliedPush:
    """A push as it was applied.

    Attributes:
        push: what was applied (force, direction, start, duration, body).
        delta_v_mps: impulse over the model's mass [m/s].
        side: relative to the stance foot at the push.
        stance_side: ``left`` or ``right``, the stance foot at the push.
        applied_ticks: controller ticks during which the force acted.
        phase: the phase of the step in progress at the push start, 0 = the start of its double support
            (:mod:`scenarios.phase`); None without stepping.
    """

    push: Push
    delta_v_mps: float
    side: PushSide
    stance_side: str
    applied_ticks: int
    phase: float | None = None

    def to_json(self) -> dict[str, Any]:
        p = self.push
        return {"force_N": p.force_N, "direction_deg": p.direction_deg, "time_s": p.time_s,
                "duration_s": p.duration_s, "delta_v_mps": self.delta_v_mps, "side": self.side.value,
                "stance_side": self.stance_side, "phase": self.phase, "body": p.body}


def push_side(direction_deg: float, stance_lateral_sign: float) -> PushSide:
    """The nearest of forward, backward, inward and outward for a push toward ``direction_deg``, with the stance
    foot on the side ``stance_lateral_sign`` (+1: left of the robot's midline, -1: right). A push exactly between a
    sagittal and a lateral direction (45 deg) counts as lateral."""
    angle = math.radians(direction_deg)
    forward, lateral = math.cos(angle), math.sin(angle) * stance_lateral_sign
    if abs(forward) > abs(lateral) + 1e-12:
        return PushSide.FORWARD if forward > 0.0 else PushSide.BACKWARD
    return PushSide.INWARD if lateral > 0.0 else PushSide.OUTWARD


@dataclass(frozen=True)
class Provenance:
    """Where a result came from.

    Attributes:
        version: the package version.
        git_commit: the commit of the working tree (``-dirty`` when it has changes), or None outside git.
        command_line: the command that produced the run, or None when run from Python.
    """

    version: str
    git_commit: str | None
    command_line: str | None

    @classmethod
    def here(cls, command_line: str | None = None) -> "Provenance":
        """The provenance of code run from this checkout."""
        return cls(_version(), _git_commit(), command_line)


@lru_cache(maxsize=1)
def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("versatile-locomotion")
    except metadata.PackageNotFoundError:
        return "unknown"


@lru_cache(maxsize=1)
def _git_commit() -> str | None:
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    if commit.returncode != 0:
        return None
    return commit.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def command_line() -> str:
    """This process's command line, as typed."""
    import shlex

    return " ".join(shlex.quote(part) for part in [Path(sys.argv[0]).name, *sys.argv[1:]])


@dataclass
class LoopRun:
    """What the closed loop measured over a run.

    Attributes:
        outcome: simulated and wall time, and why it stopped early (if it did).
        torque, slip, support_cop, solver, timing: the observers' figures.
        series: the 100 Hz time series, or None when not recorded.
        com_initial, com_final: CoM at the start and the end [m].
        controller_rate_hz: controller ticks per simulated second [Hz].
        steps_completed: steps whose scheduled touch-down was reached.
        mass_kg: the simulated robot's mass [kg].
        wbc_qp_backend: the whole-body QP's solver (``SolverConfig.backend``; "" when not known).
    """

    outcome: LoopOutcome
    torque: TorqueFigures
    slip: SlipFigures
    support_cop: SupportCopFigures
    solver: SolverFigures
    timing: TimingFigures
    series: LoopSeries | None
    com_initial: np.ndarray
    com_final: np.ndarray
    controller_rate_hz: float
    steps_completed: int
    mass_kg: float
    wbc_qp_backend: str = ""

    @property
    def fell(self) -> bool:
        termination = self.outcome.termination
        return termination is not None and termination.ending is Ending.FELL

    @property
    def diverged(self) -> bool:
        termination = self.outcome.termination
        return termination is not None and termination.ending is Ending.DIVERGED

    @property
    def interrupted(self) -> bool:
        termination = self.outcome.termination
        return termination is not None and termination.ending is Ending.INTERRUPTED


@dataclass
class RunResult:
    """One closed-loop run: what was asked, what happened, and the verdict.

    Attributes:
        scenario: scenario name.
        planner: ``nmpc``, ``lip`` or ``standing`` (the reference source).
        feet: ``finite`` or ``point``.
        seed: seed of the initial perturbation.
        strategies: the NMPC's strategies as a comma list, None without NMPC.
        duration_requested_s: simulated time asked for [s].
        step_period_s: step duration [s], None without stepping.
        push: the push as applied, None when none was.
        verdict: recovered, fell, diverged or not_recovered.
        verdict_reason: the verdict in words.
        final_com_speed_mps: CoM speed over the last step period minus the nominal walking speed [m/s].
        loop: the loop's figures and series.
        nmpc: the NMPC's figures and update series, None without NMPC.
        provenance: version, commit and command line.
    """

    scenario: str
    planner: str
    feet: str
    seed: int
    strategies: str | None
    duration_requested_s: float
    step_period_s: float | None
    push: AppliedPush | None
    verdict: Verdict
    verdict_reason: str
    final_com_speed_mps: float | None
    loop: LoopRun
    nmpc: NmpcReport | None
    provenance: Provenance = field(default_factory=Provenance.here)

    @property
    def recovered(self) -> bool:
        return self.verdict is Verdict.RECOVERED

    @property
    def fell(self) -> bool:
        return self.loop.fell

    @property
    def interrupted(self) -> bool:
        return self.loop.interrupted

    @property
    def sim_time_s(self) -> float:
        return self.loop.outcome.sim_time_s

    def to_json(self, include_series: bool = True) -> dict[str, Any]:
        """The JSON of ``--json`` (today's field names; see the module docstring)."""
        from scenarios.result_json import run_result_json

        return run_result_json(self, include_series)
