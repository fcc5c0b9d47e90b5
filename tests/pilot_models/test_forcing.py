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
