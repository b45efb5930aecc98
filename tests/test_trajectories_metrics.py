import numpy as np
import pytest

from contactgym import metrics
from contactgym.models.trajectories import cooperative_force, quintic, sine_force


def test_quintic_boundary_conditions_and_derivatives():
    tf = 8.0
    for t, (s, ds, dds) in [(0.0, (0, 0, 0)), (tf, (1, 0, 0)), (20.0, (1, 0, 0))]:
        assert quintic(t, 0, tf) == pytest.approx((s, ds, dds), abs=1e-12)
    t = np.linspace(0.1, 7.9, 50)
    h = 1e-6
    s, ds, dds = quintic(t, 0, tf)
    np.testing.assert_allclose(
        ds, (quintic(t + h, 0, tf)[0] - quintic(t - h, 0, tf)[0]) / (2 * h), atol=1e-7
    )
    np.testing.assert_allclose(
        dds, (quintic(t + h, 0, tf)[1] - quintic(t - h, 0, tf)[1]) / (2 * h), atol=1e-6
    )
    # thesis 5.7 coefficients: a3 = 10 D / tf^3
    assert quintic(0.5, 0, tf)[0] == pytest.approx(
        10 * (0.5 / tf) ** 3 - 15 * (0.5 / tf) ** 4 + 6 * (0.5 / tf) ** 5
    )
    with pytest.raises(ValueError):
        quintic(0.0, 1.0, 1.0)


def test_force_profiles():
    assert sine_force(0.0, 30, 10, 0.75) == (30.0, 7.5)
    assert sine_force(9.0, 50, 15, 2 * np.pi / 8, t_end=8)[0] == 50.0
    # paper 000 profile: continuous at 10, 20, 60, 70 s
    for t in (10.0, 20.0, 60.0, 70.0):
        assert cooperative_force(t - 1e-9)[0] == pytest.approx(
            cooperative_force(t + 1e-9)[0], abs=1e-6
        )
    assert cooperative_force(65.0)[0] == pytest.approx(7.5)


def test_metrics():
    t = np.arange(0, 1, 0.01)
    x = np.where(t < 0.5, 2.0, 1.0)
    assert metrics.settling_time(t, x, 1.0, 0.1) == pytest.approx(0.5)
    assert metrics.settling_time(t, np.full_like(t, 5.0), 1.0, 0.1) == float("inf")
    assert metrics.overshoot_pct([12.0, 10.0], [10.0, 10.0]) == pytest.approx(20.0)
    assert metrics.contact_losses([1, 1, 0, 0, 1, 0, 1]) == 2
    assert metrics.l2_index(np.ones((100, 3)), 0.01) == pytest.approx(np.sqrt(3))
    assert metrics.rms([3.0, -3.0]) == 3.0 and metrics.max_abs([1, -4]) == 4.0
    assert len(metrics.tail(np.arange(100), 0.2)) == 20
