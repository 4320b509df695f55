"""The robots of notebook 07: the wrappers, one run of each method, and what the reports make of the records."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("mujoco")

from gymnasium import spaces  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from lwprfq.experiments import robots  # noqa: E402
from lwprfq.experiments.records import load_records  # noqa: E402
from lwprfq.gym import evaluate_policy, random_transitions  # noqa: E402
from lwprfq.reporting import claims  # noqa: E402
from lwprfq.reporting import robots as report  # noqa: E402
from lwprfq.wrappers import DiscreteActions, NoiseInputs, make_robot  # noqa: E402

PENDULUM = "InvertedPendulum-v5"


class _TwoForces(gymnasium.Env):
    """A stub with a 2-D Box action: DiscreteActions must refuse it."""

    observation_space = spaces.Box(-1.0, 1.0, (2,))
    action_space = spaces.Box(-1.0, 1.0, (2,))


def test_discrete_actions_apply_the_chosen_levels():
    env = DiscreteActions(gymnasium.make(PENDULUM), (-3.0, 0.0, 3.0))
    assert env.action_space == spaces.Discrete(3)
    assert [float(env.action(i)[0]) for i in range(3)] == [-3.0, 0.0, 3.0]
    assert env.action(0).shape == (1,) and env.action(0).dtype == env.env.action_space.dtype
    with pytest.raises(ValueError, match="not in Discrete"):
        env.action(3)


@pytest.mark.parametrize("levels, match", [((1.0,), "at least two"), ((0.0, np.nan), "finite"),
                                           ((1.0, 1.0), "distinct"), ((-4.0, 0.0), "outside the action bounds"),
                                           (((0.0, 1.0),), "at least two")])
def test_discrete_actions_refuse_bad_levels(levels, match):
    with pytest.raises(ValueError, match=match):
        DiscreteActions(gymnasium.make(PENDULUM), levels)


@pytest.mark.parametrize("make", [lambda: gymnasium.make("CartPole-v1"), _TwoForces])
def test_discrete_actions_refuse_other_action_spaces(make):
    with pytest.raises(ValueError, match=r"Box action space of shape \(1,\)"):
        DiscreteActions(make(), (-1.0, 1.0))


def test_noise_inputs_are_uniform_seeded_and_leave_the_robot_alone():
    plain, noisy = make_robot(PENDULUM, (-3, 0, 3)), make_robot(PENDULUM, (-3, 0, 3), n_noise=2)
    assert noisy.observation_space.shape == (6,)
    assert noisy.observation_space.low[4:].tolist() == [-1.0, -1.0]
    obs0, _ = plain.reset(seed=5)
    obs, _ = noisy.reset(seed=5)
    np.testing.assert_array_equal(obs[:4], obs0)  # the same start whatever the noise
    again, _ = make_robot(PENDULUM, (-3, 0, 3), n_noise=2).reset(seed=5)
    np.testing.assert_array_equal(obs, again)
    seen = [noisy.step(a)[0] for a in (0, 2, 1)]
    assert all(np.abs(s[4:]).max() <= 1.0 for s in seen)
    assert len({tuple(s[4:]) for s in seen}) == 3  # redrawn every step
    np.testing.assert_array_equal([s[:4] for s in seen], [plain.step(a)[0] for a in (0, 2, 1)])  # never in the dynamics


def test_noise_inputs_refuse_nonsense():
    with pytest.raises(ValueError, match="n_noise"):
        NoiseInputs(gymnasium.make(PENDULUM), -1)
    with pytest.raises(ValueError, match="n_noise"):
        NoiseInputs(gymnasium.make(PENDULUM), 1.5)
    with pytest.raises(ValueError, match="1-D Box observation"):
        NoiseInputs(gymnasium.make("FrozenLake-v1"), 1)


def test_the_wrapped_robot_passes_gymnasiums_checker():
    check_env(make_robot(PENDULUM, (-3, 0, 3), n_noise=2), skip_render_check=True)


def test_unknown_robot_and_method_are_refused():
    with pytest.raises(ValueError, match="unknown robot"):
        robots.robot_env("hexapod")
    data = random_transitions(robots.robot_env("pendulum"), 3, seed=0)
    with pytest.raises(ValueError, match="unknown method"):
        robots.make_robot_learner("sarsa", data, np.random.default_rng(0))


def test_lspi_grid_shrinks_to_two_centres_a_side_when_three_would_be_too_many():
    rng = np.random.default_rng(0)
    assert robots.lspi_features(rng.normal(size=(50, 4))).n_basis == 1 + 3**4  # a constant, then the grid
    assert robots.lspi_features(rng.normal(size=(50, 6))).n_basis == 1 + 3**6
    assert robots.lspi_features(rng.normal(size=(50, 9))).n_basis == 1 + 2**9
    constant = rng.normal(size=(50, 9))
    constant[:, 8] = 0.0  # the double pendulum's constraint force: one centre, not a zero-width grid
    features = robots.lspi_features(constant)
    assert features.n_basis == 1 + 2**8 and np.isfinite(features.basis(constant)).all()


@pytest.mark.parametrize("method", robots.METHODS)
def test_one_run_of_each_method_reports_its_criteria(method):
    setting = {"robot": "pendulum", "n_noise": 1, "method": method, "n_trajectories": 8}
    result = robots.run_robot(setting, np.random.default_rng(3))
    assert result["n_inputs"] == 5 and len(result["lengths"]) == robots.EVAL_EPISODES
    assert 1 <= result["mean_length"] <= 1000 and 0 <= result["success"] <= 1
    assert result["mean_length"] == pytest.approx(np.mean(result["lengths"]))
    if method in robots.LWPR_METHODS:
        assert len(result["n_rfs"]) == 3 and len(result["relevance"]) == 3
        assert 0.0 <= result["uncovered"] <= 1.0
    else:
        assert "relevance" not in result
    assert robots.run_robot(setting, np.random.default_rng(3)) == result  # seeded: the same run again


def test_every_training_state_is_covered_by_its_own_actions_model():
    data = random_transitions(robots.robot_env("pendulum"), 40, seed=1)
    learner = robots.make_robot_learner("constant_D", data, np.random.default_rng(0)).fit(data)
    for a in range(3):
        mine = data.states[data.actions == a]
        assert robots.uncovered_share(learner, mine) <= 1.0
        Sn = (mine - learner.mean_) / learner.scale_
        assert (learner.models_[a].max_activation(Sn) >= learner.models_[a].w_gen - 1e-12).all()
    far = np.full((5, data.state_dim), 1e3)
    assert robots.uncovered_share(learner, far) == 1.0


def test_evaluation_counts_a_policy_that_never_falls_as_a_success():
    env = robots.robot_env("pendulum")
    res = evaluate_policy(env, lambda S: np.ones(len(S), int), 3, seed=0, max_steps=5, success="survived")
    assert res.lengths.tolist() == [5, 5, 5] and res.successes.all()


@pytest.fixture(scope="module")
def committed():
    records = load_records("robots")
    if not records:
        pytest.fail("no committed robots records: python -m lwprfq reproduce robots robots_d")
    return records


def test_the_committed_records_cover_every_robot_method_noise_and_size(committed):
    have = {(r["setting"]["robot"], r["setting"]["n_noise"], r["setting"]["method"], r["setting"]["n_trajectories"])
            for r in committed}
    want = {(robot, k, m, n) for robot in robots.ROBOTS for k in robots.NOISE[robot] for m in robots.METHODS
            for n in robots.SIZES}
    assert have == want
    rows = report.robot_rows(committed)
    assert len(rows) == len(want) and all(r["runs"] == robots.RUNS for r in rows)
    lwpr = [r for r in rows if r["method"] in robots.LWPR_METHODS]
    assert all(0 < r["real_share"] <= 1 + 1e-3 and r["rfs_per_action"] > 0 for r in lwpr)  # recorded to 4 decimals
    assert all(r["real_share"] is None for r in rows if r["method"] not in robots.LWPR_METHODS)
    shares = report.input_shares(committed)
    assert len(shares) == 3 * len(robots.NOISE["pendulum"])
    for row in shares:
        values = [v for key, v in row.items() if key not in ("n_noise", "method")]
        assert len(values) == 4 + row["n_noise"] and sum(values) == pytest.approx(1.0, abs=1e-3)


def test_the_ledger_row_follows_its_rule(committed):
    row = claims.robots_claim(committed)
    passed = int(row["condition"].rsplit("; ", 1)[1].split()[0])
    assert row["verdict"] == {4: "holds", 0: "does not hold"}.get(passed, "holds in part")
    assert claims.robots_claim([r for r in committed if r["setting"]["robot"] == "pendulum"]) is None


def test_the_d_sweep_shares_its_data_with_the_main_grid(committed):
    sweep = [r for r in load_records("robots_d") if r["setting"]["d"] == robots.ROBOT_D]
    main = {(r["run"]): r["result"]["mean_length"] for r in committed
            if r["setting"] == {"robot": "pendulum", "n_noise": 0, "method": "constant_D",
                                "n_trajectories": robots.D_SWEEP_SIZE}}
    assert sweep and all(main[r["run"]] == r["result"]["mean_length"] for r in sweep)


def _synthetic(lwpr_time, trees_time, real_share, noise_cost=0.0):
    """Records of the grid's shape: 5 runs of each method with the given balancing times and LWPR relevance."""
    records = []
    for robot, ks in robots.NOISE.items():
        n_real = robots.ROBOT_INPUTS[robot]
        for k in ks:
            n_in = n_real + k
            share = [real_share / n_real] * n_real + ([(1 - real_share) / k] * k if k else [])
            for method in robots.METHODS:
                for run in range(5):
                    time = (trees_time if method == "trees" else lwpr_time - noise_cost * k) + run
                    result = {"mean_length": time, "n_inputs": n_in,
                              "relevance": [{"directions": [share], "n_data": [10.0]}] * 3}
                    records.append({"setting": {"robot": robot, "n_noise": k, "method": method,
                                                "n_trajectories": 1000}, "run": run, "result": result})
    return records


@pytest.mark.parametrize("lwpr_time, trees_time, real_share, noise_cost, verdict", [
    (300, 100, 0.9, 0.0, "holds"),            # favours its inputs, unhurt by noise, no shorter than the trees
    (100, 300, 0.9, 0.0, "holds in part"),     # all but the comparisons with the trees
    (200, 300, 4 / 8, 40.0, "does not hold"),  # uniform shares, hurt by the noise, shorter than the trees
])
def test_the_robots_verdict_follows_its_four_tests(lwpr_time, trees_time, real_share, noise_cost, verdict):
    row = claims.robots_claim(_synthetic(lwpr_time, trees_time, real_share, noise_cost))
    assert row["verdict"] == verdict, row["condition"]
