"""Scripted pilots: input shapes, triggers and the pure timeline function."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilot_models.scripted import (
    Conditions,
    ControlInput,
    Script,
    ScriptedInput,
    Trigger,
    initial_state,
    scripted_input,
)

DT = 0.002


def run(script: Script, duration_s: float, conditions=None) -> list[ScriptedInput]:
    """The script's output at every tick of ``duration_s``; ``conditions(t)`` gives the rest."""
    state, out = initial_state(script), []
    for k in range(round(duration_s / DT)):
        t = k * DT
        extra = conditions(t) if conditions else {}
        state, value = scripted_input(script, state, Conditions(t, **extra))
        out.append(value)
    return out


def pitch(outputs: list[ScriptedInput]) -> np.ndarray:
    return np.array([o.stick_pitch for o in outputs])


def segments(signal: np.ndarray) -> list[tuple[float, int]]:
    """(value, ticks) runs of a piecewise-constant signal."""
    edges = np.flatnonzero(np.diff(signal)) + 1
    return [(float(part[0]), len(part)) for part in np.split(signal, edges)]


def test_3211_has_its_segments_on_exact_ticks() -> None:
    item = ControlInput("stick_pitch", "3-2-1-1", 0.1, Trigger("time", 1.0), width_s=0.4)
    assert segments(pitch(run(Script((item,)), 5.0))) == [
        (0.0, 500), (0.1, 600), (-0.1, 400), (0.1, 200), (-0.1, 200), (0.0, 600)
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("shape", "expected"),
    [
        ("step", [(0.0, 250), (0.2, 750)]),
        ("pulse", [(0.0, 250), (0.2, 150), (0.0, 600)]),
        ("doublet", [(0.0, 250), (0.2, 150), (-0.2, 150), (0.0, 450)]),
    ],
)
def test_piecewise_shapes(shape: str, expected: list[tuple[float, int]]) -> None:
    item = ControlInput("stick_pitch", shape, 0.2, Trigger("time", 0.5), width_s=0.3)
    assert segments(pitch(run(Script((item,)), 2.0))) == expected


def test_ramp_sweep_and_sum_of_sines_follow_their_formulas() -> None:
    t = np.arange(0, 4.0, DT)
    ramp = ControlInput("pedal", "ramp", 0.5, duration_s=2.0)
    assert np.allclose([o.pedal for o in run(Script((ramp,)), 4.0)], 0.5 * np.minimum(t / 2.0, 1.0))
    sweep = ControlInput(
        "stick_roll", "sweep", 0.3, duration_s=3.0, omega_start_rad_s=1.0, omega_end_rad_s=7.0
    )
    expected = np.where(t < 3.0, 0.3 * np.sin(t + 6.0 * t**2 / 6.0), 0.0)
    assert np.allclose([o.stick_roll for o in run(Script((sweep,)), 4.0)], expected)
    sines = ControlInput(
        "stick_pitch", "sum-of-sines", 0.1, duration_s=4.0,
        omegas_rad_s=(1.0, 3.0), amplitudes=(1.0, 0.5), phases_rad=(0.0, 1.0),
    )  # fmt: skip
    assert np.allclose(pitch(run(Script((sines,)), 4.0)), 0.1 * (np.sin(t) + 0.5 * np.sin(3 * t + 1)))


def test_inputs_on_one_axis_add_and_are_clipped() -> None:
    a = ControlInput("stick_pitch", "step", 0.7)
    b = ControlInput("stick_pitch", "step", 0.6, Trigger("time", 1.0))
    out = pitch(run(Script((a, b)), 2.0))
    assert out[0] == 0.7 and out[-1] == 1.0


def test_throttle_is_none_until_a_throttle_input_starts() -> None:
    item = ControlInput("throttle", "step", 0.2, Trigger("time", 1.0))
    out = run(Script((item,)), 2.0)
    assert out[0].throttle_delta is None and out[-1].throttle_delta == 0.2


