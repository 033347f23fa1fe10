"""The push gate's checks: the schema refuses what it does not know by name, each kind of check passes just below
a measured value and fails just above it, a search shared by checks runs once, a stop request leaves the
unfinished checks not run. The closed loop is replaced by a synthetic robot (``gate_testing``)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from gate_testing import THRESHOLDS_N, fake_scenario, fake_trial
from scenarios.errors import ConfigError
from scenarios.gate import CheckStatus
from scenarios.gate_config import (
    DEFAULT_GATE_CONFIG,
    LadderCheck,
    MaxPushCheck,
    load_gate_config,
    parse_gate_config,
)
from scenarios.gate_run import GateOutcome, run_gate
from scenarios.max_push import _InlineExecutor, find_max_push
from scenarios.registry import SCENARIOS

ROOT = Path(__file__).resolve().parents[2]
MASS_KG = 30.85388
SEARCH = 'direction_deg = 0.0\npush_time_s = 2.4\npush_duration_s = 0.1\nresolution_N = 5.0\n'
ALL = "ankle,hip,step,height"


def gate(text: str):
    return parse_gate_config(tomllib.loads(text))


def run(text: str, **options) -> GateOutcome:
    return run_gate(gate(text), trial=fake_trial, scenario=fake_scenario, mass_kg=MASS_KG,
                    executor=_InlineExecutor(), **options)


def max_push(threshold: str, name: str = "forward", extra: str = "") -> str:
    return f'[[check]]\nname = "{name}"\nkind = "max_push"\n{SEARCH}strategies = "{ALL}"\n{extra}{threshold}\n'


def ladder(margin_N: float, min_gain_N: float | None = None) -> str:
    gain = "" if min_gain_N is None else f"min_gain_N = {min_gain_N!r}\n"
    return (f'[[check]]\nname = "ladder"\nkind = "ladder"\n{SEARCH}rungs = ["ankle", "ankle,hip", "{ALL}"]\n'
            f'margin_N = {margin_N!r}\n{gain}')


def ratio(min_ratio: float) -> str:
    return (f'[[check]]\nname = "nmpc-over-lip"\nkind = "ratio"\n{SEARCH}min_ratio = {min_ratio!r}\n'
            f'numerator = {{ strategies = "{ALL}" }}\ndenominator = {{ planner = "lip" }}\n')


def recovered(scenario: str) -> str:
    return f'[[check]]\nname = "{scenario}"\nkind = "recovered"\nscenario = "{scenario}"\n'


def test_the_default_gate_file_checks_the_default_strategies_and_the_papers_ladder():
    config = load_gate_config(DEFAULT_GATE_CONFIG)
    assert [check.name for check in config.checks] == ["forward", "left", "ladder", "stairs", "passage",
                                                       "point-feet"]
    forward, left, ladder_check = config.checks[:3]
    assert isinstance(forward, MaxPushCheck) and isinstance(left, MaxPushCheck)
    assert isinstance(ladder_check, LadderCheck)
    assert forward.search.strategies == left.search.strategies == SCENARIOS["push"].strategies  # with timing
    assert not ladder_check.rungs[-1].strategies.timing  # the paper's mode
    assert len(config.searches()) == 5 and len(config.experiments()) == 3
    assert len(load_gate_config(ROOT / "gates" / "full.toml").checks) >= 10


def test_a_search_maps_onto_the_max_push_query():
    text = max_push("min_force_N = 1.0", extra='feet = "point"\nseed = 3\n').replace(
        SEARCH, 'direction_deg = 45.0\npush_time_s = 1.6\npush_duration_s = 0.2\nresolution_N = 5.0\n')
    query = gate(text).checks[0].search.query()
    assert (query.direction_deg, query.push_time_s, query.push_duration_s) == (45.0, 1.6, 0.2)
    assert (query.feet, query.scenario, query.seed, query.planner) == ("point", "point-feet", 3, "nmpc")
    assert query.strategies_label == ALL


def test_a_search_at_a_phase_of_the_walk_with_the_scenarios_strategies():
    text = max_push("min_force_N = 1.0", extra='scenario = "walk"\npush_phase = 0.75\n').replace(
        "push_time_s = 2.4\n", "").replace(f'strategies = "{ALL}"\n', "")
    query = gate(text).checks[0].search.query()
    assert (query.scenario, query.push_phase) == ("walk", 0.75)
    assert query.strategies == SCENARIOS["walk"].strategies and query.strategies_label == query.strategies.label
    assert query.experiment(50.0).push_phase == 0.75


@pytest.mark.parametrize(
    "text, message",
    [
        ('title = "x"\n' + max_push("min_force_N = 1.0"), "unknown key 'title'"),
        ("", "no checks"),
        (max_push("min_force_N = 1.0").replace('kind = "max_push"', 'kind = "max_pull"'),
         "key 'kind' must be one of"),
        (max_push("min_force_N = 1.0", extra="colour = 1\n"), "check 'forward': unknown key 'colour'"),
        (max_push("min_force_N = 1.0").replace("resolution_N = 5.0\n", ""), "missing key 'resolution_N'"),
        (max_push("min_force_N = 1.0").replace("push_duration_s = 0.1", 'push_duration_s = "0.1"'),
         "key 'push_duration_s' must be a number [s], got str"),
        (max_push("min_force_N = 1.0").replace("push_duration_s = 0.1", "push_duration_s = 0.0"),
         "key 'push_duration_s' must be > 0 [s]"),
        (max_push("min_force_N = 1.0\nmin_delta_v_mps = 0.5"), "exactly one of 'min_force_N' and 'min_delta_v_mps'"),
        (max_push(""), "exactly one of"),
        (max_push("min_force_N = 1.0", extra='planner = "lip"\n'), "'strategies' applies to the NMPC only"),
        (max_push("min_force_N = 1.0", extra="max_force_N = 5.0\n"), "must be below max_force_N"),
        (max_push("min_force_N = 1.0").replace(ALL, "ankle,teleport"), "teleport"),
        (max_push("min_force_N = 1.0") * 2, "check name 'forward' is used twice"),
        (ladder(5.0).replace('["ankle", "ankle,hip", "ankle,hip,step,height"]', '["ankle"]'), "at least two"),
        (ladder(5.0) + 'planner = "lip"\n', "check 'ladder': unknown key 'planner'"),
        (ratio(1.0).replace('{ planner = "lip" }', f'{{ strategies = "{ALL}" }}'), "the same search"),
        (ratio(1.0).replace('{ planner = "lip" }', '{ planer = "lip" }'), "denominator: unknown key 'planer'"),
        (recovered("moon"), "key 'scenario' must be one of"),
        (recovered("stairs") + "push_time_s = 1.0\n", "has no push to change: give push_force_N"),
        (recovered("push") + "push_force_N = 0.0\npush_time_s = 1.0\n", "push_force_N = 0 means no push"),
        ('[[check]]\nkind = "recovered"\nscenario = "walk"\n', "check 1: missing key 'name'"),
        (max_push("min_force_N = 1.0", extra="push_phase = 0.5\n"),
         "exactly one of 'push_time_s' and 'push_phase' (both given)"),
        (max_push("min_force_N = 1.0").replace("push_time_s = 2.4\n", ""), "exactly one of 'push_time_s'"),
        (max_push("min_force_N = 1.0", extra="push_phase = 1.0\n"), "key 'push_phase' must be in [0, 1)"),
        (max_push("min_force_N = 1.0", extra='scenario = "stairs"\n'), "key 'scenario' must be one of"),
        (max_push("min_force_N = 1.0", extra='nmpc_solver = "osqp"\n'), "key 'nmpc_solver' must be one of"),
        (max_push("min_force_N = 1.0", extra='wbc_solver = "quadprog"\n'), "key 'wbc_solver' must be one of"),
        (ratio(1.0).replace('{ planner = "lip" }', '{ planner = "lip", nmpc_solver = "proxqp" }'),
         "denominator: key 'nmpc_solver' applies to the NMPC only"),
        (recovered("push") + 'planner = "lip"\nnmpc_solver = "daqp"\n', "key 'nmpc_solver' applies to the NMPC only"),
    ],
)
def test_a_bad_gate_file_is_refused_naming_the_key(text, message):
    with pytest.raises(ConfigError, match=None) as raised:
        gate(text)
    assert message in str(raised.value)
    assert "\n" not in str(raised.value)


def test_the_solver_keys_reach_the_searches_and_the_runs():
    """A check's nmpc_solver and wbc_solver set its searches' queries (a ratio can compare two back-ends) and a
    recovered check's run; without them the closed loop's."""
    text = ratio(1.0).replace(f'{{ strategies = "{ALL}" }}', '{ nmpc_solver = "proxqp" }').replace(
        '{ planner = "lip" }', '{ nmpc_solver = "quadprog" }') + 'wbc_solver = "proxqp"\n'
    check = gate(text).checks[0]
    numerator, denominator = check.numerator.query(), check.denominator.query()
    assert (numerator.nmpc_solver, numerator.wbc_solver) == ("proxqp", "proxqp")
    assert (denominator.nmpc_solver, denominator.wbc_solver) == ("quadprog", "proxqp")
    assert check.numerator.label.endswith(", QP proxqp (NMPC) / proxqp (whole body)")
    plain = gate(max_push("min_force_N = 1.0")).checks[0].search
    assert (plain.nmpc_solver, plain.wbc_solver) == (None, None) and "QP" not in plain.label
    run = gate(recovered("stand") + 'wbc_solver = "proxqp"\n').checks[0].experiment
    assert (run.nmpc_solver, run.wbc_solver) == (None, "proxqp")


def test_the_gates_json_names_the_solvers_each_search_and_run_ran():
    """The gate's JSON (what CI keeps) reads the solver keys back: each search's and each run's back-ends, as
    resolved (the closed loop's where a check sets none; no NMPC solver for a standing run)."""
    from cli.gate import gate_json

    text = (max_push("min_force_N = 1.0", extra='nmpc_solver = "proxqp"\nwbc_solver = "proxqp"\n')
            + max_push("min_force_N = 1.0", name="plain") + recovered("stand") + 'wbc_solver = "proxqp"\n')
    config = gate(text)
    document = gate_json(run(text), config)
    assert [search["solvers"] for search in document["searches"]] == [
        {"nmpc": "proxqp", "whole_body": "proxqp"}, {"nmpc": "daqp", "whole_body": "daqp"}]
    assert [r["solvers"] for r in document["runs"]] == [{"nmpc": None, "whole_body": "proxqp"}]


def test_a_recovered_check_changes_the_scenarios_push_field_by_field():
    experiment = gate(recovered("push") + "push_force_N = 90.0\npush_direction_deg = 90.0\n").checks[0].experiment
    assert (experiment.push.force_N, experiment.push.direction_deg, experiment.push.time_s) == (90.0, 90.0, 2.4)
    assert gate(recovered("push") + "push_force_N = 0.0\n").checks[0].experiment.push is None
    assert gate(recovered("stairs")).checks[0].experiment.push == "scenario"


def test_the_gates_search_is_the_max_push_bisection():
    outcome = run(max_push("min_force_N = 1.0"))
    reference = find_max_push(outcome.searches[0].query, fake_trial, resolution=5.0)
    assert outcome.searches[0].tried == reference.tried
    result = outcome.searches[0]
    assert result.max_push_N <= THRESHOLDS_N[("nmpc", ALL, 0.0)] < result.fallen_above_N
    assert result.fallen_above_N - result.max_push_N <= 5.0


def measured_force() -> float:
    return run(max_push("min_force_N = 0.0")).searches[0].max_push_N


@pytest.mark.parametrize("offset, status", [(-0.05, CheckStatus.PASS), (0.0, CheckStatus.PASS),
                                            (0.05, CheckStatus.FAIL)])
def test_max_push_in_newtons_passes_at_and_below_the_measured_value_and_fails_above(offset, status):
    force = measured_force()
    check = run(max_push(f"min_force_N = {force + offset!r}")).checks[0]
    assert check.status is status, check.message
    assert check.margin == pytest.approx(-offset, abs=1e-9) and check.unit == "N"
    assert f"{force:.1f} N" in check.message and check.measured == f"{force:.1f} N"


@pytest.mark.parametrize("offset, status", [(-1e-4, CheckStatus.PASS), (1e-4, CheckStatus.FAIL)])
def test_max_push_as_a_velocity_change_uses_the_mass(offset, status):
    delta_v = measured_force() * 0.1 / MASS_KG  # F T / m
    check = run(max_push(f"min_delta_v_mps = {delta_v + offset!r}")).checks[0]
    assert check.status is status, check.message
    assert check.unit == "m/s" and check.margin == pytest.approx(-offset, abs=1e-9)


def rungs() -> list[float]:
    return [result.max_push_N for result in run(ladder(0.0)).searches]


@pytest.mark.parametrize("offset, status", [(0.05, CheckStatus.PASS), (0.0, CheckStatus.PASS),
                                            (-0.05, CheckStatus.FAIL)])
def test_the_ladder_order_passes_within_its_margin_and_fails_beyond_it(offset, status):
    ankle, ankle_hip, top = rungs()
    assert ankle_hip < ankle < top  # the synthetic {ankle, hip} is weaker than {ankle}
    check = run(ladder(ankle - ankle_hip + offset)).checks[0]
    assert check.status is status, check.message
    assert check.margin == pytest.approx(offset, abs=1e-9)
    if status is CheckStatus.FAIL:
        assert f"ankle,hip {ankle_hip:.1f} N < ankle {ankle:.1f} N" in check.message


@pytest.mark.parametrize("offset, status", [(-0.05, CheckStatus.PASS), (0.0, CheckStatus.FAIL),
                                            (0.05, CheckStatus.FAIL)])
def test_the_ladders_top_must_beat_its_bottom_by_more_than_the_gain(offset, status):
    ankle, ankle_hip, top = rungs()
    check = run(ladder(10.0, top - ankle + offset)).checks[0]
    assert check.status is status, check.message


@pytest.mark.parametrize("offset, status", [(-1e-4, CheckStatus.PASS), (1e-4, CheckStatus.FAIL)])
def test_the_ratio_passes_below_the_measured_ratio_and_fails_above(offset, status):
    numerator, denominator = (result.max_push_N for result in run(ratio(1.0)).searches)
    assert run(ratio(1.0)).searches[1].query.planner == "lip"
    check = run(ratio(numerator / denominator + offset)).checks[0]
    assert check.status is status, check.message
    assert check.measured == f"{numerator / denominator:.3f}"


@pytest.mark.parametrize("scenario, status, measured", [("stairs", CheckStatus.PASS, "recovered"),
                                                        ("walk", CheckStatus.FAIL, "fell"),
                                                        ("point-feet", CheckStatus.FAIL, "not_recovered")])
def test_a_scenario_check_passes_only_when_recovered(scenario, status, measured):
    check = run(recovered(scenario)).checks[0]
    assert check.status is status and check.measured == measured


def test_a_search_shared_by_checks_runs_once_and_every_check_is_told_once():
    calls: list[tuple[float, float]] = []

    def counting_trial(query, force):
        calls.append((query.direction_deg, force))
        return fake_trial(query, force)

    told = []
    text = max_push("min_force_N = 1.0") + ladder(10.0) + recovered("stairs") + recovered("passage")
    outcome = run_gate(gate(text), trial=counting_trial, scenario=fake_scenario, executor=_InlineExecutor(),
                       on_check=told.append)
    assert len(outcome.searches) == 3 and len(outcome.runs) == 2
    assert len(calls) == sum(len(result.trials) for result in outcome.searches)
    assert sorted(check.name for check in told) == ["forward", "ladder", "passage", "stairs"]
    assert outcome.passed and not outcome.interrupted


def test_a_stop_request_leaves_the_unfinished_checks_not_run():
    done = []

    def stop() -> bool:
        return len(done) >= 6

    outcome = run(recovered("stairs") + max_push("min_force_N = 1.0"), stop_requested=stop,
                  progress=done.append)
    statuses = {check.name: check.status for check in outcome.checks}
    assert outcome.interrupted and not outcome.passed
    assert statuses["forward"] is CheckStatus.NOT_RUN
    assert 0.0 < done[-1] < 1.0


def test_a_run_that_raises_makes_its_checks_errors_and_the_others_still_run():
    def broken_trial(query, force):
        if query.direction_deg == 270.0 and force == 200.0:
            raise RuntimeError("planted bug\nsecond line")
        return fake_trial(query, force)

    text = max_push("min_force_N = 1.0").replace("direction_deg = 0.0", "direction_deg = 270.0")
    text += max_push("min_force_N = 1.0", name="forward-2")
    outcome = run_gate(gate(text + recovered("stairs")), trial=broken_trial, scenario=fake_scenario,
                       executor=_InlineExecutor())
    assert [check.status for check in outcome.checks] == [CheckStatus.ERROR, CheckStatus.PASS, CheckStatus.PASS]
    error = outcome.checks[0]
    assert error.message == ("error: RuntimeError in the 200 N trial of 270 deg at 2.4 s, ankle,hip,step,height, "
                             "finite feet, push: planted bug")
    assert "Traceback" in error.detail and "planted bug" in error.detail
    assert not outcome.passed and not outcome.interrupted


def test_a_process_pool_gives_the_figures_of_one_process():
    text = max_push("min_force_N = 1.0", extra="max_force_N = 80.0\n").replace("direction_deg = 0.0",
                                                                               "direction_deg = 270.0")
    text += recovered("walk")
    pooled = run_gate(gate(text), trial=fake_trial, scenario=fake_scenario, processes=2)
    inline = run(text)
    assert pooled.searches[0].tried == inline.searches[0].tried
    assert [c.status for c in pooled.checks] == [c.status for c in inline.checks] == [CheckStatus.PASS,
                                                                                       CheckStatus.FAIL]
    assert pooled.checks[0].wall_time_s > 0.0
