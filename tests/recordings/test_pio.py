"""``flightloop log pio``: pilot-induced oscillations found in recorded flights (recordings/pio.py).

Every log is a real flight recorded by the real recorder (``fly --fast --record``, 100 Hz): the crossover
pilot holding the F-16's pitch at its rule's gain and at three times it (a high-gain pilot: the loop
diverges into a rate-limited, full-deflection oscillation), its roll at four times it, its pitch with
0.15 s of added control delay, and holding the Navion's pitch in severe turbulence (the oscillation a
disturbance leaves, which only the loop test tells from a PIO) and with its short period's damping cut
to 0.3. The pilot's gain is held at the trim's (``adapt_to_speed = false``), as an evaluation sets it:
adapted to the speed, the delayed run's oscillation bled the speed from 172 to 92 m/s over 30 s (to
137 at the fixed gain) and the pilot's gain rose with it (the F-16's pitch element has 0.46 times its
trim's gain at 0.7 times its speed): its category I PIO grew into a rate-limited category II (θ ±21.5°,
α 27° from its trim).
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from recordings import pio
from simulator.actuators import Actuator
from tests.helpers import FLIGHTLOOP, free_port


def _fly(
    directory: Path,
    name: str,
    aircraft: str,
    gain: float,
    task: str = "pitch-hold",
    duration_s: float = 30.0,
    extra: tuple[str, ...] = (),
) -> Path:
    """The crossover pilot at ``gain`` times its rule's gain at the trim flying ``task`` (a 3° step at 2 s),
    recorded."""
    script, log = directory / f"{name}.toml", directory / f"{name}.mcap"
    wings_level = "wings_level = true\n" if task == "pitch-hold" else ""
    script.write_text(
        f'[pilot]\nmodel = "crossover"\ntask = "{task}"\ntarget_deg = 3.0\nat_s = 2.0\n{wings_level}'
        f"gain = {gain}\nadapt_to_speed = false\n"
    )
    command = [
        *FLIGHTLOOP, "fly", "--headless", "--fast", "--aircraft", aircraft, "--rate", "100", "--duration",
        str(duration_s), "--pilot", str(script), "--record", str(log), "--run", "pio", "--bus",
        f"tcp/127.0.0.1:{free_port()}", *extra,
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return log


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    directory = tmp_path_factory.mktemp("pio")
    turbulence = ("--turbulence", "severe", "--seed", "7")
    return {
        "f16": _fly(directory, "f16", "f16", 1.0),
        "f16 high gain": _fly(directory, "f16-high-gain", "f16", 3.0),
        "navion turbulence": _fly(
            directory, "navion-turbulence", "navion", 1.0, duration_s=40.0, extra=turbulence
        ),
        "f16 roll high gain": _fly(directory, "f16-roll-high-gain", "f16", 4.0, task="bank-hold"),
        "f16 delayed": _fly(directory, "f16-delayed", "f16", 1.0, extra=("--control-delay", "0.15")),
        "navion degraded": _fly(
            directory, "navion-degraded", "navion", 1.0, extra=("--sp-damping-scale", "0.3")
        ),
    }


def test_a_high_gain_pilot_on_the_f16_is_a_category_two_pio(logs) -> None:
    """At 3× its gain the crossover pilot's loop diverges: measured 3.06 rad/s, θ ±7.6° (the window's
    line) 174° behind the elevator command, sustained from 4 s for 22 s, the elevator rate limited 57 %
    of the time; α goes 24.7° from its trim, so the time-history tests decide alone."""
    result = pio.find_pio(logs["f16 high gain"], "pitch", 2.0)
    print(pio.text(result))
    d = result.detection
    assert d.category == "II" and 0.1 < d.rate_limited_share < 1.0
    assert 1.5 < d.frequency_rad_s < 3.5 and d.amplitude > math.radians(5.0)
    assert abs(abs(d.phase_deg) - 180.0) < 40.0 and d.sustained_s > 15.0 and d.start_s >= 2.0
    assert not result.loop_test and result.alpha_excursion_deg > pio.ALPHA_LINEAR_DEG
    assert result.rate_limit_radps == pytest.approx(math.radians(60.0))


def test_a_high_gain_pilot_holding_bank_on_the_f16_is_a_category_two_pio_by_the_loop_test(logs) -> None:
    """At 4× its gain on the roll axis the loop diverges too, the ailerons rate limited (80°/s), but α
    hardly moves, so the loop test applies: the linear φ/δa puts the loop at neutral stability there.
    Measured 3.42 rad/s, φ ±62°, 179° behind the aileron command, from 2 s, rate limited 53 % of it (the
    pilot takes the F-16's roll, a gain slope of 1.6, as K/s with McRuer's lead: at 3× its gain no PIO;
    synthetic.crossover_class)."""
    result = pio.find_pio(logs["f16 roll high gain"], "roll", 2.0)
    print(pio.text(result))
    d = result.detection
    assert result.loop_test and result.alpha_excursion_deg < 5.0
    assert d.category == "II" and 2.0 < d.frequency_rad_s < 4.0 and d.sustained_s > 10.0
    assert "loop test passed" in pio.text(result)


def test_an_added_time_delay_drives_the_same_pilot_into_a_category_one_pio(logs) -> None:
    """The F-16 degraded by 0.15 s of added delay on the pilot's controls (``--control-delay``), the
    pilot adjusted to the aircraft without it: its loop (28° of phase margin by the crossover law on
    K/s, at 4 rad/s) loses 27° at 3.1 rad/s and oscillates, θ ±7.5° at 3.14 rad/s from 8 s to the end
    (20 s), 174° behind the pilot's stick (which the log's elevator follows 0.15 s later: RunInfo's
    delay), no rate limiting, and the loop test confirms it. The same run without the delay: no PIO
    (below)."""
    result = pio.find_pio(logs["f16 delayed"], "pitch", 2.0)
    print(pio.text(result))
    d = result.detection
    assert d.category == "I" and result.loop_test
    assert 2.5 < d.frequency_rad_s < 4.0 and d.sustained_s > 15.0 and d.amplitude > math.radians(2.0)
    assert d.rate_limited_share < 0.1


def test_the_loop_test_finds_the_pio_of_a_pilot_with_lag(logs) -> None:
    """The Navion with its short period's damping cut to 0.3 (``--sp-damping-scale``), the crossover
    pilot at its own gain: the loop oscillates with θ 139° behind the pilot's stick (its delay and
    neuromuscular lag outweigh its lead at 3.6 rad/s: not a synchronous pilot). The time-history tests
    alone, at their ±40° about 180°, do not find it; with the loop test, which need not assume a
    synchronous pilot (±60°), the default finds it from 2 s (measured 3.61 rad/s, ±10.6°, 28 s, every
    window loop-tested: α within 14.0° of its trim); a tolerance asked for applies to both. (The F-16
    at 1.3× its gain was this case while a wrapped phase gave its pilot a 0.66 s delay; its pilot now
    keeps 5.9 dB of gain margin.)"""
    result = pio.find_pio(logs["navion degraded"], "pitch", 2.0)
    narrow = pio.find_pio(logs["navion degraded"], "pitch", 2.0, phase_tolerance_deg=40.0)
    print(pio.text(result), pio.text(narrow), sep="\n")
    d = result.detection
    assert d.loop_test_share == 1.0 and d.category == "I" and d.start_s < 5.0 and abs(d.phase_deg) < 140.0
    assert not result.oscillation.detected or result.oscillation.start_s > d.start_s + 5.0
    assert not narrow.detection.detected or narrow.detection.start_s > d.start_s + 5.0


def test_the_same_pilot_at_its_own_gain_flies_no_pio(logs) -> None:
    result = pio.find_pio(logs["f16"], "pitch", 2.0)
    assert not result.detection.detected and not result.oscillation.detected
    assert result.loop_test and result.alpha_excursion_deg < 5.0


def test_a_disturbance_rejected_passes_the_time_history_tests_but_not_the_loop_test(logs) -> None:
    """Severe turbulence on the Navion, the crossover pilot holding pitch: at a 0.5° threshold the
    attitude's oscillation near the loop's crossover (measured 3.89 rad/s, ±0.9°, 152° behind the stick)
    passes the time-history tests; α stays within 9.2° of its trim, the loop test applies, and the loop is
    not at neutral stability there: no PIO. Its surfaces have no rate limit."""
    result = pio.find_pio(logs["navion turbulence"], "pitch", 5.0, amplitude_threshold_deg=0.5)
    print(pio.text(result))
    assert result.loop_test and not result.detection.detected
    assert result.oscillation.category == "I" and 2.0 < result.oscillation.frequency_rad_s < 6.0
    assert math.isinf(result.rate_limit_radps)
    assert "not the loop test" in pio.text(result)


def test_the_command_prints_text_and_json_and_names_bad_input(logs, tmp_path: Path) -> None:
    log = str(logs["f16 high gain"])
    text = subprocess.run([*FLIGHTLOOP, "log", "pio", log, "--from", "2"], capture_output=True, text=True)
    assert text.returncode == 0, text.stderr
    assert "PIO category II" in text.stdout and "time-history tests alone" in text.stdout
    out = subprocess.run([*FLIGHTLOOP, "log", "pio", log, "--json"], capture_output=True, text=True)
    data = json.loads(out.stdout)
    assert data["pio"]["category"] == "II" and data["loop_test"] is False
    assert data["rate_limit_radps"] == pytest.approx(math.radians(60.0))
    cases = [
        (["--axis", "yaw"], "axis 'yaw': choose from pitch, roll"),
        (["--from", "25"], "shorter than the 8 s a PIO needs"),
        (["--from", "-5"], "is not within the log (0.00-30.00 s)"),
        (["--to", "30.01"], "the window 0-30.01 s is not within the log (0.00-30.00 s)"),
        (["--amplitude", "0"], "amplitude threshold must be a positive number"),
        (["--phase-tolerance", "120"], "phase tolerance must be a number of degrees in (0, 90]"),
    ]
    for args, message in cases:
        bad = subprocess.run([*FLIGHTLOOP, "log", "pio", log, *args], capture_output=True, text=True)
        assert bad.returncode == 2 and message in bad.stderr and bad.stderr.count("\n") == 1, bad.stderr
    missing = subprocess.run(
        [*FLIGHTLOOP, "log", "pio", str(tmp_path / "none.mcap")], capture_output=True, text=True
    )
    assert missing.returncode == 2 and "no such recording" in missing.stderr


def test_the_window_may_end_at_the_end_of_the_log(logs) -> None:
    """``log info`` says the 30 s flight is 0.000 .. 30.000 s (its last message, the run's end, is a tick
    after its last State): a window to 30 s is searched, up to the last State, as one to 29.998 s."""
    log = str(logs["f16"])
    info = subprocess.run([*FLIGHTLOOP, "log", "info", log], capture_output=True, text=True)
    assert "sim time 0.000 .. 30.000 s" in info.stdout, info.stdout
    done = subprocess.run(
        [*FLIGHTLOOP, "log", "pio", log, "--to", "30", "--json"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    to_end = json.loads(done.stdout)
    assert to_end["window_s"] == [0.0, 30.0] and not to_end["pio"]["detected"]
    last_state = pio.find_pio(logs["f16"], "pitch", 0.0, 29.998)
    assert to_end["alpha_excursion_deg"] == pytest.approx(last_state.alpha_excursion_deg, rel=1e-9)


def test_a_take_off_is_searched_where_it_flew(tmp_path: Path) -> None:
    """The C172 taking off (``c172-takeoff``, its RunInfo trimmed at rest on the runway: 0 m/s, which
    ``log pio`` linearised at and failed on): the loop test's aircraft is linearised at the window's
    flight condition in the air, the ground roll left to the time-history tests; a window on the
    ground throughout has no flight condition, one line (measured: lift-off at 21.2 s)."""
    log = tmp_path / "take-off.mcap"
    command = [
        *FLIGHTLOOP, "run", "c172-takeoff", "--pilot", "take-off", "--fast", "--duration", "60", "--record",
        str(log), "--bus", f"tcp/127.0.0.1:{free_port()}",
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    whole = pio.find_pio(log)
    print(pio.text(whole))
    altitude_m, tas_mps = whole.flight_condition
    assert 15.0 < whole.on_ground_s < 30.0 and not whole.loop_test
    assert 20.0 < tas_mps < 40.0 and 5.0 < altitude_m < 100.0
    assert "on the ground for" in pio.text(whole)
    climb = subprocess.run(
        [*FLIGHTLOOP, "log", "pio", str(log), "--from", "35", "--to", "59.9", "--json"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert climb.returncode == 0, climb.stderr
    data = json.loads(climb.stdout)
    assert data["on_ground_s"] == 0.0 and data["loop_test"] is True and not data["pio"]["detected"]
    assert data["flight_condition"]["tas_mps"] > 25.0 and data["flight_condition"]["altitude_m"] > 20.0
    ground = subprocess.run(
        [*FLIGHTLOOP, "log", "pio", str(log), "--to", "20"], capture_output=True, text=True
    )
    assert ground.returncode == 2 and ground.stderr.count("\n") == 1, ground.stderr
    assert (
        "the aircraft is on the ground throughout the window 0-20 s (it leaves the ground at" in ground.stderr
    )


def test_the_surface_is_the_actuators_rate_limited_response() -> None:
    """A 0.3 rad step into a first-order actuator (τ 0.05 s, 1 rad/s): the surface ramps at the rate
    limit, flagged, until (c − δ)/τ falls below it (δ = 0.25 rad at 0.25 s), then closes exponentially,
    no longer flagged; no actuator: the command itself, never limited."""
    actuator = Actuator(max_rad=0.4, rate_max_radps=1.0, order=1, time_constant_s=0.05)
    dt = 0.01
    commands = np.r_[0.0, np.full(99, 0.3)]
    position, limited = pio.surface_history(actuator, commands, dt)
    t = np.arange(100) * dt
    ramp = (t > 0.0) & (t <= 0.24)
    np.testing.assert_allclose(position[ramp], t[ramp] - dt, atol=1e-9)  # 1 rad/s from the step's tick
    assert limited[1:25].all() and not limited[28:].any()
    assert position[-1] == pytest.approx(0.3, abs=1e-6)
    same, never = pio.surface_history(None, commands, dt)
    np.testing.assert_array_equal(same, commands)
    assert not never.any()


def test_a_log_without_states_is_one_line(tmp_path: Path) -> None:
    """A log holding only a RunInfo: ``log pio`` and ``log identify`` name the missing topic (exit 2)."""
    from recordings.recorder import McapRecorder
    from simulator import bus
    from simulator.messages import RunInfo, encode

    path = tmp_path / "no-states.mcap"
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, "empty")
        info = RunInfo(
            t_ns=0, seq=0, aircraft="navion", rate_hz=100.0, dt_ns=10_000_000, mode="fast", seed=0,
            version="test", start_wall_ns=0, trim_altitude_m=1000.0, trim_tas_mps=50.0,
        )  # fmt: skip
        recorder.write(bus.key("empty", "run"), encode(info), 1)
        recorder.close()
    for command in (["pio"], ["identify", "--script", "pitch-tracking"]):
        done = subprocess.run(
            [*FLIGHTLOOP, "log", command[0], str(path), *command[1:]], capture_output=True, text=True
        )
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert "has no topic 'state'; it has run" in done.stderr
