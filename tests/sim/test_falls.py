"""Fall detection: an unactuated robot falls, a held one does not; a knee on the floor is a non-foot contact."""

from __future__ import annotations

import mujoco

from holding import settle
from sim.contacts import ContactSensor
from sim.falls import FallDetector


def test_unactuated_robot_falls_and_held_robot_does_not(mj_model):
    detector = FallDetector(mj_model)
    sensor = ContactSensor(mj_model)
    held = settle(mj_model, 0.5)
    assert detector.check(held) is None and sensor.non_foot_contacts(held) == ()
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("stand").id)
    fall, touching = None, ()
    while data.time < 3.0 and fall is None and not touching:
        data.ctrl[:] = 0.0
        mujoco.mj_step(mj_model, data)
        fall, touching = detector.check(data), sensor.non_foot_contacts(data)
    assert fall is not None or touching, "a limp robot must be detected as fallen within 3 s"
    if fall is not None:
        assert fall.kind in {"pelvis_height", "torso_tilt"} and str(fall).startswith(fall.kind)
    assert data.time < 3.0


def test_a_torso_upside_down_is_a_tilt_even_past_the_cosines_range(mj_model):
    """A torso z axis pointing down (its world z component -1, or a round-off below it) is a 180 deg tilt, not a
    math domain error; one just over 1 is upright."""
    import math

    detector = FallDetector(mj_model)
    data = settle(mj_model, 0.2)
    torso = mj_model.body(detector.config.torso_body).id
    for cos_tilt, tilted in ((-1.0, True), (-1.0 - 1e-12, True), (1.0 + 1e-12, False)):
        data.xmat[torso, 8] = cos_tilt
        fall = detector.check(data)
        assert (fall is not None) is tilted
        if tilted:
            assert fall.kind == "torso_tilt" and f"{math.degrees(math.pi):.1f} deg" in str(fall)


def test_a_pelvis_at_the_height_bound_is_not_a_fall_and_just_below_it_is(mj_model):
    """The pelvis falls when it is below ``min_pelvis_height`` above the lower sole, not at it."""
    detector = FallDetector(mj_model)
    data = settle(mj_model, 0.2)
    pelvis = mj_model.body(detector.config.pelvis_body).id
    lower_sole = min(float(data.site(name).xpos[2]) for name in ("l_sole", "r_sole"))
    bound = detector.config.min_pelvis_height
    data.xpos[pelvis, 2] = lower_sole + bound
    assert float(data.xpos[pelvis, 2]) - lower_sole == bound  # exactly the bound, to the last bit
    assert detector.check(data) is None
    data.xpos[pelvis, 2] = lower_sole + bound - 1e-6
    assert detector.check(data).kind == "pelvis_height"
