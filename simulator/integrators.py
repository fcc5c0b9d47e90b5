"""Integrators of the airframe state: classical RK4 (the default) and two-step Adams–Bashforth (AB2).

**Why a second scheme.** RK4 evaluates the rates four times per step; JSBSim's ``run()`` evaluates
them once. JSBSim 1.2 (the pip package), by default (``simulation/integrator/*`` properties):
rectangular Euler (1) on the rotational rates and on the attitude quaternion, AB2 (3) on the
translational velocity, AB3 (4) on the position; its rates are computed once per frame, after the
integration, from the frame's new state (FGPropagate then FGAccelerations), at dt = 1/120 s. Like for
like, ``ab2`` here makes one rate evaluation per step too, AB2 on every state (rates, attitude,
position, actuators, engine): ``x₊ = x + h (3/2 f(x) − 1/2 f₋)``, the quaternion renormalised after
the step as RK4's is, and ``f₋`` the rates of the previous step's start.

**History as explicit state.** The model stays immutable; the previous rates travel in an
:class:`Ab2History` that the caller passes in and gets back (the run's :class:`simulator.flight.Flight`
holds it between ticks). The history names the state it is valid at (the state its step produced)
and the step length; a step from any other state or with another dt (the first step, a reset, a load,
a frozen airframe, a changed rate) starts again with one RK4 step, whose first stage is the history of
the next step. Controls and the air's motion change from tick to tick as they do in JSBSim: the
history keeps the rates under the previous tick's controls.

**Generated code.** :func:`ab2_step` runs a straight-line update compiled per state length
(:func:`ab2_update_source`); each airframe's AB2 step (:func:`simulator.airframe.step_ab2`) is one
function generated per model from the same sources with the model's rates written in
(:data:`AB2_RESTART_CONDITION`, the update, the rates' body), and hands anything else (a start, the
ground's neighbourhood) to :func:`ab2_step`: the same floats either way.

**Accuracy** (``bench/bench_integrators.py`` measures it; ``tests/simulator/test_integrators.py`` holds
the figures, to 3x): 60 s from trim under a 2° elevator, a 3° aileron and a 2° rudder doublet (1 s + 1 s
each, at 1, 4 and 7 s), the error of the final state against RK4 at 2 kHz::

    aircraft  scheme, rate   position    velocity      attitude
    Navion    RK4 500 Hz     1e-10 m     3e-12 m/s     4e-14 rad
    Navion    RK4 120 Hz     3e-8 m      1e-9 m/s      1e-11 rad
    Navion    AB2 500 Hz     0.0009 m    1.3e-5 m/s    1.0e-6 rad
    Navion    AB2 120 Hz     0.0033 m    5.3e-5 m/s    4.5e-6 rad
    F-16      RK4 500 Hz     0.009 m     7e-6 m/s      1.8e-6 rad
    F-16      RK4 120 Hz     0.13 m      9e-5 m/s      2.6e-5 rad
    F-16      AB2 500 Hz     0.43 m      3.3e-4 m/s    8.5e-5 rad
    F-16      AB2 120 Hz     7.9 m       6.2e-3 m/s    1.6e-3 rad

(the F-16 flies 9 km in the minute). The error falls by only ~4x from 120 to 500 Hz, not by AB2's
(500/120)² ≈ 17: it comes mostly from the control steps, where the history still holds the rates
under the previous tick's controls, so a step input acts as if half a tick late (a first-order error
at each discontinuity, as in JSBSim's multistep integrators).

**The linearised step.** On ẋ = A x the AB2 step maps each eigenvalue λ to the roots of
``ζ² − (1 + 3z/2) ζ + z/2 = 0``, z = λh: the principal root ≈ e^z and a spurious one ≈ z/2 that dies
out; ``ln ζ / h`` is the discrete step's equivalent continuous eigenvalue. The short period's damping
ratio, continuous → AB2 at 500 Hz, at 120 Hz: Navion 0.67595 → 0.67596, 0.67619; F-16 0.45199 →
0.45200, 0.45212; C172 0.63268 → 0.63273, 0.63358 (AB2 adds a little damping; RK4 at 120 Hz is within
1e-6 of the continuous ratio). Phugoid and Dutch roll: within 1e-4.

**Stability.** AB2 is stable on the negative real axis for −1 < λh < 0 (RK4: −2.785 < λh), and on no
part of the imaginary axis (a lightly damped mode is amplified by ≈ (ωh)⁴/4 a step, far below the
aircraft's own damping here). The longest step that keeps every mode of the linearised aircraft
stable, AB2 / RK4: Navion 0.131 s / 0.364 s (the roll subsidence, −7.64 1/s); F-16 0.0495 s / 0.138 s
(the actuators' lag, −20.2 1/s); C172 0.149 s / 0.417 s (the short period), against the loop's 2 ms to
20 ms. The gear on the ground is stiffer (its stiffest root, a strut's heave, ≈ −117 1/s on the
Navion: λh ≈ −1 at 120 Hz, AB2's limit; and the tyres' sticking friction), so
:func:`simulator.airframe.step_ab2` flies RK4 near the ground, in substeps as
:func:`simulator.airframe.step` does, and starts AB2 again once clear of it. Off the ground the
tyres' deflections relax at k_t/c_t = 10 1/s (λh = −0.08 at 120 Hz).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Final, NamedTuple

from simulator.codegen import compile_function, indented
from simulator.rigid_body import QUATERNION_NORMALISATION_SOURCE, State, rk4_step_and_rates

INTEGRATORS: Final = ("rk4", "ab2")
"""The airframe's integrators, by their configuration name (``SimConfig.integrator``, scenario key
``integrator``)."""


def check_integrator(name: str) -> str:
    """``name`` if it is one of :data:`INTEGRATORS`; ValueError naming the choices otherwise."""
    if name not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {name!r}")
    return name


class Ab2History(NamedTuple):
    """What an AB2 step leaves for the next one: valid only for a step from ``x`` of ``dt_s``."""

    x: State
    """The state the step produced (the next step's start)."""
    rates: State
    """The rates at the step's own start state (the next step's ``f₋``)."""
    dt_s: float
    """The step length, s."""


AB2_RESTART_CONDITION: Final = (
    "history is None or history.dt_s != dt or (history.x is not x and history.x != x)"
)
"""True when the AB2 ``history`` (an :class:`Ab2History` or None) is not valid for a step of ``dt`` s
from the state ``x`` (source expression over those locals): the step then starts again with RK4. The
one copy behind :func:`ab2_step` and the airframes' generated AB2 steps
(:func:`simulator.airframe.step_ab2`)."""

_needs_restart: Callable[[Ab2History | None, State, float], bool] = compile_function(
    "needs_restart", ["def needs_restart(history, x, dt):", f"    return {AB2_RESTART_CONDITION}"], {}
)


def ab2_step(
    derivative_fn: Callable[..., State],
    x: State,
    dt_s: float,
    history: Ab2History | None,
    args: tuple = (),
) -> tuple[State, Ab2History]:
    """One AB2 step of ``ẋ = derivative_fn(x, *args)`` over ``dt_s`` s from ``x``, and the history for
    the next.

    One rate evaluation; the quaternion (indices 6–9) renormalised. Without a valid ``history`` (None,
    another state, another dt) the step is one RK4 step (four evaluations), see the module docstring.
    ``x`` is a state tuple of 13 or more floats; ValueError for fewer than 10. ``args`` (the controls,
    held over the step) saves the caller a closure per step.
    """
    if _needs_restart(history, x, dt_s):
        rates_of_state = partial(_call, derivative_fn, args) if args else derivative_fn
        x_next, rates = rk4_step_and_rates(rates_of_state, x, dt_s)
    else:
        step = _AB2_STEPS.get(len(x))
        if step is None:
            step = _AB2_STEPS[len(x)] = _compile_ab2(len(x))
        x_next, rates = step(derivative_fn, x, dt_s, history.rates, args)  # type: ignore[union-attr]
    return x_next, new_history(x_next, rates, dt_s)


def _call(derivative_fn: Callable[..., State], args: tuple, x: State) -> State:
    """``derivative_fn(x, *args)``: the rates as a function of the state alone, for the RK4 start."""
    return derivative_fn(x, *args)


def new_history(x: State, rates: State, dt_s: float) -> Ab2History:
    """``Ab2History(x, rates, dt_s)`` without the named tuple's Python-level ``__new__``."""
    return _new_tuple(Ab2History, (x, rates, dt_s))


_new_tuple = tuple.__new__


def ab2_update_source(n: int, relaxed_tail: int = 0) -> list[str]:
    """The AB2 update of an ``n``-state step as function-body source lines: from the locals ``dt`` (s),
    ``x0``.. (the state), ``a0``.. (its rates) and ``f0``.. (the previous step's rates) the new state
    ``y0``.. = x + dt (3/2 a − 1/2 f), its quaternion ``y6..y9`` renormalised (``math`` bound).

    With ``relaxed_tail`` = m, the last m states (an airframe's tyre deflections) are copied when every
    one of them and of the previous step's rates is zero (relaxed tyres in flight), instead of computing
    0 + (0 − 0): the same values (a −0.0 stays −0.0 where the sum would give +0.0). Only for states
    whose rates are zero where they are (a tyre's relaxation, −k_t/c_t z, in the air): their rates
    ``a`` are not looked at.
    """
    if n < 10:
        raise ValueError(f"ab2_step needs a state with the quaternion at indices 6-9, got {n} elements")
    if not 0 <= relaxed_tail <= n - 10:
        raise ValueError(f"relaxed_tail must be within the {n - 10} states after the quaternion")

    def updates(indices: range) -> list[str]:
        return [f"y{k} = x{k} + (h1 * a{k} - h0 * f{k})" for k in indices]

    lines = ["h1 = 1.5 * dt", "h0 = 0.5 * dt", *updates(range(n - relaxed_tail))]
    if relaxed_tail:
        tail = range(n - relaxed_tail, n)
        any_nonzero = " or ".join(f"{v}{k}" for v in "xf" for k in tail)
        lines += [
            f"if {any_nonzero}:",
            *indented(updates(tail)),
            "else:",
            f"    {', '.join(f'y{k}' for k in tail)} = {', '.join(f'x{k}' for k in tail)}",
        ]
    return [*indented(lines), *QUATERNION_NORMALISATION_SOURCE]


_AB2_STEPS: dict[int, Callable[[Callable[..., State], State, float, State, tuple], tuple[State, State]]] = {}
"""AB2 steps by state length, straight-line code over unpacked locals as :func:`simulator.rigid_body.
rk4_step` is."""


def _compile_ab2(n: int) -> Callable[[Callable[..., State], State, float, State, tuple], tuple[State, State]]:
    update = ab2_update_source(n)
    names = {prefix: ", ".join(f"{prefix}{k}" for k in range(n)) for prefix in "xafy"}
    lines = [
        "def _ab2(derivative_fn, x, dt, previous, args):",
        f"    {names['x']}, = x",
        "    a = derivative_fn(x, *args)",
        f"    {names['a']}, = a",
        f"    {names['f']}, = previous",
        *update,
        f"    return ({names['y']},), a",
    ]
    return compile_function("_ab2", lines, {})
