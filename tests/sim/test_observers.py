"""The loop's observers on scripted ticks: each figure against a hand-derived value."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from controller.reference import ControllerReference, FootReference, MeasuredState
from sim.observers import (
    SlipObserver,
    SolverObserver,
    SupportCopObserver,
    TickRecord,
    TimingObserver,
    TorqueObserver,
    stance_foot,
)

SOLES = np.array([[0.0, 0.07, 0.0], [0.0, -0.07, 0.0]])


@dataclass
class _Robot:
    rotation: np.ndarray

    def sole_rotation(self, k: int) -> np.ndarray:
        return self.rotation


def _reference(contact=(True, True), liftoff=(math.inf, math.inf)) -> ControllerReference:
    feet = tuple(FootReference(contact[k], 1.0 if contact[k] else 0.0, SOLES[k], 0.0, liftoff[k]) for k in range(2))
    zero = np.zeros(3)
    return ControllerReference(0.0, zero, zero, zero, zero, zero, zero, feet)  # type: ignore[arg-type]


def _tick(index=0, time=0.0, torque=np.zeros(2), contact=(True, True), cops=None, soles=SOLES, output=None,
          rotation=np.eye(3), liftoff=(math.inf, math.inf), data=None) -> TickRecord:
    measured = MeasuredState(time, np.zeros(3), np.zeros(3), soles, np.array([150.0, 150.0]), np.zeros(3))
    cops = [soles[0].copy(), soles[1].copy()] if cops is None else cops
    output = output or SimpleNamespace(ok=True, status_text="solved", solve_time_s=0.0)
    return TickRecord(index, time, measured, _reference(contact, liftoff), output, torque, np.array([150.0, 150.0]),
                      cops, _Robot(rotation), data)  # type: ignore[arg-type]


def test_torque_observer_ratio_and_largest_step():
    observer = TorqueObserver(np.array([10.0, 40.0]))
    for index, torque in enumerate(([1.0, -20.0], [1.5, -20.0], [4.0, -30.0], [4.0, -30.0])):
        observer.on_tick(_tick(index, 0.001 * index, np.array(torque)))
    figures = observer.report()
    assert figures.max_abs_torque_ratio == pytest.approx(0.75)  # |-30| / 40
    assert figures.max_torque_step_Nm == pytest.approx(10.0)  # -20 -> -30 at the third tick
    assert figures.max_torque_step_time_s == pytest.approx(0.002)


def test_slip_observer_measures_each_stance_from_where_it_settled():
    observer = SlipObserver(settle_s=0.02)
    soles = SOLES.copy()
    t = 0.0
    for _ in range(30):  # left settles, then drifts 3 mm in x over the stance
        soles = soles.copy()
        soles[0, 0] += 0.0001 if t >= 0.02 else 0.01  # big moves before the latch do not count
        observer.on_tick(_tick(time=t, soles=soles))
        t += 0.001
    observer.on_tick(_tick(time=t, contact=(False, True), soles=soles))  # left lifts: its stance period ends
    figures = observer.report()
    assert figures.max_foot_slip_m == pytest.approx(0.0009, abs=1e-9)  # 9 ticks of 0.1 mm after the latch at 0.02 s
    assert figures.max_foot_slip_per_step_m[0] == pytest.approx(0.0009, abs=1e-9)


def test_slip_observer_reports_no_slip_before_a_stance_settled():
    """A run that ends before any sole settles (a fall within the settle time) slipped nowhere: 0, no periods."""
    observer = SlipObserver(settle_s=0.02)
    for index in range(10):  # 10 ms of stance, shorter than the settle time
        observer.on_tick(_tick(time=0.001 * index, soles=SOLES.copy()))
    figures = observer.report()
    assert figures.max_foot_slip_m == 0.0 and figures.max_foot_slip_per_step_m == ()


def test_support_cop_observer_margin_in_the_stance_sole_frame():
    observer = SupportCopObserver(np.array([[0.10, 0.05], [0.10, 0.05]]))
    observer.on_tick(_tick())  # double support: not counted
    inside = [SOLES[0] + np.array([0.07, 0.01, 0.0]), None]
    observer.on_tick(_tick(contact=(True, False), cops=inside))
    yawed = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # sole turned 90 deg: x_world = -y_sole
    outside = [None, SOLES[1] + np.array([0.06, 0.0, 0.0])]  # 6 cm along the sole's 5 cm half width
    observer.on_tick(_tick(contact=(False, True), cops=outside, rotation=yawed))
    observer.on_tick(_tick(contact=(False, True), cops=[None, None]))
    figures = observer.report()
    assert figures.single_support_ticks == 3
    assert figures.single_support_cop_missing_ticks == 1
    assert figures.single_support_cop_outside_ticks == 2
    assert figures.single_support_min_cop_margin_m == pytest.approx(-0.01)


def test_solver_observer_counts_fallbacks():
    observer = SolverObserver()
    failed = SimpleNamespace(ok=False, status_text="fallback: solver status X", solve_time_s=0.0)
    for index, output in enumerate((None, None, failed, failed)):
        observer.on_tick(_tick(index, 0.001 * index, output=output))
    figures = observer.report()
    assert figures.qp_failures == 2
    assert figures.first_failure_status == "fallback: solver status X"
    assert figures.qp_failure_times_s == pytest.approx((0.002, 0.003))


def test_timing_observer_splits_build_and_solve():
    observer = TimingObserver()
    for index in range(3):
        output = SimpleNamespace(ok=True, status_text="solved", solve_time_s=1e-4)
        record = _tick(index, output=output)
        record.model_update_s, record.controller_s = 5e-5, 3e-4
        observer.on_tick(record)
    figures = observer.report()
    assert figures.wbc_step_ms.median == pytest.approx(0.35)
    assert figures.qp_build_us.median == pytest.approx(200.0)
    assert figures.qp_solve_us.p99 == pytest.approx(100.0)


def test_timing_observer_reads_each_tick_total_one_tick_later():
    observer = TimingObserver()
    totals = (1e-3, 2e-3, 4e-3, 8e-3)  # the wall time of ticks 0..3, each known only at the next tick
    for index in range(5):
        record = _tick(index, output=SimpleNamespace(ok=True, status_text="solved", solve_time_s=1e-4))
        record.model_update_s, record.controller_s, record.reference_s = 5e-5, 3e-4, 1.5e-4
        record.previous_tick_s = totals[index - 1] if index else math.nan
        observer.on_tick(record)
    figures = observer.report()
    assert figures.tick_us.median == pytest.approx(3000.0)  # median of the four complete ticks
    assert figures.reference_us.median == pytest.approx(150.0)
    # outside the controller: the tick minus model update, build, solve and reference (500 us)
    assert figures.outside_controller_us.median == pytest.approx(2500.0)


def test_timing_observer_rows_put_each_total_on_its_tick():
    observer = TimingObserver()
    assert observer._times().shape == (0, 5)
    for index, total in enumerate((math.nan, 1e-3, 2e-3)):  # each tick carries the total of the previous one
        record = _tick(index, output=SimpleNamespace(ok=True, status_text="solved", solve_time_s=1e-4))
        record.model_update_s, record.controller_s, record.reference_s, record.previous_tick_s = 5e-5, 3e-4, 2e-5, total
        observer.on_tick(record)
    times = observer._times()
    np.testing.assert_array_equal(times[:, :4], [[5e-5, 3e-4 - 1e-4, 1e-4, 2e-5]] * 3)
    np.testing.assert_array_equal(times[:, 4], [1e-3, 2e-3, math.nan])


def test_stance_foot_is_the_only_contact_or_the_later_lift_off():
    assert stance_foot(_reference((True, False))) == 0
    assert stance_foot(_reference((False, True))) == 1
    assert stance_foot(_reference((True, True), liftoff=(1.0, 2.0))) == 1  # the left lifts first
    assert stance_foot(_reference((True, True), liftoff=(3.0, 2.0))) == 0


@pytest.mark.parametrize("stance, com_y, sign", [(0, 0.0, 1.0), (1, 0.0, -1.0), (0, 0.02, 1.0), (1, -0.09, 1.0),
                                                (0, float(SOLES[0, 1]), 1.0)],
                         ids=["left-of-com", "right-of-com", "left-near", "right-beyond", "under-the-com"])
def test_the_push_observer_notes_the_stance_foot_and_its_side_of_the_com(stance, com_y, sign):
    """At a push's first tick: the foot in contact, and +1 when it is left of the CoM (world y) or under it, -1 when
    right."""
    from sim.observers import PushContact, PushObserver
    from sim.push import Push

    push = Push(100.0, 90.0, 2.4, 0.1)
    pushes = SimpleNamespace(pushes=[push], model=SimpleNamespace(opt=SimpleNamespace(timestep=0.001)))
    observer = PushObserver(pushes)  # type: ignore[arg-type]
    feet = tuple(FootReference(k == stance, 1.0 if k == stance else 0.0, SOLES[k].copy()) for k in range(2))
    measured = SimpleNamespace(sole_positions=SOLES, com_position=np.array([0.0, com_y, 0.6]))
    before = tuple(FootReference(k != stance, 1.0 if k != stance else 0.0, SOLES[k].copy()) for k in range(2))
    observer.on_tick(SimpleNamespace(time=2.3, reference=SimpleNamespace(feet=before), measured=measured))
    for time in (2.4, 2.45):  # the push's first tick, then one during it with the other foot down
        observer.on_tick(SimpleNamespace(time=time, reference=SimpleNamespace(feet=feet if time == 2.4 else before),
                                         measured=measured))
    assert observer.report() == (PushContact(stance, sign),)


def test_a_series_without_the_momentum_chain_has_empty_fields_of_their_widths():
    """Runs that do not sample the angular-momentum chain (searches) give its fields as (0, width) arrays, so
    that readers stack and slice them like sampled ones."""
    from dataclasses import fields

    from sim.momentum import MOMENTUM_FIELDS
    from sim.series import LoopSeries

    widths = {name: 2 if name.startswith("cmp_offset") else 3 for name in MOMENTUM_FIELDS}
    defaults = {f.name: f.default_factory() for f in fields(LoopSeries) if f.name in MOMENTUM_FIELDS}
    assert set(defaults) == set(MOMENTUM_FIELDS)
    assert {name: value.shape for name, value in defaults.items()} == {name: (0, w) for name, w in widths.items()}


def test_the_slip_report_closes_both_feet_open_stances():
    """A run that ends with both soles settled and down reports each foot's open stance as a period of its own."""
    observer = SlipObserver(settle_s=0.01)
    soles = SOLES.copy()
    for index in range(31):  # both latch at the 10 ms tick; then the left drifts 1 mm, the right 2 mm, in x
        soles = soles.copy()
        if index > 10:
            soles[0, 0] += 0.0001 if index <= 20 else 0.0
            soles[1, 0] += 0.0001
        observer.on_tick(_tick(time=0.001 * index, soles=soles))
    figures = observer.report()
    assert figures.max_foot_slip_per_step_m == pytest.approx((0.001, 0.002), abs=1e-9)
    assert figures.max_foot_slip_m == pytest.approx(0.002, abs=1e-9)


