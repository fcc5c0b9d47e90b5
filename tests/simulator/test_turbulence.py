"""Dryden and von Kármán turbulence: scales, filters and generated spectra against MIL-F-8785C.

Spectral check: 2^18 samples at 50 Hz (87 min of flight) at 100 m above ground, 50 m/s, b = 10 m,
moderate; Welch (Hann, 4096-sample segments, half overlap: ≈ 127 averages, 0.077 rad/s resolution),
the one-sided PSD per rad/s averaged over four log-spaced bands between 0.3 rad/s (four resolution
bins) and the upper limit, and compared with the specification's analytic spectrum averaged over the
same bins. Tolerance 20 % per band: over four seeds at 2^17 samples the band ratios scattered with a
standard deviation of ≈ 8 % in the lowest band (≈ 3 % higher up), i.e. ≈ 5.5 % at 2^18, so 20 % is
3.5σ at worst; the seed is fixed, so the test is deterministic. An intensity 15 % off (32 % in PSD)
or a scale length 1.5 times off fails it; the RMS test below is the tighter check of σ. The upper
limit keeps aliasing (the sampled spectrum is the sum of its images; < 1 % below a twentieth of the sampling
frequency, 15 rad/s) and, for von Kármán, the rational approximation (within 5 % of the exact
spectrum up to L ω / V = 15, see ``test_filters_reproduce_the_spectra``) out of the comparison.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import signal

from simulator import turbulence
from simulator.rigid_body import euler_to_quat, rotate_ned_to_body
from simulator.turbulence import (
    FT_M,
    KT_MPS,
    Gust,
    Turbulence,
    TurbulenceConfig,
    gust_to_body,
    scales,
    spectrum,
)

H_M, V_MPS, B_M, DT_S = 100.0, 50.0, 10.0, 0.02
COMPONENTS = "uvwpqr"


def series(model: str, seed: int, n: int, h_m: float = H_M, v_mps: float = V_MPS) -> np.ndarray:
    gen = Turbulence(TurbulenceConfig(wingspan_m=B_M, dt_s=DT_S, model=model), seed)
    return np.array([gen.step(h_m, v_mps) for _ in range(n)])


@pytest.fixture(scope="module", params=["dryden", "von_karman"])
def long_run(request):
    return request.param, series(request.param, seed=7, n=2**18)


def test_low_and_high_altitude_scales() -> None:
    """At 1000 ft the low-altitude formulas give L = 1000 ft and σu = σv = σw = 0.1 W20 (the
    factor 0.177 + 0.000823 h is 1 there); above 2000 ft L = 1750 / 2500 ft and σ is read from the
    exceedance table (moderate = 1e-3: 9.6 ft/s at 1750 ft, 10.6 at 3750 ft)."""
    s = scales(1000.0 * FT_M, "dryden", "moderate")
    assert s == pytest.approx((3.0 * KT_MPS,) * 3 + (1000.0 * FT_M,) * 3, rel=1e-12)
    assert scales(1000.0 * FT_M, "von_karman", "severe").sigma_w_mps == pytest.approx(4.5 * KT_MPS, rel=1e-12)
    high = scales(2750.0 * FT_M, "von_karman", "moderate")
    assert high == pytest.approx((10.1 * FT_M,) * 3 + (2500.0 * FT_M,) * 3, rel=1e-12)
    assert scales(10_000.0, "dryden", "light").length_w_m == pytest.approx(1750.0 * FT_M)
    assert scales(20_000.0, "dryden", "moderate").sigma_u_mps == 0.0  # above the 1e-3 row's last entry
    # Between 1000 and 2000 ft: linear between the two models' values.
    mid = scales(1500.0 * FT_M, "dryden", "moderate")
    low, high = scales(1000.0 * FT_M, "dryden", "moderate"), scales(2000.0 * FT_M, "dryden", "moderate")
    assert mid == pytest.approx(tuple(0.5 * (a + b) for a, b in zip(low, high, strict=True)), rel=1e-12)
    # Near the ground: u and v stronger and longer than w; the height is held at 10 ft or more.
    ground = scales(30.0, "dryden", "moderate")
    assert ground.sigma_u_mps > ground.sigma_w_mps and ground.length_u_m > ground.length_w_m
    assert ground.length_w_m == pytest.approx(30.0, rel=1e-12)
    assert scales(0.0, "dryden", "moderate") == scales(10.0 * FT_M, "dryden", "moderate")


@pytest.mark.parametrize("model", ["dryden", "von_karman"])
def test_filters_reproduce_the_spectra(model: str) -> None:
    """|H(jω)|² of the continuous filters against the specification's spectra: Dryden exactly
    (rounding, 1e-9); the von Kármán rational approximation within 5 % for L ω / V ≤ 15 (measured:
    3.3 % at most below 3, 5 % is first exceeded at 16 for u and 22 for v, w; above that the rational
    filters fall off as ω⁻² where the exact spectra fall as ω^(-5/3))."""
    s = scales(H_M, model, "moderate")
    x = np.logspace(-3, math.log10(15.0), 200)
    for a, b, c, rows in turbulence._chains(model, s, V_MPS, B_M):
        for row, c_row in zip(rows, c, strict=True):
            comp = COMPONENTS[row]
            length = {"u": s.length_u_m, "v": s.length_v_m, "r": s.length_v_m}.get(comp, s.length_w_m)
            w = x * V_MPS / length
            h = np.array([c_row @ np.linalg.solve(1j * om * np.eye(a.shape[0]) - a, b[:, 0]) for om in w])
            ratio = np.abs(h) ** 2 / spectrum(model, comp, w, s, V_MPS, B_M)
            tol = 1e-9 if model == "dryden" or comp == "p" else 0.05
            assert np.max(np.abs(ratio - 1.0)) < tol, comp


def test_generated_spectra_match_the_specification(long_run) -> None:
    model, y = long_run
    s = scales(H_M, model, "moderate")
    f, psd_hz = signal.welch(y, fs=1.0 / DT_S, nperseg=4096, axis=0)
    omega, psd = 2.0 * np.pi * f, psd_hz / (2.0 * np.pi)
    for j, comp in enumerate(COMPONENTS):
        length = {"u": s.length_u_m, "v": s.length_v_m, "r": s.length_v_m}.get(comp, s.length_w_m)
        top = 15.0 if model == "dryden" else min(15.0, 10.0 * V_MPS / length)
        edges = np.geomspace(0.3, top, 5)
        expected = spectrum(model, comp, omega, s, V_MPS, B_M)
        for lo, hi in itertools.pairwise(edges):
            band = (omega >= lo) & (omega < hi)
            ratio = psd[band, j].mean() / expected[band].mean()
            assert ratio == pytest.approx(1.0, abs=0.2), f"{model} {comp} {lo:.2f}-{hi:.2f} rad/s"
    # r_u: u's rate along the path through r's filter, (ω/V)²/(1 + (3bω/(πV))²)·Φu
    yaw_filter = (omega / V_MPS) ** 2 / (1.0 + (3.0 * B_M * omega / (math.pi * V_MPS)) ** 2)
    expected = yaw_filter * spectrum(model, "u", omega, s, V_MPS, B_M)
    top = 15.0 if model == "dryden" else min(15.0, 10.0 * V_MPS / s.length_u_m)
    for lo, hi in itertools.pairwise(np.geomspace(0.3, top, 5)):
        band = (omega >= lo) & (omega < hi)
        ratio = psd[band, 6].mean() / expected[band].mean()
        assert ratio == pytest.approx(1.0, abs=0.2), f"{model} r_u {lo:.2f}-{hi:.2f} rad/s"


def test_rms_matches_sigma(long_run) -> None:
    """Sample RMS of u, v, w against σ: 7 %. Standard error of a variance estimate over T = 5243 s
    with correlation time ≈ L/V ≤ 5.3 s is √(2·5.3/5243) ≈ 4.5 %, i.e. ≈ 2.3 % in RMS; 7 % is 3σ.
    The filters start from their stationary distribution, so no burn-in is discarded."""
    model, y = long_run
    s = scales(H_M, model, "moderate")
    rms = np.sqrt(np.mean(y[:, :3] ** 2, axis=0))
    assert rms == pytest.approx([s.sigma_u_mps, s.sigma_v_mps, s.sigma_w_mps], rel=0.07)
    assert np.abs(y.mean(axis=0)[:3]).max() < 0.1 * s.sigma_w_mps


@pytest.mark.parametrize("model", ["dryden", "von_karman"])
def test_same_seed_same_gusts_bit_for_bit(model: str) -> None:
    cfg = TurbulenceConfig(wingspan_m=B_M, dt_s=0.002, model=model, severity="severe")
    heights = np.linspace(50.0, 300.0, 1000)  # climbing through the low-altitude band: rescheduling
    speeds = np.linspace(40.0, 80.0, 1000)

    def run(gen: Turbulence) -> np.ndarray:
        return np.array([gen.step(h, v) for h, v in zip(heights, speeds, strict=True)])

    first = run(Turbulence(cfg, 42))
    assert np.array_equal(first, run(Turbulence(cfg, 42)))
    gen = Turbulence(cfg, 1)
    run(gen)
    gen.reset(42)
    assert np.array_equal(first, run(gen))
    other = run(Turbulence(cfg, 43))
    assert not np.allclose(first, other)
    assert np.all(np.isfinite(first)) and np.std(first[:, 0]) > 0.1


def test_bad_configuration_and_inputs() -> None:
    with pytest.raises(ValueError, match="turbulence model must be"):
        TurbulenceConfig(wingspan_m=10.0, dt_s=0.01, model="kolmogorov")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="turbulence severity must be"):
        TurbulenceConfig(wingspan_m=10.0, dt_s=0.01, severity="extreme")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="turbulence wingspan_m must be positive"):
        TurbulenceConfig(wingspan_m=0.0, dt_s=0.01)
    with pytest.raises(ValueError, match="turbulence dt_s must be positive"):
        TurbulenceConfig(wingspan_m=10.0, dt_s=float("nan"))
    gen = Turbulence(TurbulenceConfig(wingspan_m=10.0, dt_s=0.01), 0)
    with pytest.raises(ValueError, match="finite height and airspeed"):
        gen.step(float("nan"), 50.0)
    with pytest.raises(ValueError, match="turbulence component must be"):
        spectrum("dryden", "x", np.ones(1), scales(100.0, "dryden", "light"), 50.0, 10.0)
    # At rest on the ground the generator still runs (airspeed held at MIN_AIRSPEED_MPS).
    assert all(math.isfinite(v) for v in gen.step(0.0, 0.0))


def test_gust_axes_mean_wind_below_1000_ft_body_above_2000_ft() -> None:
    """Heading north, pitched up 10°, in a wind blowing towards the west (from the east): at 500 ft the
    gust's u (along the mean wind) is the air moving west, i.e. to the aircraft's left (−y body), its v
    (right of the wind: north) lies along the body x, pitched, and w (down) along body z, pitched; the
    yaw gust, the path derivative of the body's lateral gust, is then −r_u (u's); p and q are kept. At
    3000 ft the gust is body axes unchanged; at 1500 ft halfway between. In calm air the mean-wind
    axes follow the heading (here: body x horizontal), and r is the generator's."""
    q = euler_to_quat(0.0, math.radians(10.0), 0.0)
    gust = Gust(1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 0.4)
    west_wind = (0.0, -10.0, 0.0)
    low = gust_to_body(gust, 500 * FT_M, q, west_wind)
    expected = rotate_ned_to_body(q, (2.0, -1.0, 3.0))  # u west, v north, w down
    assert low[:3] == pytest.approx(expected, abs=1e-12)
    assert low[3:] == pytest.approx((0.1, 0.2, -0.4, 0.0), abs=1e-12)
    assert gust_to_body(gust, 3000 * FT_M, q, west_wind) == gust._replace(r_u_radps=0.0)
    mid = gust_to_body(gust, 1500 * FT_M, q, west_wind)
    assert mid[:3] == pytest.approx([(a + b) / 2 for a, b in zip(expected, gust[:3], strict=True)], abs=1e-12)
    assert mid.r_radps == pytest.approx((-0.4 + 0.3) / 2, abs=1e-12)
    calm = gust_to_body(gust, 500 * FT_M, q, (0.0, 0.0, 0.0))
    assert calm[:3] == pytest.approx(rotate_ned_to_body(q, (1.0, 2.0, 3.0)), abs=1e-12)
    assert calm[3:] == pytest.approx((0.1, 0.2, 0.3, 0.0), abs=1e-12)


