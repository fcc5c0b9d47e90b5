"""The one-evaluation AB2 integrator: its formula, its restarts, its accuracy and stability against RK4
on the real airframes (figures in simulator/integrators.py's docstring), and its selection in a run."""

from __future__ import annotations

import cmath
import math
import random
from dataclasses import replace
from pathlib import Path

import msgspec
import numpy as np
import pytest
import zenoh

from bench.bench_integrators import ab2_roots, errors, fly_doublets
from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.flight import Flight
from simulator.integrators import Ab2History, ab2_step, ab2_update_source, check_integrator
from simulator.linearise import linearise
from simulator.messages import Controls, State
from simulator.modes import mode, modes
from simulator.rigid_body import rk4_step
from simulator.scenario import ScenarioError, load_scenario, parse_scenario
from simulator.sim_node import SimConfig
from simulator.trim import trim_straight_level
from tests.helpers import fly_and_collect


def coupled(n: int, seed: int):
    """A nonlinear rate function coupling every state (as in test_rk4_step)."""
    rng = random.Random(seed)
    gains = [rng.uniform(-2.0, 2.0) for _ in range(n)]

    def f(s):
        total = sum(s)
        return tuple(g * math.sin(v) + 0.1 * total for g, v in zip(gains, s, strict=True))

    return f, tuple(rng.uniform(-1.0, 1.0) for _ in range(n))


@pytest.mark.parametrize("n", [13, 17])
def test_ab2_starts_with_rk4_then_steps_the_formula_with_one_evaluation(n: int) -> None:
    f, x0 = coupled(n, n)
    calls = []

    def counted(s):
        calls.append(s)
        return f(s)

    dt = 0.01
    x1, history = ab2_step(counted, x0, dt, None)
    assert x1 == rk4_step(f, x0, dt) and len(calls) == 4
    assert history == Ab2History(x1, f(x0), dt)
    x2, history2 = ab2_step(counted, x1, dt, history)
    assert len(calls) == 5
    y = [a + (1.5 * dt * b - 0.5 * dt * c) for a, b, c in zip(x1, f(x1), f(x0), strict=True)]
    norm = math.sqrt(sum(v * v for v in y[6:10]))
    y[6:10] = [v * (1.0 / norm) for v in y[6:10]]
    assert x2 == tuple(y)
    assert history2 == Ab2History(x2, f(x1), dt)


def test_a_history_of_another_state_or_step_starts_again_with_rk4() -> None:
    f, x0 = coupled(13, 1)
    x1, history = ab2_step(f, x0, 0.01, None)
    other = (*x1[:3], x1[3] + 1e-9, *x1[4:])
    assert ab2_step(f, other, 0.01, history)[0] == rk4_step(f, other, 0.01)
    assert ab2_step(f, x1, 0.02, history)[0] == rk4_step(f, x1, 0.02)
    assert ab2_step(f, tuple(x1), 0.01, history)[0] != rk4_step(f, x1, 0.01)  # equal values: AB2
    with pytest.raises(ValueError, match="quaternion at indices 6-9, got 9"):
        ab2_step(f, x0[:9], 0.01, Ab2History(x0[:9], x0[:9], 0.01))


def ab2_root(z: complex) -> complex:
    """The principal root of AB2's characteristic polynomial (:func:`ab2_roots`)."""
    return ab2_roots(z)[0]


def test_on_a_linear_mode_ab2_decays_and_turns_as_its_principal_root() -> None:
    """ẋ = A x on (p, q) with the F-16's short period λ; the rest of the state still (unit quaternion):
    after the start the amplitude falls by |ζ| a step and the phase turns by arg ζ, to 1e-9."""
    lam, h = complex(-1.1309, 2.2319), 1.0 / 120.0
    a = ((lam.real, -lam.imag), (lam.imag, lam.real))

    def f(s):
        return (0.0,) * 10 + (a[0][0] * s[10] + a[0][1] * s[11], a[1][0] * s[10] + a[1][1] * s[11], 0.0)

    x = (0.0,) * 6 + (1.0, 0.0, 0.0, 0.0) + (1.0, 0.0, 0.0)
    history = None
    path = []
    for _ in range(300):
        x, history = ab2_step(f, x, h, history)
        path.append(complex(x[10], x[11]))
    root = ab2_root(lam * h)
    for k in range(200, 299):
        assert abs(path[k + 1] / path[k] - root) < 1e-9
    assert abs(root) < abs(cmath.exp(lam * h))  # AB2 damps this mode a little more than it is


def test_ab2_is_stable_on_the_real_axis_to_lambda_h_minus_one() -> None:
    for z, grows in ((-0.99, False), (-1.01, True)):
        x, history = (0.0,) * 6 + (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0), None
        for _ in range(3000):
            x, history = ab2_step(lambda s, z=z: (0.0,) * 10 + (z * s[10], 0.0, 0.0), x, 1.0, history)
        assert (abs(x[10]) > 1.0) is grows