def test_the_solver_report_is_immutable():
    from dataclasses import FrozenInstanceError

    figures = SolverObserver().report()
    with pytest.raises(FrozenInstanceError):
        figures.failures = 0  # type: ignore[misc]


def test_every_report_record_of_the_observers_is_frozen():
    """The figures an observer reports go into the run's result: each record is a frozen dataclass."""
    import dataclasses

    import sim.observers as observers

    records = [value for name, value in vars(observers).items()
               if name.endswith("Figures") and dataclasses.is_dataclass(value) and value.__module__ == observers.__name__]
    assert len(records) >= 5 and observers.SupportCopFigures in records
    for record in records:
        assert record.__dataclass_params__.frozen, record.__name__


@pytest.mark.parametrize("tilt", [0.0, 0.3, math.pi / 2, 2.5])
def test_the_series_sole_tilt_is_each_soles_angle_from_the_vertical(tilt):
    """The sole's tilt is the angle between its normal and the world's z, for any roll of the sole (acos of its
    rotation's zz entry, clamped against round-off)."""
    from sim.series import SeriesObserver

    rotation = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(tilt), -math.sin(tilt)],
                         [0.0, math.sin(tilt), math.cos(tilt)]])
    data = SimpleNamespace(qpos=np.zeros(3), ctrl=np.zeros(2))
    pushes = SimpleNamespace(active_force=lambda time: np.zeros(3), model=None)
    observer = SeriesObserver(pushes, 9.81, decimation=1, sample_momentum=False)  # type: ignore[arg-type]
    observer.on_tick(_tick(rotation=rotation, data=data))
    np.testing.assert_allclose(observer.report().sole_tilt[0], [tilt, tilt], atol=1e-12)
