"""Sum-of-sines forcing: whole periods in T, shaped amplitudes, determinism from the seed, errors."""

import numpy as np
import pytest

from pilot_models import forcing


def test_each_sine_completes_whole_periods_and_lands_in_its_bin() -> None:
    f = forcing.disturbance_forcing(seed=4)
    n = 8192
    t = np.arange(n) * (forcing.MEASUREMENT_TIME_S / n)
    x = f(t)
    np.testing.assert_allclose(f(t + forcing.MEASUREMENT_TIME_S), x, atol=1e-9)
    spectrum = np.abs(np.fft.rfft(x)) * 2 / n
    np.testing.assert_allclose(spectrum[list(f.multiples)], f.amplitudes, rtol=1e-9)
    others = np.delete(spectrum, list(f.multiples))
    assert others.max() < 1e-9 * f.amplitudes.max()


def test_amplitudes_follow_the_shaping_filter_and_the_std() -> None:
    f = forcing.target_forcing(seed=1, std=0.3)
    shape = forcing.shaping_gain(f.omega_rad_s)
    np.testing.assert_allclose(f.amplitudes / f.amplitudes[0], shape / shape[0], rtol=1e-12)
    t = np.arange(8192) * 0.01
    assert np.std(f(t)) == pytest.approx(0.3, rel=1e-9)
    # |(1+0.1jω)²/(1+0.8jω)²| by hand at ω = 1 rad/s: (1.01)/(1.64)
    assert forcing.shaping_gain(np.array([1.0]))[0] == pytest.approx(1.01 / 1.64, rel=1e-12)


def test_same_seed_same_signal_and_low_crest_factor() -> None:
    a, b, c = (forcing.disturbance_forcing(seed=s) for s in (7, 7, 8))
    np.testing.assert_array_equal(a.phases_rad, b.phases_rad)
    assert not np.array_equal(a.phases_rad, c.phases_rad)
    single_draw = forcing.sum_of_sines(forcing.DISTURBANCE_MULTIPLES, seed=7, phase_trials=1)
    assert a.crest_factor() <= single_draw.crest_factor()
    assert a.crest_factor() < 2.5


@pytest.mark.parametrize("multiples", [(), (3, 3), (0, 4), (2.5, 4)])
def test_bad_multiples_are_named(multiples: tuple) -> None:
    with pytest.raises(ValueError, match="multiples"):
        forcing.sum_of_sines(multiples, seed=0)


def test_rectangular_forcing_is_flat_to_its_bandwidth_with_a_shelf_above() -> None:
    """McRuer-style forcing: ten sines evenly spaced up to ωi at equal amplitude, the shelf's six at a
    tenth of it up to 15 rad/s, each in its own bin; the std as asked; the same seed the same phases;
    ``repeats`` the same signal over that many measurement times."""
    f = forcing.rectangular_forcing(seed=3, std=0.5, bandwidth_rad_s=2.5)
    w = f.omega_rad_s
    band = w <= 2.5
    assert band.sum() == 10 and (~band).sum() == 6
    assert w[band].max() == pytest.approx(2.5, abs=2 * np.pi / forcing.MEASUREMENT_TIME_S)
    assert w.max() == pytest.approx(forcing.SHELF_TOP_RAD_S, rel=0.01)
    np.testing.assert_allclose(np.diff(w[band]), 2.5 / 10, atol=2 * np.pi / forcing.MEASUREMENT_TIME_S)
    np.testing.assert_allclose(f.amplitudes[~band] / f.amplitudes[0], forcing.SHELF_RATIO, rtol=1e-12)
    np.testing.assert_allclose(f.amplitudes[band], f.amplitudes[0], rtol=1e-12)
    t = np.arange(8192) * 0.01
    assert np.std(f(t)) == pytest.approx(0.5, rel=1e-9)
    spectrum = np.abs(np.fft.rfft(f(t))) * 2 / t.size
    np.testing.assert_allclose(spectrum[list(f.multiples)], f.amplitudes, rtol=1e-9)
    plain = forcing.rectangular_forcing(seed=3, bandwidth_rad_s=2.5, shelf=0.0)
    assert plain.omega_rad_s.max() <= 2.5 and len(plain.multiples) == 10
    four = forcing.rectangular_forcing(seed=3, std=0.5, bandwidth_rad_s=2.5, repeats=4)
    np.testing.assert_allclose(four(t + 2 * forcing.MEASUREMENT_TIME_S), f(t), rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="do not fit"):
        forcing.rectangular_multiples(0.5)  # six bins below 0.5 rad/s over 81.92 s


@pytest.mark.parametrize("shelf", [0.0, 0.1])
def test_rectangular_forcing_model_has_the_rectangular_spectrum(shelf: float) -> None:
    """The learnt model of it: |H| ≈ 1 in the band, −3 dB at ωi, then the shelf's level (or nothing)
    out to 15 rad/s; stable and minimum phase."""
    num, den = forcing.rectangular_forcing_model(2.5, shelf)
    assert np.all(np.roots(den).real < 0) and np.all(np.roots(num).real < 0)
    assert len(num) < len(den)
    w = np.array([0.2, 1.5, 2.5, 5.0, 8.0, 15.0, 60.0])
    gain = np.abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))
    np.testing.assert_allclose(gain[:2], 1.0, atol=0.01)
    assert gain[2] == pytest.approx(np.sqrt(0.5 + shelf**2 / 2), rel=0.01)
    np.testing.assert_allclose(gain[3:5], shelf, atol=0.01)
    assert gain[5] == pytest.approx(shelf / np.sqrt(2), abs=0.002)
    assert gain[6] < 0.01
