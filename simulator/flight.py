"""One run's flying without the bus: the aircraft, its start, the air's motion and the step.

The sim node (:mod:`simulator.sim_node`) flies a :class:`Flight` tick by tick and publishes what it
computes; re-simulation (:mod:`recordings.resim`) flies the same :class:`Flight` again from a log's
controls. Keeping the physics of a tick here, once, is what lets a re-simulation be bit-identical.

Per tick, in this order: :meth:`Flight.air` (the wind at the height, then the turbulence stepped at the
height and the last tick's airspeed), the State of the tick's state and controls in that air, then
:meth:`Flight.advance` (one airframe step, or the reason the airframe stays frozen). The step is RK4, or with
``config.integrator = "ab2"`` the one-evaluation scheme of :mod:`simulator.integrators`, whose history
the Flight carries from tick to tick (:attr:`Flight.history`).
"""

from __future__ import annotations

import math
from functools import partial
from typing import TYPE_CHECKING

from simulator import airframe
from simulator.aircraft import load_aircraft
from simulator.flaps import configured, flaps_of
from simulator.gear import crash_reason
from simulator.integrators import Ab2History, check_integrator
from simulator.loop import tick_period_ns
from simulator.messages import Controls
from simulator.rigid_body import rotate_ned_to_body
from simulator.trim import TrimResult, trim_straight_level
from simulator.turbulence import gust_to_body
from simulator.turbulence_command import TurbulenceSwitch
from simulator.wind import SteadyWind, WindComponent, WindField

if TYPE_CHECKING:
    from simulator.sim_node import SimConfig

State = tuple[float, ...]


class Flight:
    """The model, start, air and step of one run configuration (see the module docstring).

    ``trim`` is the start as trimmed (still air when ``config.start_air_relative``); the run flies
    :meth:`initial_state`. ``turbulence`` is the live-switchable generator (its command is the sim's).
    ``wind`` is the configured wind (``configured_wind``) plus the gusts a pilot script added
    (:meth:`add_wind`).
    """

    def __init__(self, config: SimConfig) -> None:
        from simulator.sim_node import state_message  # the node module imports this one

        self.config = config
        self.model = configured(load_aircraft(config.aircraft), config.flap_deg)
        self.dt_ns = tick_period_ns(config.rate_hz)
        self.dt_s = self.dt_ns * 1e-9
        self.step, self.state_message = airframe.step, state_message
        self.integrator = check_integrator(config.integrator)
        if config.earth == "wgs84":
            if self.integrator != "rk4":
                raise ValueError(f"integrator {self.integrator!r} flies the flat Earth only; 'wgs84' is RK4")
            from simulator import round_earth

            self.step = partial(round_earth.step_local, origin_lat_lon_deg=config.origin_lat_lon_deg)
            self.state_message = round_earth.state_message
        self.trim: TrimResult = config.start or trim_straight_level(
            self.model, config.altitude_m, config.tas_mps
        )
        self.configured_wind = WindField((SteadyWind(tuple(config.wind_ned_mps)), *config.wind))
        self.wind = self.configured_wind
        self.turbulence = TurbulenceSwitch(
            airframe.wingspan_m(self.model),
            self.dt_s,
            config.turbulence,
            config.turbulence_model,
            config.seed,
        )
        self.gear = airframe.landing_gear(self.model)
        self.flaps = flaps_of(self.model)
        """The aircraft's flaps (None: it has none); their position and lever, :meth:`flap_position`."""
        self.start_flap_rad = getattr(self.model, "flap_rad", 0.0)
        """Where the run starts the flaps and their lever, rad (the model's own; 0 without flaps)."""
        self.flap_rad = self.flap_lever_rad = self.start_flap_rad
        self.history: Ab2History | None = None
        """With ``config.integrator == "ab2"``: the last step's AB2 history (None: the next step starts
        with RK4); it names the state it is valid at, so a reset or a frozen airframe starts again."""

    def add_wind(self, component: WindComponent) -> None:
        """Add ``component`` (a pilot script's gust, which starts at its own time) to the run's wind from
        now on; :meth:`reset_wind` takes every addition away. A run without additions flies exactly the
        configured wind (what re-simulation rebuilds)."""
        self.wind = WindField((*self.wind.components, component))

    def reset_wind(self) -> None:
        """Back to the configured wind (a reset of the run)."""
        self.wind = self.configured_wind

    def flap_position(self, lever_deg: float | None) -> float | None:
        """The flaps' position this tick (rad; None for an aircraft without flaps), then moved one tick
        towards the lever (``lever_deg``, deg: the pilot's this tick; None leaves it where it was) as
        :meth:`simulator.flaps.Flaps.moved` moves them."""
        flaps = self.flaps
        if flaps is None:
            return None
        if lever_deg is not None and math.isfinite(lever_deg):
            self.flap_lever_rad = math.radians(lever_deg)
        position = self.flap_rad
        if position != self.flap_lever_rad:
            self.flap_rad = flaps.moved(position, self.flap_lever_rad, self.dt_s)
        return position

    def reset_flaps(self) -> None:
        """Flaps and lever back where the run started them (a reset of the run)."""
        self.flap_rad = self.flap_lever_rad = self.start_flap_rad

    def initial_state(self) -> State:
        """The airframe state of tick 0 and of every reset: the start, with the configured mean wind of
        t = 0 added to its body velocity when the start is relative to the air."""
        x = self.trim.state
        if not self.config.start_air_relative:
            return x
        wind_body = rotate_ned_to_body(x[6:10], self.configured_wind.velocity_ned_mps(0.0, -x[2]))
        return (*x[:3], *(a + b for a, b in zip(x[3:6], wind_body, strict=True)), *x[6:])

    def start_tas_mps(self, x: State, controls: Controls) -> float:
        """True airspeed (m/s) of the start ``x`` in the mean wind of t = 0 (no turbulence stepped)."""
        air = airframe.AirMotion(self.configured_wind.velocity_ned_mps(0.0, -x[2]))
        return airframe.outputs(self.model, x, controls, air).tas_mps

    def air(self, t_s: float, x: State, tas_mps: float) -> airframe.AirMotion:
        """The air's motion this tick (once per tick): the wind at the height, then the turbulence
        stepped at the height and the last tick's airspeed ``tas_mps`` (m/s), turned into body axes from
        the specification's (mean-wind axes near the ground). Flat Earth: ground at d = 0."""
        h_agl_m = -x[2]
        wind = self.wind.velocity_ned_mps(t_s, h_agl_m)
        generator = self.turbulence.generator
        if generator is None:
            return airframe.AirMotion(wind)
        gust = gust_to_body(generator.step(h_agl_m, tas_mps), h_agl_m, x[6:10], wind)
        return airframe.AirMotion.from_gust(wind, gust)

    def advance(self, x: State, controls: Controls, air: airframe.AirMotion) -> tuple[State, str]:
        """``(next state, "")`` after one tick under ``controls`` (wheel brakes included), or
        ``(x, reason)`` when the step would leave the airframe non-finite or crashed (the sim then holds
        it there: frozen)."""
        if self.integrator == "ab2":
            x_next, history = airframe.step_ab2(
                self.model, x, controls, self.dt_s, air, controls.brake, self.history
            )
        else:
            x_next, history = self.step(self.model, x, controls, self.dt_s, air, controls.brake), None
        self.history = history  # valid at x_next only: a held (frozen) x starts the next step again
        if not airframe.is_finite(x_next):
            return x, "airframe state became non-finite; holding the last finite state"
        if reason := crash_reason(self.gear, x, x_next, self.dt_s):
            return x, reason
        return x_next, ""
