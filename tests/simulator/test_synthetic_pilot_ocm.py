"""The optimal-control pilot (``model = "ocm"``) in the loop: it flies the sim node (in this process, on a
real bus session) and holds pitch, bank and altitude on the Navion and the F-16, in calm air and in
moderate turbulence with its own noise on. Also the precision model on the Navion, which was refused.

Bounds as for the crossover model (test_synthetic_pilot): ±1 deg is the "holds" band of attitude tasks
(±1.5 deg on the F-16 in calm air, ±3 m for altitude), the same RMS and mean-error bounds in turbulence.
Measured (500 Hz, seed 7): settling after the 5 deg step 1.07 s (Navion, ±1 deg), 1.26 s (F-16, ±1.5
deg); in moderate turbulence with noise pitch RMS 0.33 deg (Navion), 0.50 deg (F-16), bank RMS 1.45 and
3.9 deg (0.38, 0.55, 1.5 and 3.9 with the gain alone adapted to the speed); bank 20 deg on the Navion
2.21 s; altitude +30 m on the Navion 5.6 s, mean error −0.23 m (the altitude loop's retrim; without it
8.1 s and −2.6 m: the airspeed it climbs with comes back slowly, see the crossover model's test). The
noise is sized by the attitude error of the loop it designs it from
(``synthetic_pilot.OCM_ERROR_RMS_RAD``); sized by a stick disturbance, the F-16's pitch RMS was 0.80 deg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import zenoh

from simulator.pilot_script import PilotScriptError, load_pilot_script
from tests.simulator.test_synthetic_pilot import STEP_AT_S, figures, fly_script


def _script(task: str, target: str, extra: str = "") -> str:
    return f'[pilot]\nmodel = "ocm"\ntask = "{task}"\n{target}\nat_s = {STEP_AT_S}\n{extra}'


@pytest.mark.parametrize(
    ("aircraft", "band_deg", "max_settling_s"), [("navion", 1.0, 3.0), ("f16", 1.5, 4.0)]
)
def test_ocm_holds_pitch_after_a_5_degree_step(
    tmp_path: Path, session: zenoh.Session, aircraft: str, band_deg: float, max_settling_s: float
) -> None:
    states = fly_script(tmp_path, session, aircraft, _script("pitch-hold", "target_deg = 5.0"))
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta = np.degrees([s.euler_rad[1] for s in states])
    settling, mean, rms = figures(t, theta - (theta[0] + 5.0), band_deg)
    print(f"{aircraft} OCM calm: settling {settling:.2f} s, mean {mean:+.3f} deg, rms {rms:.3f} deg")
    assert settling < max_settling_s
    assert abs(mean) < 0.5
    assert np.all(theta[t < STEP_AT_S] == theta[0])


@pytest.mark.parametrize("aircraft", ["navion", "f16"])
def test_ocm_with_its_noise_holds_pitch_in_moderate_turbulence(
    tmp_path: Path, session: zenoh.Session, aircraft: str
) -> None:
    script = _script("pitch-hold", "target_deg = 5.0", "wings_level = true\nnoise = true\n")
    states = fly_script(tmp_path, session, aircraft, script, turbulence="moderate", seed=7)
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta = np.degrees([s.euler_rad[1] for s in states])
    phi = np.degrees([s.euler_rad[0] for s in states])
    _, mean, rms = figures(t, theta - (theta[0] + 5.0), 1.0)
    _, _, rms_phi = figures(t, phi, 1.0)
    print(
        f"{aircraft} OCM moderate turbulence: pitch mean {mean:+.3f} deg, rms {rms:.3f};",
        f"bank rms {rms_phi:.2f} deg",
    )
    assert rms < 1.5
    assert abs(mean) < 0.75
    assert rms_phi < 15.0


def test_ocm_holds_bank_and_altitude_on_the_navion(tmp_path: Path, session: zenoh.Session) -> None:
    states = fly_script(tmp_path, session, "navion", _script("bank-hold", "target_deg = 20.0"))
    t = np.array([s.t_ns for s in states]) * 1e-9
    settling, mean, _ = figures(t, np.degrees([s.euler_rad[0] for s in states]) - 20.0, 1.0)
    print(f"navion OCM bank 20 deg: settling {settling:.2f} s, mean {mean:+.3f} deg")
    assert settling < 5.0 and abs(mean) < 0.5
    states = fly_script(tmp_path, session, "navion", _script("altitude-hold", "target_m = 30.0"))
    h = np.array([s.h_msl_m for s in states])
    settling, mean, _ = figures(t, h - (h[0] + 30.0), 3.0)
    print(f"navion OCM altitude +30 m: settling {settling:.2f} s, mean {mean:+.2f} m")
    assert settling < 15.0 and abs(mean) < 3.0


def test_ocm_with_its_noise_holds_the_f16s_bank_in_calm_air(tmp_path: Path, session: zenoh.Session) -> None:
    """The OCM's own noise on (seed 7), calm air, a 20 deg bank on the F-16: its noise is sized by the
    attitude error of the loop it designs it from (``synthetic_pilot.OCM_ERROR_RMS_RAD``, 0.35 deg).
    Sized by a 0.03-stick disturbance, as it was, the F-16's powerful roll made that error 3.2 deg and
    the noise rolled the aircraft at 6.5 deg/s RMS, 2.1 deg RMS off its bank, within 1 deg only 27.5 s
    after the step (this test on the code before; 8.8 deg/s and 2.6 deg in ``bench/bench_pilot_tasks.py``,
    seed 4); measured now: within 1 deg 3.6 s after the step, 0.23 deg
    RMS over 15-30 s, roll rate 0.71 deg/s RMS."""
    states = fly_script(tmp_path, session, "f16", _script("bank-hold", "target_deg = 20.0", "noise = true\n"),
                        seed=7)  # fmt: skip
    t = np.array([s.t_ns for s in states]) * 1e-9
    settling, mean, rms = figures(t, np.degrees([s.euler_rad[0] for s in states]) - 20.0, 1.0)
    p = np.degrees([s.omega_body_radps[0] for s in states])[t >= 15.0]
    print(f"f16 OCM bank 20 deg with noise: settling {settling:.2f} s, mean {mean:+.3f}, rms {rms:.3f} deg, "
          f"roll rate rms {np.sqrt(np.mean(p**2)):.2f} deg/s")  # fmt: skip
    assert settling < 5.0 and rms < 0.7
    assert np.sqrt(np.mean(p**2)) < 3.0


def test_precision_model_holds_pitch_on_the_navion(tmp_path: Path, session: zenoh.Session) -> None:
    """Refused before (its rule asked for a negative delay on the Navion's θ/stick); with the lead it adds
    (``synthetic.precision_model``) it holds the 5 deg step: measured settling 2.36 s, mean −0.32 deg."""
    script = _script("pitch-hold", "target_deg = 5.0").replace('"ocm"', '"precision"')
    states = fly_script(tmp_path, session, "navion", script)
    t = np.array([s.t_ns for s in states]) * 1e-9
    theta = np.degrees([s.euler_rad[1] for s in states])
    settling, mean, _ = figures(t, theta - (theta[0] + 5.0), 1.0)
    print(f"navion precision calm: settling {settling:.2f} s, mean {mean:+.3f} deg")
    assert settling < 4.0 and abs(mean) < 0.5


def test_ocm_noise_is_seeded(tmp_path: Path, session: zenoh.Session) -> None:
    """Same script and seed, the same run bit for bit; another seed, another remnant."""
    script = _script("pitch-hold", "target_deg = 0.0", "noise = true\n")
    runs = [
        [s.euler_rad[1] for s in fly_script(tmp_path, session, "navion", script, duration_s=3.0, seed=seed)]
        for seed in (1, 1, 2)
    ]
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_script_keys_of_the_ocm(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text(_script("pitch-hold", "target_deg = 5.0", "remnant = 0.01\n"))
    with pytest.raises(PilotScriptError, match=r"\[pilot\] remnant: the OCM's remnant is its own noise"):
        load_pilot_script(str(path))
    path.write_text('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\nnoise = true\n')
    with pytest.raises(PilotScriptError, match=r"\[pilot\] noise: only the OCM takes noise"):
        load_pilot_script(str(path))
    path.write_text(_script("pitch-hold", "target_deg = 5.0", "noise = true\n"))
    task = load_pilot_script(str(path)).task
    assert task is not None and task.model == "ocm" and task.noise
