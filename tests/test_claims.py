"""The claims ledger: verdicts follow the records, by the rules the rows state."""

from __future__ import annotations

from test_report import write

from lwprfq.reporting import PAPER_TABLE1, claims
from lwprfq.reporting import files as figures


def table1_records(root, successes):
    """Ten runs per variant and size; ``successes(variant, size)`` of them succeed at iteration 5."""
    for variant in PAPER_TABLE1:
        for size in (50, 100, 200):
            for run in range(10):
                write(root, "table1", {"variant": variant, "n_trajectories": size}, run,
                      {"success": run < successes(variant, size), "iterations": 5, "n_transitions": 9 * size})


def verdicts(root):
    return {r["claim"]: r["verdict"] for r in claims.ledger(root)}


def test_table1_verdicts_follow_the_fisher_test(tmp_path):
    table1_records(tmp_path / "paper", lambda v, n: PAPER_TABLE1[v][n])
    table1_records(tmp_path / "opposite", lambda v, n: 10 if PAPER_TABLE1[v][n] < 5 else 0)
    same, opposite = verdicts(tmp_path / "paper"), verdicts(tmp_path / "opposite")
    for variant in ("constant D", "learning D", "online"):
        key = f"Table I, {variant}: successes of 10 at 50/100/200 trajectories"
        assert same[key] == "holds" and opposite[key] == "does not hold"
    online = "the online version performs well on the pendulum"
    assert same[online] == "holds"  # the paper's counts make it the best variant at 200
    assert opposite[online] == "holds in part"  # 0 of 10 at 200 differs from 9, yet no variant does better
    table1_records(tmp_path / "worst", lambda v, n: 0 if v == "online" else 10)
    assert verdicts(tmp_path / "worst")[online] == "does not hold"


def test_rows_carry_the_numbers_of_the_records_and_their_verdicts(tmp_path):
    from scipy import stats

    table1_records(tmp_path, lambda v, n: 5)
    lengths = (50.0, 52.0, 90.0)
    for i, e in enumerate(lengths):
        write(tmp_path, "mountain_car_constant_D", {"d": 25.0, "n_trajectories": 100}, i,
              {"E[n]": e, "success": 1.0, "bellman_residual": 2e-6 * (i + 1), "bellman_residual_zero_q": 1e-2})
    rows = claims.ledger(tmp_path)
    assert {r["verdict"] for r in rows} <= set(claims.VERDICTS)
    by = {r["claim"]: r for r in rows}
    constant = by["Table I, constant D: successes of 10 at 50/100/200 trajectories"]
    low, high = stats.binomtest(5, 10).proportion_ci(method="exact")
    assert constant["ours (95 % interval)"] == "; ".join([f"5/10 [{low:.2f}, {high:.2f}]"] * 3)
    p = stats.fisher_exact([[5, 5], [0, 10]]).pvalue  # 5 of 10 against the paper's 0 of 10
    assert constant["verdict"] == "holds in part" and f"at 50 trajectories (p = {p:.2g})" in constant["condition"]
    en = by["E[n] of only 40 to 60 steps (constant D)"]
    low, high = stats.t.interval(0.95, len(lengths) - 1, loc=64.0, scale=stats.sem(lengths))
    assert en["ours (95 % interval)"] == f"100: 64 [{low:.3g}, {high:.3g}]" and en["verdict"] == "holds"
    residual = by["the Bellman residual is around 1e-6 (constant D)"]
    assert residual["ours (95 % interval)"].startswith("median 4e-06 [") and residual["verdict"] == "holds"
    assert "Q = 0 scores 0.01" in residual["condition"]


def test_figures_write_the_ledger(tmp_path):
    table1_records(tmp_path / "results", lambda v, n: 5)
    written = figures.write_all(tmp_path / "results", tmp_path / "out")
    assert tmp_path / "out" / "claims.md" in written
    assert "| verdict |" in (tmp_path / "out" / "claims.md").read_text()


def growing_records(solved):
    """Five growing-batch runs per LWPR method on the pendulum with 4 noise inputs; ``solved[method]`` succeed."""
    return [{"setting": {"method": m, "problem": "pendulum", "n_noise": 4},
             "result": {"first_success": 1000 * (i + 1) if i < n else None}}
            for m, n in solved.items() for i in range(5)]


def test_the_growing_test_judges_the_method_that_solved_most_runs():
    passes, ours, cond = claims.growing_check(growing_records({"online": 3, "constant_D": 1}))
    assert passes and ours.startswith("pendulum + 4 noise, online: 3/5 runs [") and "median 2000" in ours
    assert "solved in 3 of 5 runs: more than half" in cond
    assert not claims.growing_check(growing_records({"online": 2, "constant_D": 0}))[0]  # half is not most
    assert claims.growing_check([]) is None


def _second_robot(first_successes, returns=None):
    """Growing-batch records of the target's method on the double pendulum, one per first success (None: never)."""
    out = []
    for i, first in enumerate(first_successes):
        result = {"first_success": first, "rounds": []}
        if returns is not None:
            result["scores"] = {"last": {"mean_return": returns[i]}, "best": {"mean_return": returns[i] + 1}}
        out.append({"setting": {"method": claims.SECOND_ROBOT_TARGET["method"], "problem": "double_pendulum",
                                "levels": "5"}, "result": result})
    return out


def test_the_second_robots_rule_counts_runs_solved_within_the_targets_transitions():
    within, after = claims.SECOND_ROBOT_TARGET["transitions"], claims.SECOND_ROBOT_TARGET["transitions"] + 1
    passes, ours, cond = claims.second_robot_check(_second_robot([within, 9_000, None, after, 3_000],
                                                                 [9_200.0, 9_400.0, 100.0, 500.0, 9_099.5]))
    assert passes and "3/5" in ours and "3 of 5" in cond and "commit 7dfc268" in cond
    assert "last policies' mean return over 100 episodes" in ours and "(2 of 5 runs at 9,100 or more)" in ours
    assert not claims.second_robot_check(_second_robot([within, after, None, None]))[0]  # half is not more than half
    assert claims.second_robot_check([]) is None
    other = _second_robot([1_000])
    other[0]["setting"]["method"] = "trees"
    assert claims.second_robot_check(other) is None  # the rule names its method
