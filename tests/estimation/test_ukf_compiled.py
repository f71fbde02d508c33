"""The UKF's sigma-point propagation, built with gcc (onboard.estimation.ukf.compiled_call), is the same
function as casadi's own evaluation of the one model's RK4 step: every variant of the state (the vertical
channel in the UKF or the LKF, with and without the external force)."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.estimation.ukf import compiled_call, process_function
from onboard.model.params import default_vehicle


@pytest.mark.parametrize(("vertical_in_ukf", "with_force"), [(False, False), (False, True), (True, False),
                                                             (True, True)])
def test_the_compiled_propagation_equals_casadis_evaluation(vertical_in_ukf: bool, with_force: bool) -> None:
    rng = np.random.default_rng(3)
    p = default_vehicle().to_vector()
    for n_points in (1, 27):
        f = process_function(vertical_in_ukf, n_points, with_force)
        S = rng.normal(size=(f.size1_in(0), n_points)) * 0.3
        xa, u = rng.normal(size=6) * 0.2, np.array([0.1, -0.05, 0.2])
        ours = compiled_call(f)(S, xa, u, p, 1.0 / 120)
        theirs = np.asarray(f(S, xa, u, p, 1.0 / 120), float)
        assert ours.shape == theirs.shape == (f.size1_in(0), n_points)
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14)
        assert np.abs(ours - S).max() > 1e-4          # the step moved the state (not an identity)
