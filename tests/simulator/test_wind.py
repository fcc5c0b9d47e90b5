"""Steady wind, shear profiles and the discrete 1 − cos gust."""

from __future__ import annotations

import itertools
import math

import pytest

from simulator.wind import (
    LinearShear,
    LogarithmicShear,
    OneMinusCosineGust,
    PowerLawShear,
    SteadyWind,
    WindField,
)


def test_steady_and_sum() -> None:
    field = WindField((SteadyWind((3.0, -4.0, 0.5)), SteadyWind((1.0, 1.0, 0.0))))
    assert field.velocity_ned_mps(12.3, 500.0) == (4.0, -3.0, 0.5)
    assert WindField().velocity_ned_mps(0.0, 0.0) == (0.0, 0.0, 0.0)


def test_logarithmic_shear_mil_f_8785c() -> None:
    """W20 at 20 ft exactly; zero at the roughness length; ln-law ratio at 200 ft for z0 = 0.15 ft:
    ln(200/0.15)/ln(20/0.15) = 1.4706 (computed)."""
    shear = LogarithmicShear((10.0, 0.0, 0.0))
    assert shear.velocity_ned_mps(0.0, 6.096)[0] == pytest.approx(10.0, rel=1e-12)
    assert shear.velocity_ned_mps(0.0, 0.15 * 0.3048) == (0.0, 0.0, 0.0)
    assert shear.velocity_ned_mps(0.0, -1.0) == (0.0, 0.0, 0.0)
    ratio = math.log(200.0 / 0.15) / math.log(20.0 / 0.15)
    assert shear.velocity_ned_mps(0.0, 200.0 * 0.3048)[0] == pytest.approx(10.0 * ratio, rel=1e-12)
    assert ratio == pytest.approx(1.4706, abs=1e-4)
    with pytest.raises(ValueError, match="wind roughness_m must be positive"):
        LogarithmicShear((1.0, 0.0, 0.0), roughness_m=0.0)


def test_power_law_and_linear_shear() -> None:
    power = PowerLawShear((0.0, 8.0, 0.0), h_ref_m=10.0, exponent=1.0 / 7.0)
    assert power.velocity_ned_mps(0.0, 10.0) == pytest.approx((0.0, 8.0, 0.0))
    assert power.velocity_ned_mps(0.0, 1280.0)[1] == pytest.approx(8.0 * 2.0, rel=1e-12)  # 128^(1/7) = 2
    assert power.velocity_ned_mps(0.0, 0.0) == (0.0, 0.0, 0.0)
    linear = LinearShear((5.0, 0.0, 0.0), (0.01, -0.02, 0.0), h0_m=100.0)
    assert linear.velocity_ned_mps(0.0, 600.0) == pytest.approx((10.0, -10.0, 0.0))
    with pytest.raises(ValueError, match="wind h_ref_m must be positive"):
        PowerLawShear((1.0, 0.0, 0.0), h_ref_m=-1.0)


def test_one_minus_cosine_gust_shapes() -> None:
    gust = OneMinusCosineGust.from_length((0.0, 0.0, -6.0), length_m=120.0, airspeed_mps=60.0, start_s=1.0)
    assert gust.rise_s == 2.0
    assert gust.velocity_ned_mps(0.5, 0.0) == (0.0, 0.0, 0.0)
    assert gust.velocity_ned_mps(2.0, 0.0)[2] == pytest.approx(-3.0)  # half way: ½ Vm
    assert gust.velocity_ned_mps(3.0, 0.0)[2] == pytest.approx(-6.0)
    assert gust.velocity_ned_mps(100.0, 0.0)[2] == pytest.approx(-6.0)  # held (MIL-F-8785C)
    pulse = OneMinusCosineGust((4.0, 0.0, 0.0), start_s=0.0, rise_s=1.0, hold=False)
    assert pulse.velocity_ned_mps(1.0, 0.0)[0] == pytest.approx(4.0)
    assert pulse.velocity_ned_mps(1.5, 0.0)[0] == pytest.approx(2.0)
    assert pulse.velocity_ned_mps(2.0, 0.0) == (0.0, 0.0, 0.0)
    # Smooth: no step anywhere (largest change over 1 ms is the slope π Vm / (2T) times 1 ms).
    values = [pulse.velocity_ned_mps(k * 1e-3, 0.0)[0] for k in range(-10, 2100)]
    assert max(abs(b - a) for a, b in itertools.pairwise(values)) <= math.pi * 4.0 / 2.0 * 1e-3 * 1.0001
    with pytest.raises(ValueError, match="wind rise_s must be positive"):
        OneMinusCosineGust((1.0, 0.0, 0.0), start_s=0.0, rise_s=0.0)
