"""The grbl controller's setup checks without a firmware: the connect step's settings on
the project's simulator (its ``$$`` is grbl 1.1's form), the steps/mm a resumed session
keeps, and grblHAL's soft-limit envelope."""
import numpy as np
import pytest

from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.faults import ControllerSetupError

FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}


def test_tolerance_and_rates_come_from_the_settings_the_controller_lists():
    controller = open_controller("tpsim://settings?time_factor=0.01", **FAST)
    try:
        # the simulator lists 1000 steps/mm and reports three decimals
        assert np.allclose(controller.tolerance, 0.5 / 1000 + 0.0005 + 0.00005, atol=2e-9)
        assert np.array_equal(controller.max_rates, np.full(6, 6000.0))  # its $110-$115
        assert controller.warnings == []
        controller.check_setup(np.tile([-40.0, 40.0], (6, 1)))
        with pytest.raises(ControllerSetupError, match=r"\$130=80.000 mm is shorter than the "
                                                       r"stroke \[-50, 50\]"):
            controller.check_setup(np.tile([-50.0, 50.0], (6, 1)))
    finally:
        controller.close()


def test_a_resumed_session_refuses_a_controller_whose_steps_per_mm_changed():
    controller = open_controller("tpsim://identity?time_factor=0.01", **FAST)
    try:
        identity = controller.identity()
        assert identity["steps_per_mm"] == [1000.0] * 6
        controller.check_same(identity)
        controller.check_same({})  # a journal of an older version keeps none
        changed = dict(identity, steps_per_mm=[1000.0, 250.0, 1000.0, 1000.0, 1000.0, 1000.0])
        with pytest.raises(ControllerSetupError, match=r"link 2: \$101 is 1000 steps/mm, the "
                                                       r"session started with 250"):
            controller.check_same(changed)
    finally:
        controller.close()


def homed_controller(**settings):
    """A controller on the simulator whose settings are replaced by grblHAL's as listed
    (``n=value``), homed, its h = 0 at machine -100 mm on every axis."""
    controller = open_controller("tpsim://envelope?time_factor=0.01", **FAST)
    controller.settings = {130 + k: "200.000" for k in range(6)}
    controller.settings.update({20: "1", 22: "1", 27: "5.000"})
    controller.settings.update({int(n[1:]): v for n, v in settings.items()})
    controller.set_origin([-100.0] * 6)
    controller.state, controller.homed = "Idle", True
    return controller


# grblHAL's work envelope (machine_limits.c, limits_set_work_envelope), travel 200 mm,
# pull-off 5 mm: a stroke reaching within 5 mm of either end is refused only when hard
# limits are on and the axis is in a homing cycle, since only then does the firmware keep
# the pull-off clear of the switches.
@pytest.mark.parametrize("settings, reach, refused", [
    ({}, (-199.0, -1.0), None),                                    # [-200, 0]
    ({"s21": "1"}, (-199.0, -1.0), None),                          # no homing cycle: no shrink
    ({"s44": "63"}, (-199.0, -1.0), None),                         # no hard limits: no shrink
    ({"s21": "1", "s44": "4", "s45": "3"}, (-194.0, -6.0), None),  # A, B, C not homed in cycles
    ({"s21": "1", "s44": "63"}, (-194.0, -6.0), None),             # [-195, -5]
    ({"s21": "1", "s44": "63"}, (-194.0, -4.0), "-195..-5"),
    ({"s21": "1", "s44": "63"}, (-196.0, -6.0), "-195..-5"),
])
def test_the_soft_limit_envelope_is_grblhals_shrunk_by_the_pull_off(settings, reach, refused):
    controller = homed_controller(**settings)
    stroke = np.tile(np.array(reach) + 100.0, (6, 1))
    try:
        if refused is None:
            controller.check_setup(stroke)
        else:
            with pytest.raises(ControllerSetupError) as error:
                controller.check_setup(stroke)
            line = str(error.value)
            assert "\n" not in line and f"outside the soft limits {refused}" in line
            assert "$27=5.000" in line and "$21=1" in line
    finally:
        controller.close()


@pytest.mark.parametrize("direction, envelope", [("0", (-195.0, 0.0)), ("63", (0.0, 195.0))])
def test_an_origin_set_by_homing_shrinks_the_envelope_at_the_switch_end_only(direction,
                                                                            envelope):
    controller = homed_controller(s21="1", s44="63", s22="9", s23=direction)
    lo, hi = envelope
    try:
        controller.set_origin([(lo + hi) / 2] * 6)
        half = (hi - lo) / 2
        controller.check_setup(np.tile([-half, half], (6, 1)))
        with pytest.raises(ControllerSetupError, match=rf"soft limits {lo:g}..{hi:g} "):
            controller.check_setup(np.tile([-half - 0.5, half - 0.5], (6, 1)))
        with pytest.raises(ControllerSetupError, match=rf"soft limits {lo:g}..{hi:g} "):
            controller.check_setup(np.tile([-half + 0.5, half + 0.5], (6, 1)))
    finally:
        controller.close()
