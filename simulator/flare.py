"""The flare and landing of the hand-flown ILS: what the glide-slope task asks of the pitch loop from the
flare height down to the runway, and of both loops once on it.

Heights are of the lowest wheel above the runway (m, the ground at h = 0: flat Earth), from the State's
position and attitude and the gear's contact points in body axes (:attr:`simulator.gear.GearLeg.
position_body_m`, struts extended): what a pilot judges looking at the runway, not the CG's height.

* Flare (the lowest wheel at ``flare_height_m`` or below, latched): the sink rate asked for falls
  exponentially with the height towards a touchdown at ``TOUCHDOWN_SINK_MPS``, ḣ_ref = −(h + h_aim)/τ
  (the classic exponential flare: h decays towards −h_aim with time constant τ). τ and h_aim are set
  when the flare starts so that ḣ_ref starts at the glide slope's descent rate v_gs (at the ground
  speed along the runway then) and ends at the touchdown sink: τ = h_f/(v_gs − v_td), h_aim = v_td·τ.
  The pitch attitude asked for (change from trim) is the path's change, the angle of attack's as the
  aircraft slows and a PI correction of the path error:
  Δθ = (γ_ref − γ_trim) + (α_V − α_trim) + K·(e + ∫e dt/T_I), e = γ_ref − γ, with γ the sink rate over
  the airspeed, α_V = α0 + (α_trim − α0)·(V_trim/V)² (the weight's lift at the lower speed: CL ∝ α − α0,
  α0 the angle of attack of no lift, which the pilot knows from the attitudes the aircraft flies at two
  speeds, :func:`zero_lift_alpha_rad`; with α0 = 0, as first written, the flaps' lift at α = 0 put the
  flapped C172 on its nosewheel first, pitch 3.2° at 0.80 m/s), K =
  ``FLARE_PATH_GAIN``, T_I = ``FLARE_INTEGRAL_TIME_S``. K is small because the path loop closes around
  the attitude loop: γ follows θ through the airframe's lag T_θ2 (0.7 s on the C172 at 33 m/s), and at
  K = 1–2 the flare set the attitude loop oscillating at its crossover (3.7 rad/s, a tail strike at
  K = 2; our runs). The attitude asked for stays ``TAIL_CLEARANCE_RAD`` below the one that puts the tail
  on the runway (:func:`tail_strike_pitch_rad`; the pilot knows where its tail is), here and landed.
* Landed (a wheel at ``ON_GROUND_M`` or below, latched: a bounce does not start the approach again):
  the pitch attitude held at touchdown, then the nose lowered at ``NOSE_LOWERING_RATE_RADPS`` while a
  wheel is on the runway (in a bounce the pilot holds the attitude rather than fly the aircraft into
  the runway nosewheel first), never below the attitude the aircraft has (the pilot lowers the nose,
  it does not push it into the runway: once the nosewheel is down the attitude asked for is the one it
  has); wings level; and the pedals steer (nosewheel and rudder) along the centre line: heading asked
  for = the runway's − K_y·y (y right of the centre line, limited to ``STEERING_INTERCEPT_MAX_RAD``).
* Pedals, from the flare on: pedal = K_ψ·(e + ∫e dt/T_I) − K_r·r, e the heading asked for less the
  nose's, r the body yaw rate (the pilot damps the yaw it sees): in
  the flare the runway's, so a crosswind's crab is taken out before touchdown while the localiser's bank
  loop, still flying the ground track, lowers the upwind wing (the wing-low, upwind-wheel-first
  crosswind landing; tests/simulator/test_manoeuvre_scripts.py flies 10 kt of it); then on the runway
  the steering above, continuous with it. Gains ours (``STEERING_HEADING_GAIN``,
  ``STEERING_YAW_RATE_GAIN_S``, ``STEERING_INTEGRAL_TIME_S``, ``STEERING_CENTRE_LINE_RAD_PER_M``). The
  brakes are the script's (``brake`` inputs, e.g. ``on_event = "touchdown"``).

The throttle is the script's too: ``simulator/data/scripts/ils-landing.toml`` disengages the autothrottle
at a ``height_below_m`` trigger, takes the power back to 0.16 there (about 40 % of the approach's) and
closes it at touchdown (``on_event``): a power-on flare, the technique for turbulent air (more control of
the sink in gusts and downdraughts, little float; the FAA's Airplane Flying Handbook [recalled]). With the
throttle closed at 7 m instead, the flare at idle bled the speed in gusts and dropped the C172 in from the
float: light turbulence, seeds 11-20, first touchdowns 0.20-1.60 m/s, median 0.94, one bounced, and
seeds 21-30 0.43-1.54, median 1.08, none bounced; with the power-on flare 0.39-1.08, median 0.69, none
bounced, and 0.33-1.33, median 0.82, one bounced (seed 30: 0.34 m/s, then 1.23 m/s 1.3 s later); still
air 0.33 m/s against 0.49. Other power settings at 7 m, seeds 11-20: 0.11, 0.47-1.33 m/s, median 0.67,
none bounced; 0.21, 0.20-0.86, median 0.63, two bounced; a ramp from the trim to idle over 6 s,
0.13-1.50, median 0.87, two bounced (``bench/bench_landing.py --pilot SCRIPT``). Those figures are the
pilot's at its trim's gain; with its gain and lead adapted to the speed (:mod:`simulator.speed_schedule`)
the power-on flare lands seeds 11-20 at 0.34-0.96 m/s, median 0.67, one bounced (seed 17: 0.60 m/s, then
0.11 m/s 0.6 s later), seeds 21-30 at 0.26-1.30, median 0.87, one bounced (seed 30: 0.33 m/s, then 1.21
m/s 1.3 s later), still air at 0.34 m/s (its gain alone adapted: 0.45-0.96, median 0.73, one bounced;
0.24-1.38, median 0.89, none; 0.31 m/s).

The touchdown speed is not the flare's: the flare ends where the height does, at whatever airspeed a gust
leaves. With the throttle closed at 7 m, in light turbulence (``bench/bench_landing.py``, seeds 11-20; since
the C172 has JSBSim's products of inertia, its CYp, CYr and Clr tables in α, its elevator's and sideslip's
drag, its propeller's torque, P-factor and gyroscopic moment with the CG off the centre line, the pedals'
yaw-rate damping, and the yaw gust that turns with the lateral gust in the scenario's headwind) one of ten
bounces, a wheel touching down twice: seed 17 at 27.7 m/s TAS skips on its left main (0.24 m/s, then 0.15 m/s
0.28 s later); seed 15 at 29.7 m/s (1.4 Vs, Vs 21.2 m/s with the flaps at 30°) comes down on its nose wheel
1.0 s after its right main (pitch 5.0° to 1.9°); first touchdowns 0.20-1.60 m/s, median 0.94, pitch 4.1-6.1°,
banked 4.9° at most, the nose within 2.7° of the runway heading (before that yaw gust, which had kept its
sign while the headwind turned the lateral gust, 0.13-1.62 m/s, median 0.93, banked up to 8.0°: seed 13
rocked from its right main wheel onto the left and back; before the yaw-rate damping 0.16-1.64 m/s, median
0.97, the nose up to 11.3° off; with the propeller's out: 0.19-1.63 m/s, median 0.96, the same three; the
elevator's drag bleeds the speed in the flare: before it, 0.28-1.43 m/s, median 0.62, at 3.3-4.2°, and four
touched down again, the three fastest, 28.6-30.0 m/s, and one rocking; at that pitch, at or below the 3.5° of
all three wheels on the runway, the wing at 29 m/s still lifts about the weight, and a pilot lowering the
nose gained nothing: tried, no change; with the pitch pilot of the law's gain, before it kept its gain
margin, the four fastest skipped 0.1-0.2 m). JSBSim's c172p struts are overdamped, ζ ≈ 2: lift, not the gear,
lifts it off. Tried and not kept: a hold-off (no descent below 0.1-0.3 m while faster than 1.15-1.25 Vs)
stops the skips but lands at 1.0-1.7 m/s (median 1.33; still air 1.03 against 0.39): at idle near the stall
the attitude loop arrests the sink too slowly; holding the flare's last attitude or the stick after touchdown
instead of the attitude then: 5 and 5-6 of 10 skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from simulator.aircraft import AircraftModel
from simulator.gear import LandingGear, point_height_m
from simulator.messages import State
from simulator.rigid_body import Vec3
from simulator.runway import Runway
from simulator.trim import TrimResult, trim_straight_level

TOUCHDOWN_SINK_MPS = 0.3
"""Sink rate the flare ends at (m/s): a smooth light-aircraft landing is 1–2 ft/s (0.3–0.6 m/s; ours, a
pilot's figure, recalled)."""
FLARE_PATH_GAIN = 0.5
"""Pitch-attitude change asked per unit error of the path angle in the flare (rad/rad; ours)."""
FLARE_INTEGRAL_TIME_S = 0.5
"""Integral time of the flare's path correction (s; ours): the back pressure held and added to until
the sink is what the flare asks. 1 s was enough until the C172's moments were taken about JSBSim's
reference point with the elevator in the slipstream; then the back pressure came too late, the sink
stayed at 0.55 m/s for the flare's last second (still air) and 7 of 10 turbulent landings bounced.
At 0.5 s: 0.39 m/s in still air, 4 of 10 bounced; 0.3 s: 0.32 m/s, 5 bounced (``bench/bench_landing.py``,
seeds 11-20; since the pitch pilot keeps its gain margin, at 0.5 s: 0.43 m/s, 3 of 10; since CYp, CYr
and the flaps' lateral changes, 4 of 10, one of them rocking from one main wheel onto the other; since the
products of inertia, the tables in α and the elevator's and sideslip's drag: 0.48 m/s, 3 of 10)."""
NOSE_LOWERING_RATE_RADPS = math.radians(2.0)
"""How fast the pilot lowers the nose onto the runway after touchdown (rad/s; ours)."""
ON_GROUND_M = 0.02
"""Height of the lowest wheel (m) at or below which the pilot takes the aircraft as landed."""
STEERING_HEADING_GAIN = 5.0
"""Pedal (normalised) per rad of heading error, from the flare on (ours). In the air the rudder holds the
nose against the sideslip the crosswind gives once the crab is out, δr/β = −Cnβ/Cnδr (1.37 on the C172,
a 9° crab asks 12° of its 16°), hence the gain and the integral; on the runway the nosewheel (10° at full
pedal, 1.65 m ahead of the mains) adds V·tan(10°)/1.65 m of yaw rate per unit pedal. 3.0 before the
yaw-rate term (``STEERING_YAW_RATE_GAIN_S``), which lets it be higher."""
STEERING_YAW_RATE_GAIN_S = 3.0
"""Pedal (normalised) against each rad/s of body yaw rate, from the flare on (ours): the pilot damps the
yaw it sees. Without it the heading's PI loop took the C172's Dutch roll in the flare (flaps 30, 33 m/s,
wings held level) from ζ 0.27 to 0.08, and in light turbulence the nose swung ±11° at touchdown (seed
18: r 10°/s RMS over the last 4 s; on the rollout 2–7°/s RMS); with it and the heading gain at 5, ζ 0.44,
the nose within 3.4° of the runway at every touchdown of seeds 11–20 (1.5–4.4°/s), the rollout's yaw
rate 0.3–1.1°/s RMS, and the crosswind's de-crab to 0.4° (``bench/bench_landing.py``;
tests/simulator/test_manoeuvre_scripts.py)."""
STEERING_INTEGRAL_TIME_S = 1.0
"""Integral time of the pedals' heading correction (s; ours): the rudder a steady crosswind needs."""
STEERING_CENTRE_LINE_RAD_PER_M = 0.01
"""Heading change asked per metre off the centre line on the runway (rad/m): y/ψ ≈ V/s, a crossover at
0.25 rad/s at 25 m/s, well below the heading loop's (ours)."""
STEERING_INTERCEPT_MAX_RAD = math.radians(6.0)
"""Largest heading off the runway's the steering asks for to regain the centre line."""


TAIL_CLEARANCE_RAD = math.radians(2.0)
"""How far below the attitude that puts the tail on the runway the pilot keeps its own (rad; ours)."""
ZERO_LIFT_SPEED_RATIO = 0.8
"""The second, slower trim :func:`zero_lift_alpha_rad` takes, as a share of the first's speed."""


def tail_strike_pitch_rad(gear: LandingGear) -> float:
    """The pitch attitude (rad) at which a structure point aft of the wheels touches the runway with the
    rearmost wheels on it, wings level, struts extended: tan θ = (z_wheel − z_point)/(x_wheel − x_point),
    body axes (10.3° on the C172: its tail skid); π/2 without such a point."""
    x_wheel, _, z_wheel = min((leg.position_body_m for leg in gear.legs), key=lambda p: p[0])
    angles = [math.atan2(z_wheel - z, x_wheel - x) for _, (x, _, z) in gear.structure_body_m if x < x_wheel]
    return min(angles, default=0.5 * math.pi)


def zero_lift_alpha_rad(model: AircraftModel, trim: TrimResult) -> float:
    """The angle of attack of no lift (rad), from the level trims at ``trim``'s altitude and speed and at
    :data:`ZERO_LIFT_SPEED_RATIO` of that speed: CL ∝ α − α0 ∝ 1/V² (lift = weight; the trim elevator's
    lift included). On the C172 at 100 m, 33.4 m/s: −6.6° with the flaps at 30°, −2.8° with them up
    (CL0 over CLα alone: −6.5° and −2.7°)."""
    altitude_m, speed_mps = -trim.state[2], math.hypot(*trim.state[3:6])
    alpha_1 = trim_straight_level(model, altitude_m, speed_mps).alpha_rad
    alpha_2 = trim_straight_level(model, altitude_m, ZERO_LIFT_SPEED_RATIO * speed_mps).alpha_rad
    k = 1.0 / ZERO_LIFT_SPEED_RATIO**2
    return (k * alpha_1 - alpha_2) / (k - 1.0)


@dataclass
class Flare:
    """The flare and landing of one loop of the glide-slope task (module doc); ``update`` each tick."""

    flare_height_m: float
    legs_body_m: tuple[Vec3, ...]
    gamma_trim_rad: float
    alpha_trim_rad: float
    tas_trim_mps: float
    zero_lift_alpha_rad: float = 0.0
    """The angle of attack of no lift, rad: the weight's α at a speed is α0 + (α_trim − α0)(V_trim/V)²."""
    max_pitch_rad: float = 0.5 * math.pi
    """Highest pitch attitude asked for, rad: the tail-strike attitude less ``TAIL_CLEARANCE_RAD``."""
    time_constant_s: float | None = None
    """τ of the exponential flare, s; None before the flare."""
    aim_m: float = 0.0
    path_integral_rad: float = 0.0
    """∫(γ_ref − γ) dt/T_I since the flare started (rad)."""
    last_t_s: float | None = None
    touchdown_pitch_rad: float | None = None
    """Pitch attitude at touchdown (rad); None before it."""
    on_ground_s: float = 0.0
    """Time with a wheel on the runway since touchdown (s): a bounce's flight does not count."""
    update_t_s: float | None = None
    steering_t_s: float | None = None
    steering_integral_rad: float = 0.0
    """∫(heading error) dt/T_I of the pedals since the flare started (rad)."""

    def reset(self) -> None:
        """Back on the approach (a reset of the run)."""
        self.time_constant_s, self.aim_m, self.touchdown_pitch_rad = None, 0.0, None
        self.path_integral_rad, self.last_t_s, self.on_ground_s, self.update_t_s = 0.0, None, 0.0, None
        self.steering_t_s, self.steering_integral_rad = None, 0.0

    @property
    def flaring(self) -> bool:
        """In the flare, not yet on the runway."""
        return self.time_constant_s is not None and self.touchdown_pitch_rad is None

    @property
    def landed(self) -> bool:
        """On the runway (since the touchdown, bounces included)."""
        return self.touchdown_pitch_rad is not None

    def wheel_height_m(self, state: State) -> float:
        """Height of the lowest wheel above the runway, m (the State's pose as the airframe's state)."""
        pose = (*state.position_ned_m, 0.0, 0.0, 0.0, *state.q_body_to_ned)
        return min(point_height_m(pose, leg) for leg in self.legs_body_m)

    def update(self, t_s: float, state: State, glide_slope_descent_mps: float) -> None:
        """Start the flare or take the touchdown when the State says so (``glide_slope_descent_mps``:
        the descent rate the glide slope asks at the present ground speed, m/s down)."""
        height = self.wheel_height_m(state)
        step_s = 0.0 if self.update_t_s is None else max(t_s - self.update_t_s, 0.0)
        self.update_t_s = t_s
        if self.landed:
            self.on_ground_s += step_s if height <= ON_GROUND_M else 0.0
        elif height <= ON_GROUND_M:
            self.touchdown_pitch_rad = state.euler_rad[1]
        elif self.time_constant_s is None and height <= self.flare_height_m:
            excess = max(glide_slope_descent_mps - TOUCHDOWN_SINK_MPS, 0.1)
            self.time_constant_s = self.flare_height_m / excess
            self.aim_m = TOUCHDOWN_SINK_MPS * self.time_constant_s

    def flare_pitch_change_rad(self, t_s: float, state: State) -> float:
        """In the flare: the pitch-attitude change from trim asked for (rad, module doc)."""
        assert self.time_constant_s is not None
        speed = max(state.tas_mps, 1.0)
        climb_ref = -(self.wheel_height_m(state) + self.aim_m) / self.time_constant_s
        gamma_ref = math.asin(max(-1.0, min(1.0, climb_ref / speed)))
        gamma = math.asin(max(-1.0, min(1.0, -state.v_ned_mps[2] / speed)))
        alpha0 = self.zero_lift_alpha_rad  # the weight's lift, slower: CL ∝ (α − α0) ∝ 1/V²
        alpha = alpha0 + (self.alpha_trim_rad - alpha0) * (self.tas_trim_mps / speed) ** 2
        if self.last_t_s is not None and t_s > self.last_t_s:
            self.path_integral_rad += (gamma_ref - gamma) * (t_s - self.last_t_s) / FLARE_INTEGRAL_TIME_S
        self.last_t_s = t_s
        correction = FLARE_PATH_GAIN * (gamma_ref - gamma + self.path_integral_rad)
        change = gamma_ref - self.gamma_trim_rad + alpha - self.alpha_trim_rad + correction
        return min(change, self.max_pitch_rad - self.gamma_trim_rad - self.alpha_trim_rad)

    def landed_pitch_rad(self, state: State) -> float:
        """On the runway: the pitch attitude asked for (rad), the touchdown's lowered (module doc)."""
        assert self.touchdown_pitch_rad is not None
        lowered = self.touchdown_pitch_rad - NOSE_LOWERING_RATE_RADPS * self.on_ground_s
        return min(max(state.euler_rad[1], lowered), self.max_pitch_rad)

    def steering_pedal(self, t_s: float, state: State, runway: Runway) -> float:
        """From the flare on: the pedal (normalised, + right) that turns the nose onto the runway's heading
        (the crab taken out in the air), then steers along the centre line on the runway (module doc)."""
        offset = 0.0
        if self.landed:
            _, right_m = runway.along_across_m(state.position_ned_m)
            limit = STEERING_INTERCEPT_MAX_RAD
            offset = max(-limit, min(limit, STEERING_CENTRE_LINE_RAD_PER_M * right_m))
        error = math.remainder(runway.heading_rad - offset - state.euler_rad[2], 2 * math.pi)
        if self.steering_t_s is not None:
            self.steering_integral_rad += error * (t_s - self.steering_t_s) / STEERING_INTEGRAL_TIME_S
        self.steering_t_s = t_s
        damping = STEERING_YAW_RATE_GAIN_S * state.omega_body_radps[2]
        return max(-1.0, min(1.0, STEERING_HEADING_GAIN * (error + self.steering_integral_rad) - damping))