def test_condition_triggers_fire_at_the_first_tick_that_holds_plus_delay() -> None:
    climb = ControlInput("stick_pitch", "step", -0.1, Trigger("altitude_change_above", 50.0, delay_s=0.5))
    slow = ControlInput("pedal", "step", 0.1, Trigger("airspeed_below", 40.0))
    out = run(
        Script((climb, slow)), 4.0, lambda t: {"altitude_change_m": 40.0 * t, "airspeed_mps": 50 - 5 * t}
    )
    first_pitch = np.flatnonzero(pitch(out))[0] * DT  # 40 t > 50 first at t = 1.252, + 0.5 s
    assert first_pitch == pytest.approx(1.752, abs=1e-9)
    first_pedal = np.flatnonzero([o.pedal for o in out])[0] * DT  # 50 - 5 t < 40 first after t = 2
    assert first_pedal == pytest.approx(2.002, abs=1e-9)


def test_height_triggers_read_the_height_above_the_ground_and_brakes_add_clipped_to_0_1() -> None:
    flare = ControlInput("throttle", "step", -1.0, Trigger("height_below", 6.0))
    brake = ControlInput("brake", "step", 0.8, Trigger("height_below", 1.5, delay_s=0.1))
    more = ControlInput("brake", "step", 0.5, Trigger("height_below", 1.5, delay_s=0.2))
    out = run(Script((flare, brake, more)), 3.0, lambda t: {"height_m": 10.0 - 4.0 * t})
    first_idle = next(k for k, o in enumerate(out) if o.throttle_delta is not None) * DT
    assert first_idle == pytest.approx(1.002, abs=1e-9)  # 10 - 4 t < 6 first after t = 1
    brakes = np.array([o.brake for o in out])
    # 10 - 4 t < 1.5 first at t = 2.126, + 0.1 s: 0.8 from 2.226 s, 0.8 + 0.5 clipped to 1 from 2.326 s
    assert segments(brakes) == [(0.0, 1113), (0.8, 50), (1.0, 337)]
    unknown = run(Script((flare,)), 0.1)  # no height known (Conditions' default): never fires
    assert all(o.throttle_delta is None for o in unknown)


def test_after_trigger_chains_inputs_and_sees_outside_events() -> None:
    first = ControlInput("stick_roll", "pulse", 0.2, Trigger("time", 1.0), width_s=0.5, name="first")
    second = ControlInput("stick_roll", "pulse", -0.2, Trigger("after", "first", delay_s=1.0), width_s=0.5)
    roll = np.array([o.stick_roll for o in run(Script((first, second)), 4.0)])
    assert segments(roll) == [(0.0, 500), (0.2, 250), (0.0, 500), (-0.2, 250), (0.0, 500)]
    on_event = ControlInput("pedal", "step", 0.1, Trigger("after", "gear_down"))
    state = initial_state(Script((on_event,)))
    state, out = scripted_input(Script((on_event,)), state, Conditions(1.0))
    assert out.pedal == 0.0
    state, out = scripted_input(
        Script((on_event,)), state, Conditions(1.002, events=frozenset({"gear_down"}))
    )
    assert out.pedal == 0.1 and state.start_times_s == (1.002,)


def test_scripted_input_is_pure() -> None:
    script = Script((ControlInput("stick_pitch", "doublet", 0.1, Trigger("time", 0.2)),))
    state = initial_state(script)
    first = scripted_input(script, state, Conditions(0.3))
    assert scripted_input(script, state, Conditions(0.3)) == first
    assert state.start_times_s == (None,)


@pytest.mark.parametrize(
    ("kwargs", "complaint"),
    [
        ({"axis": "canopy"}, "axis 'canopy'"),
        ({"shape": "wiggle"}, "shape 'wiggle'"),
        ({"shape": "ramp"}, "needs duration_s"),
        ({"width_s": 0.0}, "width_s must be > 0"),
        ({"shape": "sum-of-sines", "duration_s": 1.0, "omegas_rad_s": (1.0,)}, "one length"),
    ],
)
def test_bad_inputs_are_refused_with_the_reason(kwargs: dict, complaint: str) -> None:
    args = {"axis": "stick_pitch", "shape": "step", "amplitude": 0.1} | kwargs
    with pytest.raises(ValueError, match=complaint):
        ControlInput(**args)


def test_lengths() -> None:
    assert ControlInput("pedal", "3-2-1-1", 1.0, width_s=0.5).length_s == 3.5
    assert math.isinf(ControlInput("pedal", "step", 1.0).length_s)
    assert ControlInput("pedal", "step", 1.0, duration_s=2.0).length_s == 2.0
