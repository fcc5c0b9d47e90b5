"""Accuracy and stability of the airframe's integrators (RK4, AB2): the figures of simulator/integrators.py.

Run from the repo root: ``.venv/bin/python bench/bench_integrators.py [--duration 60]``. Prints, for the
Navion and the F-16, the error of the final state after ``--duration`` seconds from trim under an
elevator, an aileron and a rudder doublet (:func:`fly_doublets`), RK4 and AB2 at 500 Hz and 120 Hz,
against RK4 at 2 kHz; then, for the Navion, F-16 and C172, the short period's damping ratio of the
linearised AB2 and RK4 steps (:func:`ab2_roots`) at 500 Hz and 120 Hz against the continuous one, and
the longest step that keeps every mode of the linearised aircraft stable. ``tests/simulator/
test_integrators.py`` holds these figures and uses the functions here.
"""

from __future__ import annotations

import argparse
import cmath
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.messages import Controls
from simulator.rigid_body import State, quat_conjugate, quat_multiply
from simulator.trim import trim_straight_level


def doublet(t: float, start: float, amplitude: float) -> float:
    """+amplitude for 1 s from ``start``, then −amplitude for 1 s (edges on 1/120 s and 1/500 s ticks)."""
    return amplitude if start <= t < start + 1.0 else (-amplitude if start + 1.0 <= t < start + 2.0 else 0.0)


def fly_doublets(name: str, rate_hz: float, integrator: str, duration_s: float = 60.0) -> State:
    """The state after ``duration_s`` s from the aircraft's default trim at ``rate_hz`` with ``integrator``
    ("rk4" or "ab2") under a 2° elevator, a 3° aileron and a 2° rudder doublet (at 1, 4 and 7 s)."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    c = trim.controls
    x, history, dt = trim.state, None, 1.0 / rate_hz
    for k in range(round(duration_s * rate_hz)):
        t = k * dt
        controls = Controls(
            c.elevator_rad + doublet(t, 1.0, math.radians(2.0)),
            c.aileron_rad + doublet(t, 4.0, math.radians(3.0)),
            c.rudder_rad + doublet(t, 7.0, math.radians(2.0)),
            c.throttle,
        )
        if integrator == "ab2":
            x, history = airframe.step_ab2(model, x, controls, dt, None, 0.0, history)
        else:
            x = airframe.step(model, x, controls, dt)
    return x


def errors(a: State, b: State) -> tuple[float, float, float]:
    """(position m, velocity m/s, attitude rad) between two states."""
    dq = quat_multiply(quat_conjugate(a[6:10]), b[6:10])
    angle = 2.0 * math.asin(min(1.0, math.hypot(*dq[1:])))
    return math.dist(a[0:3], b[0:3]), math.dist(a[3:6], b[3:6]), angle


def ab2_roots(z: complex) -> tuple[complex, complex]:
    """The roots of AB2's characteristic polynomial ζ² − (1 + 3z/2) ζ + z/2 (z = λh), the principal
    one (≈ e^z) first: the linearised AB2 step's eigenvalues for a continuous eigenvalue λ."""
    b = 1.0 + 1.5 * z
    d = cmath.sqrt(b * b - 2.0 * z)
    first, second = sorted(((b + d) / 2.0, (b - d) / 2.0), key=lambda r: abs(r - 1.0))
    return first, second


def rk4_root(z: complex) -> complex:
    """The linearised RK4 step's eigenvalue 1 + z + z²/2 + z³/6 + z⁴/24 (z = λh)."""
    return 1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0


def damping_ratio(root: complex, h: float) -> float:
    """The damping ratio of the continuous eigenvalue ln(root)/h equivalent to a discrete root."""
    lam = cmath.log(root) / h
    return -lam.real / abs(lam)


def longest_stable_step_s(roots: list[complex], scheme: str) -> float:
    """The longest step (s) for which every linearised root of the step stays in the unit circle."""

    def stable(h: float) -> bool:
        if scheme == "ab2":
            return all(abs(r) <= 1.0 + 1e-12 for v in roots for r in ab2_roots(v * h))
        return all(abs(rk4_root(v * h)) <= 1.0 + 1e-12 for v in roots)

    low, high = 1e-5, 5.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def main() -> None:
    import numpy as np

    from simulator.linearise import linearise
    from simulator.modes import mode, modes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="flight time of the doublets, s")
    args = parser.parse_args()
    print(f"Error after {args.duration:g} s of doublets against RK4 at 2 kHz")
    print(f"  {'aircraft':<8} {'scheme':<12} {'position m':>12} {'velocity m/s':>13} {'attitude rad':>13}")
    for name in ("navion", "f16"):
        reference = fly_doublets(name, 2000.0, "rk4", args.duration)
        for scheme in ("rk4", "ab2"):
            for rate in (500.0, 120.0):
                e = errors(fly_doublets(name, rate, scheme, args.duration), reference)
                label = f"{scheme.upper()} {rate:g} Hz"
                print(f"  {name:<8} {label:<12} {e[0]:12.3g} {e[1]:13.3g} {e[2]:13.3g}")
    print("\nShort period's damping ratio of the linearised step, and the longest stable step")
    for name in ("navion", "f16", "c172"):
        model = load_aircraft(name)
        lin = linearise(model, trim_straight_level(model))
        short_period = mode(modes(lin), "short period")
        figures = [f"continuous {short_period.damping_ratio:.5f}"]
        for rate in (500.0, 120.0):
            z = short_period.eigenvalue / rate
            figures.append(
                f"{rate:g} Hz AB2 {damping_ratio(ab2_roots(z)[0], 1.0 / rate):.5f} "
                f"RK4 {damping_ratio(rk4_root(z), 1.0 / rate):.6f}"
            )
        roots = [complex(v) for v in np.linalg.eigvals(lin.a) if abs(v) > 1e-6]
        steps = (longest_stable_step_s(roots, "ab2"), longest_stable_step_s(roots, "rk4"))
        print(f"  {name:<8} {'; '.join(figures)}; stable to AB2 {steps[0]:.4f} s, RK4 {steps[1]:.4f} s")


if __name__ == "__main__":
    main()
