"""``flightloop log identify``: the pilot of a recorded tracking run, synthetic or human, identified from
the MCAP log and the run's pilot script (recordings/identify.py).

Both runs are real flights recorded by the real recorder: the crossover-model pilot holding the Navion's
pitch against a sum-of-sines disturbance on the stick (fast, 100 Hz), and a "human" on the bus: this
test process, subscribed to the States, answering each with a stick of K·(θ0 − θ) on the pilot topic
while the script's disturbance-only forcing is added to it by the sim (real time, 20.48 s window).
"""

from __future__ import annotations

import json
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
import zenoh

from pilot_models import forcing
from recordings import identify
from simulator import bus, cli, messages
from tests.helpers import FLIGHTLOOP, free_port

RATE_HZ = 100


def _script(
    fd: forcing.SumOfSines, at_s: float, duration_s: float, pilot: str = "", axis: str = "pitch"
) -> str:
    return (
        f'[[input]]\naxis = "stick_{axis}"\nshape = "sum-of-sines"\ndisturbance = true\namplitude = 1.0\n'
        f"at_s = {at_s}\nduration_s = {duration_s}\n"
        f"omegas_rad_s = {fd.omega_rad_s.tolist()}\namplitudes = {fd.amplitudes.tolist()}\n"
        f"phases_rad = {fd.phases_rad.tolist()}\n" + pilot
    )


