"""make_algorithm with parameters: the named fields replaced, as the dataclass expects, each error naming
the field (and, for an unknown one, the algorithm and the known fields)."""

from __future__ import annotations

import numpy as np
import pytest

from cueing.washout import (
    ClassicalParameters,
    MpcParameters,
    NeutralWashout,
    OptimalParameters,
    make_algorithm,
    washout_parameters,
)


def test_the_given_fields_are_replaced_and_the_others_keep_their_defaults() -> None:
    classical = make_algorithm("classical", {"angular_rate_scale": [1, 0.58, 0.14], "tilt_zeta": 1})
    params = classical.params
    assert isinstance(params.angular_rate_scale, np.ndarray)
    np.testing.assert_array_equal(params.angular_rate_scale, [1.0, 0.58, 0.14])
    assert params.tilt_zeta == 1.0 and isinstance(params.tilt_zeta, float)
    np.testing.assert_array_equal(params.specific_force_scale, ClassicalParameters().specific_force_scale)
    optimal = make_algorithm("optimal", {"position_weight": 3})
    assert optimal.params == OptimalParameters(position_weight=3.0)
    mpc = make_algorithm("mpc", {"horizon_steps": 6, "position_limit": [0.1] * 6, "solver": "slsqp"})
    assert mpc.params.horizon_steps == 6 and mpc.params.solver == "slsqp"
    np.testing.assert_array_equal(mpc.params.position_limit, [0.1] * 6)
    np.testing.assert_array_equal(
        make_algorithm("classical", {}).params.angular_rate_scale, [0.07, 0.58, 0.14]
    )
    assert isinstance(make_algorithm("neutral", None), NeutralWashout)


def test_the_parameters_change_what_the_algorithm_commands() -> None:
    """A roll rate step: the rotational channel scaled 1.0 rolls the platform ≈ 14× the default's 0.07."""
    rolls = []
    for parameters in (None, {"angular_rate_scale": [1.0, 0.58, 0.14]}):
        washout = make_algorithm("classical", parameters)
        state = washout.initial_state()
        for _ in range(10):
            command = washout.step(state, (0.0, 0.0, -9.80665), (0.1, 0.0, 0.0), 1 / 60)
        rolls.append(command.pose[3])
    assert rolls[1] == pytest.approx(rolls[0] / 0.07, rel=1e-6) and rolls[1] > 0.01


@pytest.mark.parametrize(
    ("name", "parameters", "complaints"),
    [
        (
            "classical",
            {"roll_scale": 1.0},
            ["classical washout", "'roll_scale'", "known: specific_force_scale"],
        ),
        ("optimal", {"angular_rate_scale": [1, 1, 1]}, ["optimal washout", "known: perceived_force_weight"]),
        ("classical", {"angular_rate_scale": [1.0, 0.5]}, ["field angular_rate_scale must be (3,)"]),
        ("classical", {"angular_rate_scale": [1.0, float("nan"), 0.1]}, ["angular_rate_scale", "finite"]),
        ("classical", {"angular_rate_scale": 1.0}, ["field angular_rate_scale must be a list of numbers"]),
        ("classical", {"angular_rate_scale": [1.0, "a", 0.1]}, ["angular_rate_scale must be a list"]),
        ("classical", {"tilt_zeta": -1.0}, ["field tilt_zeta must be > 0"]),
        ("classical", {"tilt_zeta": True}, ["field tilt_zeta must be a number, not True"]),
        ("optimal", {"rate_weight": float("inf")}, ["field rate_weight must be a positive number"]),
        ("mpc", {"horizon_steps": 2.5}, ["field horizon_steps must be an integer"]),
        ("mpc", {"horizon_steps": 500}, ["field horizon_steps must be an integer in 1..100"]),
        ("mpc", {"rate_limit": [1.0, 1.0, 1.0]}, ["field rate_limit must be 6 positive numbers"]),
        ("mpc", {"solver": "cvx"}, ["field solver must be one of"]),
        ("neutral", {"tilt_zeta": 1.0}, ["'neutral' takes no parameters", "tilt_zeta"]),
        ("wobbly", {"tilt_zeta": 1.0}, ["unknown cueing algorithm 'wobbly'"]),
    ],
)
def test_a_bad_parameter_is_a_value_error_naming_it(
    name: str, parameters: dict, complaints: list[str]
) -> None:
    with pytest.raises(ValueError) as info:
        make_algorithm(name, parameters)
    for complaint in complaints:
        assert complaint in str(info.value), str(info.value)


def test_washout_parameters_builds_the_dataclass_without_the_algorithm() -> None:
    params = washout_parameters("mpc", {"block_s": 0.2})
    assert isinstance(params, MpcParameters) and params.block_s == 0.2
    assert params.horizon_steps == MpcParameters().horizon_steps
