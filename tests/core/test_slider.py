"""The level slider equals evaluating the fractional-level curve."""

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.multires import Multiresolution
from sketchwb_core.slider import LevelSlider
from oracles import cox_de_boor


@pytest.mark.parametrize("cont", ["none", "C0", "C1"])
def test_slider_points_equal_the_curve(cont):
    rng = np.random.default_rng(4)
    P = np.cumsum(rng.normal(size=(2**8 + 3, 2)), axis=0)
    mr = Multiresolution.from_curve(BSplineCurve(3, uniform_knots(2**8), P))
    sl = LevelSlider(mr, 500, cont)
    for L in (0.0, 1.3, 4.0, 5.75, 7.999, 8.0):
        crv = mr.curve(L, cont)
        ref = cox_de_boor(crv.knots, 3, sl.u) @ crv.poles
        assert np.abs(sl.points(L) - ref).max() < 1e-9
    with pytest.raises(CurveError, match="level"):
        sl.points(8.5)