def _fly(tmp_path: Path, endpoint: str, script: str, duration_s: float, *extra: str) -> tuple[Path, Path]:
    path, log = tmp_path / "tracking.toml", tmp_path / "tracking.mcap"
    path.write_text(script)
    command = [
        *FLIGHTLOOP, "fly", "--headless", "--aircraft", "navion", "--rate", str(RATE_HZ), "--duration",
        str(duration_s), "--pilot", str(path), "--record", str(log), "--bus", endpoint, "--run", "tracking",
        *extra,
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return path, log


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    fd = forcing.disturbance_forcing(seed=1, std=0.03)
    pilot = '\n[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\ntarget_deg = 0.0\n'
    script = _script(fd, 1.0, 95.0, pilot)
    return _fly(tmp_path_factory.mktemp("synthetic"), f"tcp/127.0.0.1:{free_port()}", script, 88.5, "--fast")


def test_the_crossover_pilot_identified_from_its_log_meets_the_crossover_law(synthetic_run) -> None:
    """As the in-memory identification of the same task (test_synthetic_pilot: 3.99 rad/s, τe 0.281 s):
    the Navion's θ/stick is K/s-like near crossover, so K/s's ranges, 3.5–5 rad/s and 0.2–0.35 s."""
    script, log = synthetic_run
    result = identify.identify_log(log, str(script), "pitch", run_in_s=2.0)
    print(identify.table(result))
    assert result.aircraft == "navion" and result.window_s == pytest.approx((3.0, 84.92))
    assert 3.5 <= result.crossover.omega_c_rad_s <= 5.0
    assert 0.2 <= result.crossover.tau_e_s <= 0.35
    assert len(result.identification.pilot.omega_rad_s) == len(forcing.DISTURBANCE_MULTIPLES)


def test_a_bank_holding_pilot_is_identified_on_the_roll_axis(tmp_path: Path, endpoint: str) -> None:
    """The same on the roll axis (aileron, φ): the Navion's φ/stick is K/s-like near crossover too
    (measured 4.00 rad/s, PM 21.1°, τe 0.278 s; the multimodal pilot 4.04 rad/s and 0.314 s)."""
    fd = forcing.disturbance_forcing(seed=2, std=0.03)
    pilot = '\n[pilot]\nmodel = "crossover"\ntask = "bank-hold"\ntarget_deg = 0.0\n'
    script, log = _fly(tmp_path, endpoint, _script(fd, 1.0, 95.0, pilot, "roll"), 88.5, "--fast")
    result = identify.identify_log(log, str(script), "roll", run_in_s=2.0)
    print(identify.table(result))
    assert 3.5 <= result.crossover.omega_c_rad_s <= 5.0
    assert 0.2 <= result.crossover.tau_e_s <= 0.35


def test_the_command_prints_json_and_names_bad_input(synthetic_run, tmp_path: Path, capsys) -> None:
    script, log = synthetic_run
    args = ["log", "identify", str(log), "--script", str(script), "--run-in", "2", "--json"]
    assert cli.main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["aircraft"] == "navion" and 3.5 <= out["crossover_rad_s"] <= 5.0
    assert len(out["pilot"]["re"]) == len(out["omega_rad_s"]) == 10
    no_forcing = tmp_path / "no-forcing.toml"
    no_forcing.write_text('[[input]]\naxis = "stick_pitch"\nshape = "doublet"\namplitude = 0.1\n')
    cases = [
        (["--script", str(no_forcing)], "needs one sum-of-sines input on stick_pitch, has 0"),
        (["--script", str(script), "--measurement-time", "80"], "is not a whole multiple of 2π/80 s"),
        (["--script", str(script), "--run-in", "20"], "the forcing lasts 95 s from 1 s"),
        (["--script", str(script), "--run-in", "10"], "the window 11-92.92 s is not all in the log"),
        (["--script", str(script), "--axis", "yaw"], "axis 'yaw': choose from pitch, roll"),
    ]
    for extra, message in cases:
        assert cli.main(["log", "identify", str(log), *extra]) == 2
        assert message in capsys.readouterr().err
    # a window ending where the run ended (1 + 5.58 + 81.92 = 88.5 s): its last sample is a step before
    assert cli.main(["log", "identify", str(log), "--script", str(script), "--run-in", "5.58"]) == 0
    assert "crossover" in capsys.readouterr().out


def test_a_human_on_the_bus_is_identified_with_the_disturbance_added_to_its_stick(
    tmp_path: Path, endpoint: str, session: zenoh.Session
) -> None:
    """The script has only the disturbance, so the sim flies the bus input whenever there is one and adds
    the forcing to it. The "human" is a pure gain K on the pitch error, answering each State it gets;
    identified from the log, |Hp| is K at every line and its phase the small lag of the bus round trip
    and the one tick the sim waits (6-9 ms measured). At the top line (11.4 rad/s) |Hp| came out 4.6 % and
    5.2 % low (the second with another test suite running beside it): where the bus drops a State, the
    sim holds the "human"'s last stick one tick longer."""
    gain = 0.5
    fd = forcing.sum_of_sines((2, 5, 11, 23, 37), seed=3, std=0.03, measurement_time_s=20.48)
    reference: list[float] = []
    publisher = session.declare_publisher(bus.key("tracking", "pilot"))
    seq = [0]
    lock = threading.Lock()

    def on_state(sample: zenoh.Sample) -> None:
        state = messages.decode(sample.payload.to_bytes(), messages.State)
        with lock:
            if not reference:
                reference.append(state.euler_rad[1])
            seq[0] += 1
            stick = gain * (reference[0] - state.euler_rad[1])
            message = messages.PilotInput(t_ns=state.t_ns, seq=seq[0], stick_pitch=stick, source="test human")
            publisher.put(messages.encode(message))

    subscriber = session.declare_subscriber(bus.key("tracking", "state"), on_state)
    try:
        script, log = _fly(tmp_path, endpoint, _script(fd, 1.0, 30.0), 24.0)
    finally:
        subscriber.undeclare()
        publisher.undeclare()
    result = identify.identify_log(log, str(script), "pitch", run_in_s=2.0, measurement_time_s=20.48)
    print(identify.table(result))
    hp = result.identification.pilot
    np.testing.assert_allclose(np.abs(hp.values), gain, rtol=0.1)  # measured 0.01-5 % off (top line)
    lag_s = -np.angle(hp.values) / hp.omega_rad_s
    assert np.all(lag_s > 0.0) and np.all(lag_s < 0.1)


def test_a_run_nobody_flew_is_refused(tmp_path: Path, endpoint: str) -> None:
    """The tracking script flown with no pilot on the bus: the stick is the forcing alone."""
    fd = forcing.sum_of_sines((2, 5, 11), seed=3, std=0.03, measurement_time_s=5.12)
    script, log = _fly(tmp_path, endpoint, _script(fd, 0.5, 8.0), 7.0, "--fast")
    with pytest.raises(ValueError, match=r"no pilot flew in the window 1-6\.12 s"):
        identify.identify_log(log, str(script), run_in_s=0.5, measurement_time_s=5.12)


def test_a_log_whose_control_does_not_respond_to_the_forcing_is_refused(
    tmp_path: Path, endpoint: str
) -> None:
    """Two runs without the forcing, identified with ``pitch-tracking``: the Navion's turn scenario, its
    autopilot holding the elevator still (the element input constant: identified, |Hp| came out 277 dB,
    |Hol| inf with a divide-by-zero warning, exit 0, and ``-Infinity`` in the JSON), and the crossover
    pilot holding pitch in moderate turbulence: its elevator moves, but no more at the forcing's lines
    than beside them (−5.6 dB). Both are one line naming the control, exit 2, nothing on stdout."""
    turn = tmp_path / "turn.mcap"
    command = [
        *FLIGHTLOOP, "run", "navion-turn", "--fast", "--duration", "95", "--record", str(turn), "--bus",
        endpoint,
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    pilot = '[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\ntarget_deg = 0.0\n'
    extra = ("--fast", "--turbulence", "moderate", "--seed", "3")
    _, hold = _fly(tmp_path, endpoint, pilot, 95.0, *extra)
    for log, level in ((turn, "(none, 10 dB needed)"), (hold, "dB over the bins beside them")):
        for json_flag in ((), ("--json",)):
            args = [*FLIGHTLOOP, "log", "identify", str(log), "--script", "pitch-tracking", *json_flag]
            refused = subprocess.run(args, capture_output=True, text=True, timeout=300)
            assert refused.returncode == 2 and refused.stdout == "", refused.stdout
            assert refused.stderr.count("\n") == 1 and "Warning" not in refused.stderr, refused.stderr
            assert "the control (elevator) has no power at the forcing frequencies" in refused.stderr
            assert level in refused.stderr


def test_the_shipped_pitch_tracking_script_is_the_standard_disturbance() -> None:
    """``pitch-tracking`` (for a human at the cockpit page) carries the TU Delft disturbance forcing, seed
    1, 0.03 stick RMS, as a disturbance, long enough for the default window (5 s run-in, 81.92 s)."""
    item, start_s, lines = identify.script_forcing("pitch-tracking", "pitch", forcing.MEASUREMENT_TIME_S)
    fd = forcing.disturbance_forcing(seed=1, std=0.03)
    assert item.disturbance and lines.multiples == fd.multiples
    np.testing.assert_allclose(lines.amplitudes, fd.amplitudes, rtol=1e-12)
    np.testing.assert_allclose(lines.phases_rad, fd.phases_rad, rtol=1e-12)
    assert start_s + item.duration_s >= start_s + identify.RUN_IN_S + forcing.MEASUREMENT_TIME_S
