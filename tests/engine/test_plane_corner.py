"""The twin's planes and probe layouts: the spread pattern of any count of points."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.simulate.plane_corner import PATTERN_RANGE, probe_pattern
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


def test_probe_pattern_for_other_counts_is_spread_and_not_collinear():
    for n in range(3, 17):
        p = probe_pattern(n)
        assert p.shape == (n, 2) and len(np.unique(p, axis=0)) == n
        assert np.all((p >= PATTERN_RANGE[0]) & (p <= PATTERN_RANGE[1]))
        # Spans the pattern's range in both directions, two rows at least.
        np.testing.assert_allclose(np.ptp(p, axis=0), np.ptp(PATTERN_RANGE), atol=1e-12)
        assert np.linalg.svd(p - p.mean(axis=0), compute_uv=False)[-1] > 0.2
    np.testing.assert_allclose(probe_pattern(4), [[0.15, 0.15], [0.85, 0.15],
                                                  [0.15, 0.85], [0.85, 0.85]])
    with pytest.raises(ValueError):
        probe_pattern(2)
    with pytest.raises(ValueError, match="layout"):
        make_twin(seed=0, layout="grid")
