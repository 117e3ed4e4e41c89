"""Hand-worked robustness values (drone task of DESIGN.md §4 and small signals), errors, batches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stmpc.errors import SpecError
from stmpc.semantics import (
    always_value,
    eventually_value,
    part_robustness,
    remaining_robustness,
    remaining_robustness_batch,
    remaining_robustness_offset,
    state_trace,
    subtask_robustness,
    task_robustness,
    task_robustness_batch,
    until_value,
)
from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    Predicate,
    Task,
    Until,
    UntilPrime,
)
from stmpc.spec.normal_form import normalize


def z_in(lo: float, hi: float) -> And:
    """``z ∈ [lo, hi]`` over the drone state ``[z, v_z]``."""
    return And((Predicate((1.0, 0.0), lo, f"z >= {lo}"), Predicate((-1.0, 0.0), -hi, f"z <= {hi}")))


A1, A2, A31, A32 = z_in(12, 14), z_in(5, 15), z_in(13, 23), z_in(11, 15)
DRONE = Task(
    (
        Eventually(Interval(0, 8), A1),
        Always(Interval(0, 8), A2),
        UntilPrime(Interval(12, 20), A31, A32),
    )
)

# z_t, t = 0..20; the velocity column is irrelevant to every predicate.
Z_B = [6, 7, 8, 9, 10, 11, 12, 13, 13, 13, 13, 13, 13.5, 15, 16, 17, 16, 15, 14, 13, 12]


def drone_states(z: list[float]) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.column_stack([np.asarray(z, dtype=float), rng.uniform(-5, 5, len(z))])


# --------------------------------------------------------------------------- drone, by hand
def test_drone_constant_altitude_13():
    # F: min(13-12, 14-13) = 1; G: min(8, 2) = 2; U': keep min(0, 10) = 0 at every instant,
    # reach 2, so every witness gives min(2, 0) = 0.  Task: min(1, 2, 0) = 0.
    states = drone_states([13.0] * 21)
    assert part_robustness(DRONE.parts[0], states) == pytest.approx(1.0)
    assert part_robustness(DRONE.parts[1], states) == pytest.approx(2.0)
    assert part_robustness(DRONE.parts[2], states) == pytest.approx(0.0)
    assert task_robustness(DRONE, states) == pytest.approx(0.0)


def test_drone_climb_hover_overshoot():
    # F[0,8] A1: z = 13 at t = 7, 8 gives 1.  G[0,8] A2: z_0 = 6 gives min(1, 9) = 1.
    # U'[12,20]: keep ρ1 = min(z−13, 23−z), reach ρ2 = min(z−11, 15−z) at t = 12..20:
    #   z    13.5  15  16  17  16  15  14  13  12
    #   ρ1    0.5   2   3   4   3   2   1   0  −1   cummin: .5 .5 .5 .5 .5 .5 .5 0 −1
    #   ρ2    1.5   0  −1  −2  −1   0   1   2   1   min:    .5  0 −1 −2 −1  0 .5 0 −1
    # so U' = 0.5 (witness 12 or 18), and the task is min(1, 1, 0.5) = 0.5.
    states = drone_states(Z_B)
    assert part_robustness(DRONE.parts[0], states) == pytest.approx(1.0)
    assert part_robustness(DRONE.parts[1], states) == pytest.approx(1.0)
    assert part_robustness(DRONE.parts[2], states) == pytest.approx(0.5)
    assert task_robustness(DRONE, states) == pytest.approx(0.5)


def test_drone_plain_until_needs_keep_from_zero():
    # U[12,20] keeps A3_1 from instant 0, where z_0 = 6 gives ρ1 = 6 − 13 = −7.
    states = drone_states(Z_B)
    until = Task((Until(Interval(12, 20), A31, A32),))
    assert task_robustness(until, states) == pytest.approx(-7.0)


def test_drone_leaving_the_corridor_is_negative():
    z = list(Z_B)
    z[5] = 15.5  # G[0,8] z ∈ [5,15]: 15 − 15.5 = −0.5
    assert task_robustness(DRONE, drone_states(z)) == pytest.approx(-0.5)


def test_drone_missing_the_first_target_is_negative():
    # z never in [12,14] on [0,8]: closest is z = 11.5 (−0.5) or z = 14.75 (−0.75).
    z = [6, 7, 8, 9, 10, 11, 11.5, 14.75, 14.75] + Z_B[9:]
    assert task_robustness(DRONE, drone_states(z)) == pytest.approx(-0.5)


# --------------------------------------------------------------------------- operators, by hand
P0 = Predicate((1.0, 0.0), 0.0, "x0 >= 0")
P1 = Predicate((0.0, 1.0), 0.0, "x1 >= 0")


def test_until_prime_requires_left_at_the_witness():
    # φ1 = x0 ≥ 0 fails exactly at the only instant where φ2 holds; rtamt's plain until
    # (φ1 strictly before the witness) would give min(2, 1) = 1.
    states = np.array([[1.0, -1.0], [1.0, -1.0], [-1.0, 2.0]])
    assert task_robustness(Task((UntilPrime(Interval(0, 2), P0, P1),)), states) == -1.0


def test_until_prime_ignores_left_before_a():
    states = np.array([[-5.0, -1.0], [-5.0, -1.0], [3.0, 2.0], [4.0, -3.0]])
    # U'[2,3]: witness 2 gives min(2, 3) = 2; witness 3 gives min(−3, 3) = −3.
    assert task_robustness(Task((UntilPrime(Interval(2, 3), P0, P1),)), states) == 2.0
    # U[2,3] keeps φ1 from 0: −5 everywhere.
    assert task_robustness(Task((Until(Interval(2, 3), P0, P1),)), states) == -5.0


def test_true_false_and_boolean_connectives():
    states = np.array([[2.0, -3.0], [0.5, 1.0]])
    # ¬(x0 ≥ 0) ∨ (x1 ≥ 0) at t = 0: max(−2, −3) = −2; at t = 1: max(−0.5, 1) = 1.
    phi = Or((Not(P0), P1))
    assert state_trace(phi, states).tolist() == [-2.0, 1.0]
    assert task_robustness(Task((Always(Interval(0, 1), phi),)), states) == -2.0
    assert task_robustness(Task((Eventually(Interval(0, 1), phi),)), states) == 1.0
    assert task_robustness(Task((Always(Interval(0, 1), TRUE),)), states) == math.inf
    assert task_robustness(Task((Eventually(Interval(0, 1), Not(TRUE)),)), states) == -math.inf
    assert state_trace(And(()), states).tolist() == [math.inf, math.inf]
    assert state_trace(Or(()), states).tolist() == [-math.inf, -math.inf]
    # F = true U': the keep side never binds.
    assert task_robustness(Task((UntilPrime(Interval(0, 1), TRUE, P1),)), states) == 1.0


def test_window_helpers():
    rho = np.array([3.0, -1.0, 2.0, 5.0])
    assert always_value(rho, 1, 3) == -1.0
    assert eventually_value(rho, 2, 3) == 5.0
    assert always_value(rho, 4, 3) == math.inf
    assert eventually_value(rho, 4, 3) == -math.inf
    keep = np.array([4.0, 1.0, 3.0, 0.5])
    reach = np.array([-1.0, 0.0, 6.0, 7.0])
    # keep from 2: witness 2 -> min(6, 3) = 3; witness 3 -> min(7, 0.5) = 0.5
    assert until_value(keep, reach, 2, 3, 2) == 3.0
    # keep from 0: cummin 4, 1, 1, 0.5 -> witnesses 2, 3 give 1, 0.5
    assert until_value(keep, reach, 2, 3, 0) == 1.0
    assert until_value(keep, reach, 3, 2, 0) == -math.inf
    with pytest.raises(ValueError, match="keep window"):
        until_value(keep, reach, 1, 3, 2)


# --------------------------------------------------------------------------- normal form
FORM = normalize(DRONE, 2, 20)  # 0: true U'[0,8] A1, 1: G[0,8] A2, 2: A3_1 U'[12,20] A3_2


def test_drone_normal_form_layout():
    assert [(s.kind, s.a, s.b) for s in FORM.subtasks] == [("U", 0, 8), ("G", 0, 8), ("U", 12, 20)]


def test_subtask_robustness_with_start_and_t0():
    states = drone_states(Z_B)
    assert subtask_robustness(FORM, 1, states) == pytest.approx(1.0)  # z_0 = 6
    # G over [3,8]: z = 9, 10, 11, 12, 13, 13 -> min(4, 5, 4, 3, 2, 2) = 2
    assert subtask_robustness(FORM, 1, states, start=3) == pytest.approx(2.0)
    assert subtask_robustness(FORM, 1, states[3:], t0=3, start=3) == pytest.approx(2.0)
    # start before a_i is clamped to a_i
    assert subtask_robustness(FORM, 2, states[5:], t0=5, start=5) == pytest.approx(0.5)
    # Φ_2^{[14,20]}: keep cummin from 14 is 3 3 3 2 1 0 −1, reach −1 −2 −1 0 1 2 1 -> 1
    assert subtask_robustness(FORM, 2, states[14:], t0=14, start=14) == pytest.approx(1.0)


def test_subtask_empty_window_conventions():
    states = drone_states(Z_B)
    assert subtask_robustness(FORM, 1, states, start=9) == math.inf
    assert subtask_robustness(FORM, 0, states, start=9) == -math.inf


def test_subtask_robustness_rejects_uncovered_windows():
    states = drone_states(Z_B)
    with pytest.raises(ValueError, match="before the trajectory's first instant"):
        subtask_robustness(FORM, 1, states[3:], t0=3)
    with pytest.raises(ValueError, match="ends at instant 20"):
        subtask_robustness(FORM, 2, states[:20])
    with pytest.raises(ValueError, match="out of range"):
        subtask_robustness(FORM, 3, states)


def test_remaining_robustness_by_hand():
    states = drone_states(Z_B)
    everything = FORM.all_indices
    assert remaining_robustness(FORM, everything, states, 0) == pytest.approx(0.5)
    # t0 = 5: F over [5,8] (z = 11, 12, 13, 13) -> 1; G over [5,8] -> 2; U' over [12,20] -> 0.5
    assert remaining_robustness(FORM, frozenset({0}), states[5:], 5) == pytest.approx(1.0)
    assert remaining_robustness(FORM, frozenset({1}), states[5:], 5) == pytest.approx(2.0)
    assert remaining_robustness(FORM, everything, states[5:], 5) == pytest.approx(0.5)
    # t0 = 14 with the U' pending: its window and keep start move to 14
    assert remaining_robustness(FORM, frozenset({2}), states[14:], 14) == pytest.approx(1.0)
    # sub-tasks whose window has ended are not part of Φ̂ (Def. 2)
    assert remaining_robustness(FORM, everything, states[10:], 10) == pytest.approx(0.5)
    assert remaining_robustness(FORM, frozenset(), states, 0) == math.inf
    with pytest.raises(ValueError, match="out of range"):
        remaining_robustness(FORM, frozenset({5}), states, 0)


def test_remaining_robustness_offset_by_hand():
    # t0 = 12 with I = {2}: ρ1(12) = 0.5 and ρ2(12) = 1.5 are raised by K = 0.3 at t0 only;
    # witness 12 -> min(1.8, 0.8) = 0.8, later witnesses are capped by 0.8 or lower -> 0.8,
    # i.e. 0.8 ≥ 0.3 (margin 0 at x_12), while the plain robustness is 0.5.
    states = drone_states(Z_B)[12:]
    plain = remaining_robustness(FORM, frozenset({2}), states, 12)
    shifted = remaining_robustness_offset(FORM, frozenset({2}), states, 12, 0.3)
    assert plain == pytest.approx(0.5)
    assert shifted == pytest.approx(0.8)
    assert remaining_robustness_offset(FORM, frozenset({2}), states, 12, 0.0) == plain


# --------------------------------------------------------------------------- errors, batches
def test_task_robustness_rejects_short_or_malformed_trajectories():
    states = drone_states(Z_B)
    with pytest.raises(ValueError, match="looks at instant 20"):
        task_robustness(DRONE, states[:20])
    with pytest.raises(ValueError, match=r"shape \(K\+1, n\)"):
        task_robustness(DRONE, states[:, 0])
    with pytest.raises(ValueError, match="non-finite"):
        bad = states.copy()
        bad[3, 0] = np.nan
        task_robustness(DRONE, bad)
    with pytest.raises(SpecError, match="coefficients"):
        task_robustness(DRONE, np.zeros((21, 3)))


def test_task_robustness_accepts_longer_trajectories():
    states = drone_states(Z_B + [50.0, 60.0])
    assert task_robustness(DRONE, states) == pytest.approx(0.5)


def test_batches_match_single_trajectories():
    rng = np.random.default_rng(11)
    states = np.stack([drone_states(Z_B)] * 6) + rng.normal(0, 0.4, (6, 21, 2))
    batch = task_robustness_batch(DRONE, states)
    assert batch.shape == (6,)
    assert batch.tolist() == [task_robustness(DRONE, s) for s in states]
    rem = remaining_robustness_batch(FORM, frozenset({1, 2}), states[:, 4:], 4)
    assert rem.tolist() == [remaining_robustness(FORM, frozenset({1, 2}), s[4:], 4) for s in states]
    with pytest.raises(ValueError, match=r"shape \(R, K\+1, n\)"):
        task_robustness_batch(DRONE, states[0])


def test_shipped_drone_scenario_task_has_the_hand_worked_value(request):
    # The task text of scenarios/drone.toml, as parsed, must be the task built above.
    import importlib.util

    if importlib.util.find_spec("stmpc.spec.parser") is None:
        pytest.skip("the task parser (stmpc.spec.parser) is not available")
    drone = request.getfixturevalue("drone")
    states = drone_states(Z_B)
    assert task_robustness(drone.task, states) == pytest.approx(0.5)
    z = list(Z_B)
    z[5] = 15.5
    assert task_robustness(drone.task, drone_states(z)) == pytest.approx(-0.5)
