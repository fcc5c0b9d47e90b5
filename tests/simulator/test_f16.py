"""The F-16 from NASA's DAVE-ML files: units at the edge, trim at the design point, actuators, engine lag."""

from __future__ import annotations

import math

import msgspec
import pytest

from simulator.aircraft import load_aircraft
from simulator.airframe import derivatives, n_states, outputs, step
from simulator.atmosphere import isa
from simulator.daveml import load_daveml
from simulator.messages import Controls
from simulator.trim import trim_straight_level

F16 = load_aircraft("f16")
H_M = 10_000 * 0.3048
KEAS = 287.8088596053291  # F16_control.dml designEquivalentAirspeed, kt
TAS_MPS = KEAS * 1852 / 3600 / math.sqrt(isa(H_M).density_kgm3 / 1.225)
# F16_control.dml trim values for this condition (SAS off): designAngleOfAttack 2.653813535191715 deg,
# trimmedPilotControl_long 0.1296382327486013 (elevator = -25 deg x stick), throttle 0.1390191130965607.
ALPHA_FILE_DEG = 2.653813535191715
ELEVATOR_FILE_DEG = -25.0 * 0.1296382327486013
THROTTLE_FILE = 0.1390191130965607


def test_mass_and_geometry_converted_to_si() -> None:
    assert F16.mass_kg == pytest.approx(637.1595 * 14.59390294, rel=1e-12)  # 20,500 lbm
    assert F16.mass_kg == pytest.approx(20_500 * 0.45359237, rel=1e-4)
    assert F16.wing_area_m2 == pytest.approx(300 * 0.3048**2)
    i = F16.mass_properties.inertia_kgm2
    slugft2 = 14.59390294 * 0.3048**2
    assert i[0][0] == pytest.approx(9496 * slugft2) and i[1][1] == pytest.approx(55814 * slugft2)
    assert i[0][2] == pytest.approx(-982 * slugft2)  # Ixz = 982 slug ft2 enters the tensor as -Ixz
    assert n_states(F16) == 17 + 2 * len(F16.gear.legs)  # + each leg's tyre deflections


def test_trim_at_the_design_point_matches_the_files_trim() -> None:
    """Tolerances: α 0.01 deg, δe 0.005 deg, throttle 2e-4. The file's values come from Jackson's own
    trim, whose atmosphere, gravity and KEAS-to-TAS conversion we do not know; our 1976 atmosphere
    and g0 give α 2.6553 deg, δe −3.2425 deg, throttle 0.13899 (a 0.06 % lift/thrust difference)."""
    result = trim_straight_level(F16, H_M, TAS_MPS)
    assert result.residual_max < 1e-6
    assert max(abs(v) for v in derivatives(F16, result.state, result.controls)[3:]) < 1e-6
    assert math.degrees(result.alpha_rad) == pytest.approx(ALPHA_FILE_DEG, abs=0.01)
    assert math.degrees(result.controls.elevator_rad) == pytest.approx(ELEVATOR_FILE_DEG, abs=0.005)
    assert result.controls.throttle == pytest.approx(THROTTLE_FILE, abs=2e-4)
    assert outputs(F16, result.state, result.controls).mach == pytest.approx(0.5246, abs=1e-3)
    assert result.state[13] == result.controls.elevator_rad  # actuator at rest on its command
    assert result.state[16] == pytest.approx(100.0 * result.controls.throttle)  # engine power state


def test_trimmed_flight_holds() -> None:
    result = trim_straight_level(F16, H_M, TAS_MPS)
    x = result.state
    for _ in range(2_500):  # 10 s at 250 Hz
        x = step(F16, x, result.controls, 0.004)
    out = outputs(F16, x, result.controls)
    assert abs(out.h_m - H_M) < 0.05
    assert abs(out.tas_mps - TAS_MPS) < 1e-3
    assert abs(out.euler_rad[0]) < 1e-9


def test_thrust_matches_the_prop_file_at_the_power_state() -> None:
    prop = load_daveml("F16_prop.dml")
    result = trim_straight_level(F16, H_M, TAS_MPS)
    x = result.state
    out = outputs(F16, x, result.controls)
    fex = prop.evaluate({"PWR": x[16], "ALT": 10_000.0, "RMACH": out.mach})["FEX"] * 4.4482216152605
    idle = prop.evaluate({"PWR": 0.0, "ALT": 10_000.0, "RMACH": out.mach})["FEX"] * 4.4482216152605
    at_idle = F16.forces((*x[:16], 0.0), 0.0, 0.0, 0.0, 0.0)[0]
    assert F16.forces(x, 0.0, 0.0, 0.0, 0.0)[0] - at_idle == pytest.approx(fex - idle, rel=1e-9)


def test_engine_spools_up_with_lag() -> None:
    """Throttle from trim (P ≈ 14 %) to 45 %: the power state follows at Ṗ = r(ΔP) ΔP with
    r = 1.9 − 0.036 ΔP for 25 < ΔP < 50 (ΔP = 31 %: r = 0.78 1/s), so P takes seconds to get there."""
    result = trim_straight_level(F16, H_M, TAS_MPS)
    mil = Controls(elevator_rad=result.controls.elevator_rad, aileron_rad=0.0, rudder_rad=0.0, throttle=0.45)
    p0 = result.state[16]
    assert derivatives(F16, result.state, mil)[16] == pytest.approx((1.9 - 0.036 * (45 - p0)) * (45 - p0))
    x = result.state
    for _ in range(250):  # 1 s
        x = step(F16, x, mil, 0.004)
    assert p0 + 10.0 < x[16] < 40.0
    assert derivatives(F16, x, msgspec.structs.replace(mil, throttle=0.8))[16] == pytest.approx(
        1.0 * (60.0 - x[16]) if 60.0 - x[16] <= 25.0 else (1.9 - 0.036 * (60.0 - x[16])) * (60.0 - x[16])
    )  # afterburner commanded below military power: aims at 60 %
    for _ in range(2_500):  # 10 s more
        x = step(F16, x, mil, 0.004)
    assert x[16] == pytest.approx(45.0, abs=0.05)


def test_elevator_actuator_is_rate_limited_and_first_order() -> None:
    result = trim_straight_level(F16, H_M, TAS_MPS)
    de0 = result.state[13]
    c = result.controls
    full_up = Controls(elevator_rad=-1.0, aileron_rad=0.0, rudder_rad=0.0, throttle=c.throttle)
    assert derivatives(F16, result.state, full_up)[13] == pytest.approx(-math.radians(60.0))  # rate limit
    x = result.state
    for _ in range(25):  # 0.1 s at 60 deg/s: at most 6 deg
        x = step(F16, x, full_up, 0.004)
    assert de0 - x[13] == pytest.approx(math.radians(6.0), rel=1e-6)
    small = Controls(elevator_rad=de0 + 0.001, aileron_rad=0.0, rudder_rad=0.0, throttle=c.throttle)
    assert derivatives(F16, result.state, small)[13] == pytest.approx(0.001 * 20.2)  # linear: 1/tau
    for _ in range(1_000):
        x = step(F16, x, full_up, 0.004)
    assert x[13] == pytest.approx(-math.radians(25.0))  # position limit


def test_pitch_up_with_aft_stick() -> None:
    result = trim_straight_level(F16, H_M, TAS_MPS)
    c = result.controls
    pull = Controls(elevator_rad=c.elevator_rad - 0.05, aileron_rad=0.0, rudder_rad=0.0, throttle=c.throttle)
    x = result.state
    for _ in range(250):
        x = step(F16, x, pull, 0.004)
    assert x[11] > 0.05  # pitch rate builds up nose up