def test_the_yaw_gust_turns_with_the_lateral_gust_whatever_the_wind() -> None:
    """The yaw gust is the path derivative of the body's lateral gust, r = ∂v/∂x, in every mean wind.
    Heading north at 300 ft, the same generated series in calm air, in a headwind and in a wind from the
    east: in the headwind the body's v and r are calm air's, both negated (before, r kept its sign while
    v turned, and the C172 rolled 30 % more in a headwind than in a tailwind of the same turbulence); in
    the crosswind the lateral gust is u's and so is the yaw gust (−u, −r_u), whose spectrum is u's
    through r's filter (checked in ``test_generated_spectra_match_the_specification``)."""
    gen = Turbulence(TurbulenceConfig(wingspan_m=B_M, dt_s=DT_S, severity="light"), 5)
    level_north = euler_to_quat(0.0, 0.0, 0.0)
    h_m = 300 * FT_M
    gusts = [gen.step(h_m, V_MPS) for _ in range(2000)]
    for g in gusts[::50]:
        calm = gust_to_body(g, h_m, level_north, (0.0, 0.0, 0.0))
        head = gust_to_body(g, h_m, level_north, (-5.0, 0.0, 0.0))
        across = gust_to_body(g, h_m, level_north, (0.0, -5.0, 0.0))
        assert (head.v_mps, head.r_radps) == pytest.approx((-calm.v_mps, -calm.r_radps), abs=1e-12)
        assert (head.p_radps, head.q_radps) == (calm.p_radps, calm.q_radps)
        assert (across.v_mps, across.r_radps) == pytest.approx((-g.u_mps, -g.r_u_radps), abs=1e-12)
    rates = np.array([g.r_u_radps for g in gusts])
    assert rates[0] == 0.0 and np.std(rates[100:]) > 0.1 * np.std([g.r_radps for g in gusts])


