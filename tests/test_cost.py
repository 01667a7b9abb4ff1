import math

import numpy as np
import pytest

from aerocover import CostModel, FlightModel, InputError, evaluate, flight_time


def test_turns_are_split_by_angle():
    # moves E, E, SE, S, W, NW, NE: turns 45, 45, 90, 45, 90, then SE -> ... by hand
    path = [[0, 0], [0, 1], [0, 2], [1, 3], [2, 3], [2, 2], [1, 1], [0, 2]]
    b = evaluate(path)
    assert b.turns_by_angle == {45: 3, 90: 2, 135: 0}
    assert b.turns == 5
    # a 135-degree turn: E then SW
    assert evaluate([[0, 0], [0, 1], [1, 0]]).turns_by_angle == {45: 0, 90: 0, 135: 1}


def test_weighted_objective_is_the_papers_equation_one():
    cost = CostModel(objective="weighted", psi=(1.0, 2.5, 4.0), k1=2.0, k2=3.0)
    path = [[0, 0], [0, 1], [1, 1], [1, 0]]  # two 90-degree turns
    b = evaluate(path, cost)
    assert b.weighted == pytest.approx(2.0 * (2.5 + 2.5) + 3.0)
    assert b.value == b.weighted


def test_length_counts_diagonals_as_sqrt_two():
    b = evaluate([[0, 0], [1, 1], [1, 2]], CostModel(cell_size=(4.0, 4.0)))
    assert b.length == pytest.approx(1 + math.sqrt(2))
    assert b.length_m == pytest.approx(4 * (1 + math.sqrt(2)))


def test_straight_flight_is_a_trapezoid():
    # the point-mass model: 5 s to reach 5 m/s over 12.5 m, the same to stop, 75 m cruise in 15 s
    model = FlightModel()
    assert flight_time(np.array([[0.0, 0.0], [100.0, 0.0]]), model) == pytest.approx(25.0)
    # too short to reach cruise: a triangle, v_peak = sqrt(a * L)
    assert flight_time(np.array([[0.0, 0.0], [4.0, 0.0]]), model) == pytest.approx(2 * 2.0)


def test_compact_and_per_cell_timing_of_one_line():
    # ten 15 m cells on a line: one leg when compact, ten legs per cell (ArduPilot SITL: 36.0 s and 46.5 s)
    line = np.column_stack((np.arange(11) * 15.0, np.zeros(11)))
    assert flight_time(line) == pytest.approx(36.0, abs=0.5)
    assert flight_time(line, waypoints="per-cell") == pytest.approx(46.5, abs=0.5)
    assert flight_time(line, FlightModel(), "per-cell") == pytest.approx(flight_time(line, FlightModel()))


@pytest.mark.parametrize("angle, keep", [(45, 0.74), (90, 0.496), (135, 0.0)])
def test_corner_loss_on_long_legs_is_one_minus_keep_squared(angle, keep):
    model = FlightModel()
    leg = 500.0
    t = math.radians(angle)  # heading change from +x to (cos t, sin t)
    corner = np.array([[0.0, 0.0], [leg, 0.0], [leg + leg * math.cos(t), leg * math.sin(t)]])
    straight = flight_time(np.array([[0.0, 0.0], [2 * leg, 0.0]]), model)
    loss = flight_time(corner, model) - straight
    assert loss == pytest.approx((1 - keep) ** 2 * model.speed / model.accel, rel=1e-6)


def test_time_objective_prefers_fewer_stops():
    cost = CostModel(objective="time", cell_size=(10.0, 10.0))
    u_turn = evaluate([[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]], cost)
    assert u_turn.value == u_turn.flight_time_s
    assert u_turn.flight_time_s > flight_time(np.array([[0.0, 0.0], [60.0, 0.0]]))


def test_surrogate_weights_match_the_documented_losses():
    w = CostModel(objective="time", flight=FlightModel()).turn_weights()
    assert w[1:4] == pytest.approx([0.338, 1.27008, 5.0], rel=1e-3)
    # ArduPilot: the corner between long legs and the speed cap of a one-cell leg (10 m cells)
    auto = CostModel(objective="time").flight
    w = CostModel(objective="time").turn_weights()
    assert w == pytest.approx(auto.corner_cost(np.array([0.0, 45, 90, 135, 180])) + np.array([0] + [auto.waypoint_cost(10.0)] * 4))
    assert 0 < w[1] < w[2] < w[3] < w[4]
    assert CostModel(objective="turns").turn_weights().tolist() == [0, 1, 1, 1, 1]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"objective": "distance"},
        {"psi": (2.0, 1.0, 3.0)},
        {"k1": 3.0, "k2": 2.0},
        {"cell_size": (0.0, 1.0)},
    ],
)
def test_bad_cost_models_are_rejected(kwargs):
    with pytest.raises(InputError):
        CostModel(**kwargs)


def test_non_unit_moves_are_rejected():
    with pytest.raises(InputError, match="not a unit move"):
        evaluate([[0, 0], [0, 2]])
