"""``flightloop hq`` as a real process on the library aircraft, a degraded Navion, the charts, the errors;
and the short-period damping change it offers, in process."""

from __future__ import annotations

import json
import subprocess
import xml.dom.minidom
from pathlib import Path

import numpy as np
import pytest
import zenoh

from pilot_models.handling_qualities import detect_pio
from simulator.aircraft import load_aircraft
from simulator.hq_command import responses, scale_short_period_damping, short_term_pitch
from simulator.linearise import linearise
from simulator.modes import mode, modes
from simulator.trim import FlightCondition, trim
from tests.helpers import FLIGHTLOOP
from tests.simulator.test_synthetic_pilot import fly_script, pitch_hold


def flightloop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*FLIGHTLOOP, *args], capture_output=True, text=True, timeout=120)


def hq_json(*args: str) -> dict:
    result = flightloop("hq", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def _phase_deg(num: list[float], den: list[float], omega: float, delay_s: float = 0.0) -> float:
    s = 1j * omega
    return float(np.degrees(np.angle(np.polyval(num, s) / np.polyval(den, s))) - np.degrees(omega * delay_s))


@pytest.fixture(scope="module")
def charts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("f16_charts")


@pytest.fixture(scope="module")
def library(charts: Path) -> dict[str, dict]:
    return {
        "navion": hq_json("navion"),
        "c172": hq_json("c172"),
        "f16": hq_json("f16", "--plot", str(charts)),
    }


def test_every_library_aircraft_gets_every_criterion_with_units(library: dict[str, dict]) -> None:
    for key, out in library.items():
        assert out["aircraft"] == key
        ns, bw, sg = out["neal_smith"], out["bandwidth_pitch"], out["smith_geddes"]
        assert ns["compensation"]["unit"] == "deg" and ns["resonant_peak"]["unit"] == "dB"
        assert ns["droop"]["value"] == pytest.approx(3.0, abs=1e-2)  # the pilot uses the 3 dB allowed
        assert bw["bandwidth"]["unit"] == "rad/s" and bw["phase_delay"]["unit"] == "s"
        assert sg["phase"]["unit"] == "deg" and sg["slope"]["unit"] == "dB/octave"
        for criterion in (ns, bw, sg):
            assert criterion["level"] in (1, 2, 3)
            expected = {1: (1.0, 3.5), 2: (3.5, 6.5), 3: (6.5, 9.0)}[criterion["level"]]
            assert (criterion["cooper_harper"]["min"], criterion["cooper_harper"]["max"]) == expected
        assert out["worst_level"] == max(ns["level"], bw["level"], sg["level"])
        assert out["bandwidth_roll"]["level"] is None and out["bandwidth_roll"]["bandwidth"]["value"] > 0
        # the bandwidth meets its definition on the printed response: −135° there (phase-limited, no delay)
        pitch = out["pitch_response"]
        assert bw["limited_by"] == "phase"
        phase = _phase_deg(pitch["num"], pitch["den"], bw["bandwidth"]["value"])
        assert phase == pytest.approx(-135.0, abs=0.05)
        # Smith–Geddes frequency from the slope: ωc = 6 + 0.24 S
        assert sg["criterion_frequency"]["value"] == pytest.approx(6 + 0.24 * sg["slope"]["value"])


def test_the_short_period_analysed_is_the_aircraft_s(library: dict[str, dict]) -> None:
    """The constant-speed set's short period against the full model's (simulator.modes): within 10 %
    in frequency and 0.05 in damping (the speed coupling left out moves it a little on these aircraft)."""
    for key, out in library.items():
        model = load_aircraft(key)
        result = trim(model, FlightCondition(altitude_m=model.trim_altitude_m, tas_mps=model.trim_tas_mps))
        full = mode(modes(linearise(model, result, "stability")), "short period")
        assert out["short_period"]["natural_frequency"]["value"] == pytest.approx(
            full.natural_frequency_radps, rel=0.10
        )
        assert out["short_period"]["damping_ratio"]["value"] == pytest.approx(full.damping_ratio, abs=0.05)


def test_a_degraded_navion_moves_to_a_worse_level(library: dict[str, dict], tmp_path: Path) -> None:
    """0.15 s of added delay and the short-period damping from 0.67 to 0.25 (the issue's degraded case)."""
    good = library["navion"]
    bad = hq_json("navion", "--added-delay", "0.15", "--sp-damping-scale", "0.37", "--plot", str(tmp_path))
    assert bad["short_period"]["damping_ratio"]["value"] == pytest.approx(
        0.37 * good["short_period"]["damping_ratio"]["value"], rel=1e-6
    )
    assert bad["worst_level"] > good["worst_level"]
    assert bad["bandwidth_pitch"]["level"] > good["bandwidth_pitch"]["level"]
    assert bad["smith_geddes"]["level"] > good["smith_geddes"]["level"]
    assert (bad["neal_smith"]["level"] or 3) > good["neal_smith"]["level"]
    # τp of a response rolling off at −180° with a pure delay added is about that delay
    assert bad["bandwidth_pitch"]["phase_delay"]["value"] == pytest.approx(0.15, abs=0.03)
    assert good["bandwidth_pitch"]["phase_delay"]["value"] < 0.01
    assert sorted(Path(p).name for p in bad["plots"]) == [
        "bandwidth.svg",
        "neal_smith.svg",
        "smith_geddes.svg",
    ]


def test_charts_are_svg_with_the_boundaries_and_the_aircraft_point(
    library: dict[str, dict], charts: Path
) -> None:
    result = flightloop("hq", "c172")
    assert result.returncode == 0, result.stderr
    assert "Neal–Smith" in result.stdout and "Worst Level" in result.stdout
    out = library["f16"]
    expected = {
        "neal_smith": (
            out["neal_smith"]["compensation"]["value"],
            out["neal_smith"]["resonant_peak"]["value"],
        ),
        "bandwidth": (
            out["bandwidth_pitch"]["bandwidth"]["value"],
            out["bandwidth_pitch"]["phase_delay"]["value"],
        ),
        "smith_geddes": (
            out["smith_geddes"]["phase"]["value"],
            out["smith_geddes"]["average_cooper_harper"]["value"],
        ),
    }
    for name, (x, y) in expected.items():
        svg = xml.dom.minidom.parse(str(charts / f"{name}.svg"))
        points = [c for c in svg.getElementsByTagName("circle") if c.getAttribute("class") == "point"]
        assert len(points) == 1, name
        assert float(points[0].getAttribute("data-x")) == pytest.approx(x, rel=1e-5)
        assert float(points[0].getAttribute("data-y")) == pytest.approx(y, rel=1e-5)
        assert "f16" in points[0].getElementsByTagName("title")[0].firstChild.data
        boundaries = [
            p for p in svg.getElementsByTagName("polyline") if p.getAttribute("class") == "boundary"
        ]
        assert len(boundaries) >= 2, name


def test_short_period_damping_scale_keeps_the_frequency_and_the_other_roots() -> None:
    model = load_aircraft("navion")
    result = trim(model, FlightCondition(altitude_m=model.trim_altitude_m, tas_mps=model.trim_tas_mps))
    short = short_term_pitch(linearise(model, result, "stability"))
    scaled, sp = scale_short_period_damping(short, 0.5)
    before = sorted(np.linalg.eigvals(short.a), key=abs)
    after = sorted(np.linalg.eigvals(scaled.a), key=abs)
    assert after[0] == pytest.approx(before[0], abs=1e-9)  # θ's integrator stays
    assert abs(after[-1]) == pytest.approx(abs(before[-1]), rel=1e-9)
    assert -after[-1].real / abs(after[-1]) == pytest.approx(
        0.5 * -before[-1].real / abs(before[-1]), rel=1e-9
    )
    assert sp == pytest.approx(max(after, key=lambda v: v.imag))
    assert np.isrealobj(scaled.a)


def test_bad_input_is_one_line_and_exit_code_2() -> None:
    cases = [
        (["navion", "--sp-damping-scale", "3"], "keep it inside"),
        (["navion", "--added-delay", "-0.1"], "must be a finite number ≥ 0"),
        (["navion", "--ns-bandwidth", "0"], "must be a finite number > 0"),
        (["concorde"], "concorde"),
    ]
    for args, text in cases:
        result = flightloop("hq", *args)
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.count("\n") == 1 and text in result.stderr, result.stderr


def test_no_pio_on_a_real_flight_in_severe_turbulence(tmp_path: Path, session: zenoh.Session) -> None:
    """The crossover pilot holding 5° of pitch on the Navion in severe turbulence (the sim, 100 Hz, 40 s).
    θ wanders by about 0.8° (RMS) inside the loop's band lagging the stick by more than 140° (measured: at
    1.06 rad/s, 159° behind; at the loop's crossover, 3.9 rad/s, ≈ 150° behind while the crossover model
    there had 7 ms of delay and no lead): with the amplitude threshold at 0.5° the detector without the
    aircraft calls it a PIO; given the Navion's short-term θ/δ from ``flightloop hq``'s responses it sees
    the loop's phase there and does not."""
    states = fly_script(tmp_path, session, "navion", pitch_hold(True), duration_s=40.0, rate_hz=100,
                        turbulence="severe", seed=7)  # fmt: skip
    t = np.array([s.t_ns for s in states]) * 1e-9
    keep = t > 5.0
    stick = -np.array([s.controls.elevator_rad for s in states])[keep]  # pitch command = −δe
    theta = np.array([s.euler_rad[1] for s in states])[keep]
    model = load_aircraft("navion")
    result = trim(model, FlightCondition(altitude_m=model.trim_altitude_m, tas_mps=model.trim_tas_mps))
    pitch = responses(linearise(model, result, "stability")).pitch
    threshold = np.radians(0.5)
    blind = detect_pio(0.01, stick, theta, amplitude_threshold=threshold)
    assert blind.detected and 0.5 < blind.frequency_rad_s < 6.0
    assert not detect_pio(0.01, stick, theta, amplitude_threshold=threshold, aircraft=pitch).detected