def test_at_rest_in_a_gusty_wind_the_gusts_stay_the_specifications() -> None:
    """An aircraft stopped on the runway in a 2 m/s wind, light turbulence at 10 ft (σu 1.5 m/s): its
    airspeed is the wind and the gust in it, 0-4 m/s, and the filters reschedule with it every few
    ticks. Held at 5 m/s or more the gusts stay within 6 σu over 200 s (measured 6.5 m/s at most); held
    at 1 m/s, switching between realisations that far apart pumped them to 15.7 m/s here, and to
    143 m/s in the sim (the flapped C172 landing, stopped; MIN_AIRSPEED_MPS). A filter state that is
    not finite starts again from the stationary distribution."""
    gen = Turbulence(TurbulenceConfig(wingspan_m=10.91, dt_s=0.005, severity="light"), 11)
    sigma_u = scales(1.33, "dryden", "light").sigma_u_mps
    v, worst = 2.0, 0.0
    for _ in range(40_000):
        gust = gen.step(1.33, v)
        v = abs(2.0 + gust[0])
        worst = max(worst, *map(abs, gust[:3]))
    assert 1.4 < sigma_u < 1.6 and worst < 6.0 * sigma_u
    gen._x[:] = math.inf  # what a blown-up filter would hold
    with np.errstate(invalid="ignore"):  # inf·0 in the output matrix: the NaN the step then sees
        gust = gen.step(1.33, 30.0)
    assert all(map(math.isfinite, gust)) and gen.restarts == 1
