"""Reading grbl-family replies without a controller: identification from the documented
``$I`` replies of grblHAL, grbl and FluidNC, reset banners, and code tables per family."""
import pytest

from ThreePlanesWorkbench.motion.grbl_replies import alarm_text, error_text, identify, is_banner

#: grblHAL 1.1f's $I as measured on its simulator (tests/engine/test_grblhal_firmware.py)
GRBLHAL_INFO = ["[VER:1.1f.20260817:]", "[OPT:VNML+,100,1024,6,0]", "[AXS:6:XYZABC]",
                "[NEWOPT:ENUMS,RT+,TC,SED]", "[FIRMWARE:grblHAL]", "[DRIVER:Simulator]"]


def test_each_family_is_identified_from_its_info_lines():
    grblhal = identify(GRBLHAL_INFO)
    assert (grblhal.family, grblhal.version, grblhal.axes) == ("grblHAL", "1.1f.20260817",
                                                               "XYZABC")
    assert identify(["[VER:3.7 FluidNC v3.7.8:]", "[OPT:PHS]"]).family == "FluidNC"
    assert identify(["[VER:1.1h.20190825:]", "[OPT:V,15,128]"]).family == "grbl"
    assert identify([]).family == "grbl-compatible"


@pytest.mark.parametrize("line", ["Grbl 1.1h ['$' for help]",
                                  "GrblHAL 1.1f ['$' or '$HELP' for help]",
                                  "Grbl 3.7 [FluidNC v3.7.8 (wifi) '$' for help]"])
def test_reset_banners_of_the_three_families(line):
    assert is_banner(line)


@pytest.mark.parametrize("line", ["ok", "[MSG:Reset to continue]", "Grbl", "<Idle|MPos:0,0>"])
def test_other_lines_are_not_banners(line):
    assert not is_banner(line)


def test_codes_beyond_grbl_1_1_are_named_for_grblhal_only():
    assert "home the machine" in error_text(46, "grblHAL")
    assert "homing required" in alarm_text(11, "grblHAL")
    assert alarm_text(9, "FluidNC") == alarm_text(9, "grblHAL")  # grbl 1.1's own
    assert "FluidNC" in alarm_text(14, "FluidNC") and "spindle" not in alarm_text(14, "FluidNC")
    assert "documentation" in error_text(60, "grbl")