@pytest.mark.parametrize(
    ("name", "zeta_500", "zeta_120", "dt_max_s", "fastest"),
    [("navion", 0.67596, 0.67619, 0.1308, -7.643), ("f16", 0.45200, 0.45212, 0.0495, -20.2)],
)
def test_the_discrete_short_period_and_the_stability_limit_of_the_linearised_step(
    name: str, zeta_500: float, zeta_120: float, dt_max_s: float, fastest: float
) -> None:
    """The linearised AB2 step maps each eigenvalue λ to ζ (above); ln ζ / h is its equivalent continuous
    eigenvalue. Figures of the module docstring to 1e-5 (damping) and 1e-3 s (the largest stable step,
    set by the fastest real root: −1/λ)."""
    model = load_aircraft(name)
    lin = linearise(model, trim_straight_level(model))
    short_period = mode(modes(lin), "short period")
    for rate, expected in ((500.0, zeta_500), (120.0, zeta_120)):
        lam = cmath.log(ab2_root(short_period.eigenvalue / rate)) * rate
        assert -lam.real / abs(lam) == pytest.approx(expected, abs=1e-5)
        assert -lam.real / abs(lam) > short_period.damping_ratio  # AB2 adds damping
    roots = [complex(v) for v in np.linalg.eigvals(lin.a) if abs(v) > 1e-6]

    def stable(h: float) -> bool:
        return all(abs(r) <= 1.0 + 1e-12 for v in roots for r in ab2_roots(v * h))

    assert stable(0.999 * dt_max_s) and not stable(1.01 * dt_max_s)
    assert dt_max_s == pytest.approx(-1.0 / fastest, abs=1e-3)
    assert min(v.real for v in roots) == pytest.approx(fastest, abs=1e-3)


@pytest.mark.parametrize(
    ("name", "bounds_500", "bounds_120"),
    [
        ("navion", (3e-3, 4e-5, 3e-6), (1e-2, 1.6e-4, 1.4e-5)),
        ("f16", (1.3, 1e-3, 2.5e-4), (24.0, 0.02, 5e-3)),
    ],
)
def test_ab2_follows_rk4_through_a_minute_of_doublets(
    name: str, bounds_500: tuple, bounds_120: tuple
) -> None:
    """60 s of elevator, aileron and rudder doublets from trim: AB2 at 500 Hz and 120 Hz against RK4 at
    500 Hz (itself within 0.01 m of RK4 at 2 kHz). The bounds are 3x the errors measured (docstring of
    simulator/integrators.py); the error shrinks with the step."""
    reference = fly_doublets(name, 500.0, "rk4")
    at_500 = errors(fly_doublets(name, 500.0, "ab2"), reference)
    at_120 = errors(fly_doublets(name, 120.0, "ab2"), reference)
    for error, bound in zip((*at_500, *at_120), (*bounds_500, *bounds_120), strict=True):
        assert 0.0 < error < bound
    assert at_120[0] > 2.0 * at_500[0]


def test_near_the_ground_ab2_flies_rk4_and_forgets_its_history() -> None:
    model = load_aircraft("c172")
    on_ground = load_scenario("c172-takeoff").config.start.state
    controls = Controls(0.0, 0.0, 0.0, 0.0)
    for dt in (0.002, 1.0 / 120.0):
        x, history = airframe.step_ab2(model, on_ground, controls, dt, None, 0.0, None)
        assert x == airframe.step(model, on_ground, controls, dt) and history is None


def test_a_run_flies_the_integrator_it_is_configured_with() -> None:
    """Flight carries the AB2 history from tick to tick; a reset (the start again) restarts it."""
    rk4 = Flight(SimConfig(aircraft="f16", rate_hz=120.0))
    ab2 = Flight(SimConfig(aircraft="f16", rate_hz=120.0, integrator="ab2"))
    trim = rk4.trim.controls
    controls = msgspec.structs.replace(trim, elevator_rad=trim.elevator_rad + 0.02)
    x_rk4 = x_ab2 = rk4.initial_state()
    air = airframe.AirMotion()
    for _ in range(120):
        x_rk4, _ = rk4.advance(x_rk4, controls, air)
        x_ab2, _ = ab2.advance(x_ab2, controls, air)
    assert rk4.history is None and ab2.history is not None and ab2.history.x == x_ab2
    assert 0.0 < errors(x_rk4, x_ab2)[1] < 1e-3
    expected = airframe.step_ab2(ab2.model, x_ab2, controls, ab2.dt_s, air, 0.0, ab2.history)[0]
    start = ab2.initial_state()
    assert ab2.advance(x_ab2, controls, air)[0] == expected
    assert ab2.advance(start, controls, air)[0] == airframe.step(ab2.model, start, controls, ab2.dt_s, air)


