"""usecases/cmm_source.py: the points source of a --cmm text, shared by the robot command
and (its live CMM) the panel; the kinds, and what each refuses before anything connects."""
import numpy as np
import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.motion import cmm
from ThreePlanesWorkbench.motion.journal import PlannedPose
from ThreePlanesWorkbench.usecases.cmm_source import SourceSpec, open_ipp_source, points_source


def test_a_source_text_names_its_kind_and_the_files_it_reads():
    assert SourceSpec.parse("watch:/cmm/out") == SourceSpec("watch:/cmm/out", "watch",
                                                            "/cmm/out", ("/cmm/out",))
    assert SourceSpec.parse("file:a.csv,b.dmi").reads == ("a.csv", "b.dmi")
    assert SourceSpec.parse("ipp://host:1294").reads == ()
    assert SourceSpec.parse(None).kind == ""


def test_each_kind_makes_its_source(tmp_path):
    twin = make_twin(seed=3)
    points = tmp_path / "pose.csv"
    write_points_csv(str(points), twin.measure(np.zeros((1, 6))))
    made = {text: points_source(SourceSpec.parse(text), timeout=1.0)
            for text in (f"watch:{tmp_path}", f"file:{points}", "prompt", "twin:7")}
    assert isinstance(made[f"watch:{tmp_path}"], cmm.WatchedFolder)
    assert isinstance(made[f"file:{points}"], cmm.ImportedPoints)
    assert isinstance(made["prompt"], cmm.PromptSource)
    assert isinstance(made["twin:7"], cmm.TwinSource)
    # twin:7 measures as the twin of seed 7 does (the same robot, the same noise)
    h = make_twin(seed=7).motors_for(np.array([[1.0, 0, 2, 0, 1, 0]]))
    expected = make_twin(seed=7).measure(h)
    got = made["twin:7"].acquire(PlannedPose(0, 4, np.zeros(6), h[0]), h[0])
    assert got.poses() == [4]
    for mine, theirs in zip(got.planes, expected.planes):
        np.testing.assert_array_equal(mine.xyz, theirs.xyz)


@pytest.mark.parametrize("text,message", [
    ("marlin:x", "expected watch:DIR, file:POINTS, prompt, ipp://HOST or twin:SEED"),
    ("watch:", "expected watch:DIR"),
    ("twin:x", "the seed must be a whole number from 0 to 4294967295"),
    ("twin:-1", "the seed must be a whole number from 0 to 4294967295"),  # was numpy's error
    ("twin:4294967296", "the seed must be a whole number from 0 to 4294967295"),
    ("ipp://", "expected ipp://HOST[:PORT]"),
    ("ipp://host:port", "expected ipp://HOST[:PORT]"),
    ("ipp://host", "needs --touch-points"),
])
def test_a_bad_source_is_refused_as_bad_input(text, message):
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")
                       .replace("+", r"\+")):
        points_source(SourceSpec.parse(text))


def test_the_touch_points_are_read_before_the_cmm_is_reached(tmp_path):
    bad = tmp_path / "touch.csv"
    bad.write_text("label,x,y,z\nalpha,1,2\n")
    # port 9 (discard) of a host that is never asked: the file is refused first
    with pytest.raises(InputError, match="touch.csv"):
        open_ipp_source("192.0.2.1", 9, str(bad), [np.zeros(6)], timeout=0.1,
                        on_client=lambda client: pytest.fail("connected"))
