"""The fitted planes of a campaign as the ``planes`` command writes them."""
import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.engine.measure.planes import PlaneFit, fit_plane
from ThreePlanesWorkbench.usecases.fitted_planes import fitted_planes, plane_rows


def test_plane_rows_of_a_fitted_feature_and_a_three_point_plane():
    fits = {5: {"alpha": PlaneFit.from_feature([1, 2, 3], [0, 0, 1]),
                "beta": fit_plane([[0, 0, 0], [1, 0, 0], [0, 0, 1]], ijk=[[0, -1, 0]] * 3)}}
    feature, three = plane_rows(fits)
    assert feature[:9] == [5, "alpha", 1.0, 2.0, 3.0, 0.0, 0.0, 1.0, 0]
    assert all(np.isnan(v) for v in feature[9:])           # no points: statistics unknown
    assert three[1] == "beta" and three[8] == 3 and three[6] == -1.0
    assert three[9] == 0.0 and three[10] == 0.0 and three[11] < 1e-15
    assert np.isnan(three[12]) and np.isnan(three[13])     # 3 points: no noise estimate


def test_a_plane_whose_outward_side_nothing_tells_is_named_with_its_line():
    xyz = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [10.0, 10.0, 0.01]])
    alone = PlanePoints(pose=3, label="alpha", xyz=xyz, lines=[7, 8, 9, 10], source="p.csv")
    found = Diagnostics()
    fits = fitted_planes(Measurements([alone]), found)
    assert list(fits) == [3] and not fits[3]["alpha"].oriented
    assert [(d.file, d.line) for d in found] == [("p.csv", 7)]
    assert "pose 3, plane alpha: no probe vectors" in found[0].message
    with_vectors = PlanePoints(pose=3, label="alpha", xyz=xyz,
                               ijk=np.tile([0.0, 0.0, 1.0], (4, 1)), lines=[7, 8, 9, 10],
                               source="p.csv")
    found = Diagnostics()
    fitted_planes(Measurements([with_vectors]), found)
    assert found == []