def test_an_unknown_integrator_is_refused_by_name(tmp_path: Path) -> None:
    assert check_integrator("ab2") == "ab2"
    with pytest.raises(ValueError, match=r"integrator must be one of rk4, ab2, got 'euler'"):
        Flight(SimConfig(integrator="euler"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="flies the flat Earth only"):
        Flight(SimConfig(integrator="ab2", earth="wgs84"))
    path = tmp_path / "bad.toml"
    with pytest.raises(ScenarioError, match=r"bad\.toml, line 2: integrator.*'euler'"):
        parse_scenario('aircraft = "navion"\nintegrator = "euler"\n', path)
    with pytest.raises(ScenarioError, match=r"integrator: 'ab2' flies the flat Earth only"):
        parse_scenario('aircraft = "navion"\nearth = "wgs84"\nintegrator = "ab2"\n', path)
    assert parse_scenario('aircraft = "navion"\nintegrator = "ab2"\n', path).config.integrator == "ab2"


def test_a_scenario_with_integrator_ab2_flies_it_on_the_bus(session: zenoh.Session, tmp_path: Path) -> None:
    """A fast run of the F-16 at 120 Hz under a pitch doublet: the scenario's ``integrator = "ab2"``
    reaches the sim node's airframe (its States leave RK4's by a little, and only by a little)."""
    text = 'aircraft = "f16"\nrate_hz = 120.0\nduration_s = 4.0\nmode = "fast"\npilot = "pitch-doublet"\n'
    runs = {}
    for integrator in ("rk4", "ab2"):
        path = tmp_path / f"{integrator}.toml"
        config = parse_scenario(f'{text}integrator = "{integrator}"\n', path).config
        summary, got = fly_and_collect(session, replace(config, run=f"ab2-{integrator}"), {"state": State})
        assert summary.ticks == 480 and len(got["state"]) == 480
        runs[integrator] = got["state"][-1]
    rk4, ab2 = runs["rk4"], runs["ab2"]
    assert abs(rk4.omega_body_radps[1]) > 1e-3  # the doublet is still pitching the aircraft
    distance = math.dist(rk4.position_ned_m, ab2.position_ned_m)
    assert 1e-6 < distance < 0.1
    assert abs(rk4.omega_body_radps[1] - ab2.omega_body_radps[1]) < 1e-3


@pytest.mark.parametrize("name", ["navion", "c172", "f16", "f16_checkcase", "navion without gear"])
def test_the_generated_ab2_step_is_ab2_step_over_the_rates_bit_for_bit(name: str) -> None:
    """airframe.step_ab2's one generated function (controls' clamp, rates, AB2 update written in, relaxed
    tyres copied) against ab2_step over the model's rates function: the same floats, in still air and in
    a wind with gusts, with brakes, with controls beyond their limits, and (C172) with tyres still
    deflected after leaving the ground, where the tyre states are integrated, not copied."""
    model = load_aircraft(name.removesuffix(" without gear"))
    if name.endswith("without gear"):
        model = replace(model, gear=None)
    trim = trim_straight_level(model)
    c = trim.controls
    start = trim.state
    if model.gear is not None:
        n_tyres = 2 * len(model.gear.legs)
        start = (*trim.state[:-n_tyres], *(1e-3 * (k + 1) for k in range(n_tyres)))
    gusty = airframe.AirMotion((2.0, -1.0, 0.3), (1.0, 0.5, -0.4), (0.01, -0.02, 0.005))
    for x0, air in ((trim.state, None), (trim.state, gusty), (start, gusty)):
        fused = generic = x0
        fused_history = generic_history = None
        for k in range(120):
            controls = Controls(
                c.elevator_rad + 0.02 * math.sin(k / 20.0),
                c.aileron_rad + (1.0 if k == 60 else 0.01 * math.sin(k / 13.0)),  # k = 60: beyond the limit
                c.rudder_rad,
                min(1.0, c.throttle + (0.1 if k > 50 else 0.0)),
                0.3,
            )
            fused, fused_history = airframe.step_ab2(
                model, fused, controls, 1.0 / 120.0, air, 0.3, fused_history
            )
            rates, args = airframe._rates_and_arguments(model, controls, air, 0.3)
            generic, generic_history = ab2_step(rates, generic, 1.0 / 120.0, generic_history, args)
            assert fused == generic and fused_history == generic_history, k
        assert fused != x0
    if model.gear is not None:
        assert 0.0 < abs(fused[-1]) < 1e-3  # the deflections relaxed through the AB2 update


def test_the_update_source_refuses_a_short_state_or_a_tail_into_the_quaternion() -> None:
    with pytest.raises(ValueError, match="quaternion at indices 6-9, got 9 elements"):
        ab2_update_source(9)
    with pytest.raises(ValueError, match="relaxed_tail must be within the 3 states after the quaternion"):
        ab2_update_source(13, 4)
    assert "    if x11 or x12 or f11 or f12:" in ab2_update_source(13, 2)
