"""Behaviour of the LWPR regressor: learning, structure, state and input checks."""

from __future__ import annotations

import copy
import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lwprfq import LWPR, NotFittedError
from lwprfq.lwpr import datasets
from lwprfq.lwpr.datasets import cross2d


def nmse(pred, truth):
    return float(np.mean((pred - truth) ** 2) / np.var(truth))


def cross_data(n=500, seed=0, noise=0.1):
    return datasets.cross_data(n, noise=noise, seed=seed)


@pytest.fixture(scope="module")
def cross_model():
    X, y = cross_data()
    return LWPR(2, init_D=50.0, init_alpha=250.0, w_gen=0.2).fit(X, y, n_epochs=20, shuffle=True, random_state=0)


# ----------------------------------------------------------------------------
# learning


def test_linear_function_is_learnt_by_one_wide_field():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (3000, 2))
    y = 2.0 * X[:, 0] - X[:, 1] + 0.5
    # forgetting discounts the first, poorly oriented PLS estimates
    model = LWPR(2, init_D=1e-3, update_D=False).fit(X, y, n_epochs=5)
    assert model.n_rfs == 1
    Xt = rng.uniform(-1, 1, (500, 2))
    assert nmse(model.predict(Xt), 2.0 * Xt[:, 0] - Xt[:, 1] + 0.5) < 1e-6


def test_1d_nonlinear_function():
    rng = np.random.default_rng(2)
    X = rng.uniform(0, 1, (500, 1))
    f = lambda x: np.sin(2 * np.pi * x[:, 0])  # noqa: E731
    y = f(X) + 0.05 * rng.standard_normal(500)
    model = LWPR(1, init_D=50.0, w_gen=0.2).fit(X, y, n_epochs=20, shuffle=True, random_state=0)
    grid = np.linspace(0.05, 0.95, 200)[:, None]
    assert nmse(model.predict(grid), f(grid)) < 0.01
    assert 3 <= model.n_rfs <= 40


def test_cross2d_accuracy_and_size(cross_model):
    g = np.linspace(-1, 1, 41)
    G = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    assert nmse(cross_model.predict(G), cross2d(G)) < 0.06
    assert 35 <= cross_model.n_rfs <= 65


def test_fields_are_created_where_data_arrive_and_not_elsewhere():
    rng = np.random.default_rng(3)
    X = rng.uniform(0.0, 0.5, (400, 2))
    model = LWPR(2, init_D=100.0, update_D=False).fit(X, X.sum(1))
    centres = model.receptive_fields().center
    assert model.n_rfs > 5
    assert np.all((centres >= 0.0) & (centres <= 0.5))
    far = np.array([[-1.0, -1.0], [1.0, 1.0]])
    pred, conf = model.predict(far, return_conf=True)
    assert np.all(pred == 0.0) and np.all(conf == 1e20)


def test_constant_metric_never_changes():
    X, y = cross_data(300)
    model = LWPR(2, init_D=[30.0, 60.0], update_D=False).fit(X, y, n_epochs=5, shuffle=True, random_state=1)
    D = model.receptive_fields().D
    assert np.array_equal(D, np.broadcast_to(np.diag([30.0, 60.0]), D.shape))


@pytest.mark.parametrize("diag_only, meta", [(True, False), (True, True), (False, False), (False, True)])
def test_learnt_metric_changes_stays_positive_definite_and_beats_the_constant_one(diag_only, meta):
    X, y = cross_data(500, seed=4)
    model = LWPR(2, init_D=50.0, init_alpha=250.0, w_gen=0.2, diag_only=diag_only, meta=meta)
    model.fit(X, y, n_epochs=10, shuffle=True, random_state=2)
    constant = LWPR(2, init_D=50.0, init_alpha=250.0, w_gen=0.2, diag_only=diag_only, meta=meta, update_D=False)
    constant.fit(X, y, n_epochs=10, shuffle=True, random_state=2)
    D = model.receptive_fields().D
    assert not np.allclose(D, np.broadcast_to(50.0 * np.eye(2), D.shape))
    assert np.all(np.linalg.eigvalsh(D) > 0)
    if diag_only:
        assert np.all(D[:, 0, 1] == 0.0)
    else:
        assert np.any(D[:, 0, 1] != 0.0)
    g = np.linspace(-1, 1, 21)
    G = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    # measured: 0.037 to 0.042 learnt, 0.073 constant
    assert nmse(model.predict(G), cross2d(G)) < 0.75 * nmse(constant.predict(G), cross2d(G))


def test_projections_are_added_when_they_help():
    rng = np.random.default_rng(5)
    # correlated inputs: PLS needs several directions for a linear target
    A = rng.standard_normal((5, 5))
    X = rng.uniform(-1, 1, (4000, 5)) @ A / 3
    w = np.array([1.0, -2.0, 0.5, 3.0, -1.0])
    model = LWPR(5, init_D=1e-3, update_D=False).fit(X, X @ w + 0.01 * rng.standard_normal(4000))
    assert model.receptive_fields().n_proj.max() > 2
    # a noisy target of one input is explained by the first direction: the
    # second only fits noise, and no third is added
    Xi = rng.uniform(-1, 1, (4000, 5))
    model1 = LWPR(5, init_D=1e-3, update_D=False).fit(Xi, Xi[:, 0] + 0.1 * rng.standard_normal(4000))
    assert model1.receptive_fields().n_proj.max() == 2


def test_pruning_fires_when_two_fields_overlap():
    rng = np.random.default_rng(6)
    X = rng.uniform(-1, 1, (2000, 1))
    y = np.sin(3 * X[:, 0])
    pruned = LWPR(1, init_D=25.0, w_gen=0.9, w_prune=0.95, update_D=False).fit(X, y)
    kept = LWPR(1, init_D=25.0, w_gen=0.9, w_prune=1.0, update_D=False).fit(X, y)
    assert pruned.n_pruned > 0
    assert kept.n_pruned == 0
    assert pruned.n_rfs < kept.n_rfs


def test_forgetting_sets_how_fast_a_field_follows_a_change():
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, (3000, 1))
    Xnew = rng.uniform(-1, 1, (150, 1))
    errors = {}
    for lam in (0.9, 0.9999):
        model = LWPR(1, init_D=1e-3, update_D=False, init_lambda=lam, final_lambda=lam)
        model.fit(X, X[:, 0])
        model.partial_fit(Xnew, Xnew[:, 0] + 1.0)  # the function jumps by one
        errors[lam] = abs(float(model.predict([[0.0]])[0]) - 1.0)
    assert errors[0.9] < 0.05
    assert errors[0.9999] > 0.5


def test_update_and_partial_fit_give_the_same_model():
    X, y = cross_data(300, seed=8)
    a = LWPR(2, init_D=50.0, w_gen=0.2)
    preds = [a.update(x, t) for x, t in zip(X, y)]
    b = LWPR(2, init_D=50.0, w_gen=0.2).partial_fit(X, y)
    assert a == b
    assert np.isfinite(preds).all() and preds[-1] != 0.0


def test_outputs_are_learnt_independently():
    X, y = cross_data(300, seed=9)
    Y = np.column_stack([y, X[:, 0] - X[:, 1]])
    both = LWPR(2, init_D=40.0).fit(X, Y)
    for o in range(2):
        single = LWPR(2, init_D=40.0).fit(X, Y[:, o])
        assert np.array_equal(both.predict(X)[:, o], single.predict(X))
    assert both.n_rfs_per_output == tuple(LWPR(2, init_D=40.0).fit(X, Y[:, o]).n_rfs for o in range(2))


def test_normalisation_is_applied_to_inputs_and_outputs():
    X, y = cross_data(300, seed=10)
    plain = LWPR(2, init_D=50.0).fit(X, y)
    scaled = LWPR(2, init_D=50.0, norm_in=[10.0, 0.1], norm_out=100.0).fit(X * [10.0, 0.1], 100.0 * y)
    np.testing.assert_allclose(scaled.predict(X * [10.0, 0.1]), 100.0 * plain.predict(X), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(scaled.receptive_fields().center, plain.receptive_fields().center * [10.0, 0.1])


@pytest.mark.parametrize("norm", [dict(), dict(norm_in=[10.0, 0.1], norm_out=100.0)])
def test_the_policy_query_predicts_what_the_general_path_predicts(norm):
    """One output without bounds (a policy's query) has a path of its own: same bits, any normalisation and layout."""
    X, y = cross_data(300, seed=12)
    scale = np.asarray(norm.get("norm_in", 1.0))
    model = LWPR(2, init_D=50.0, **norm).fit(X * scale, y * norm.get("norm_out", 1.0))
    Q = np.asfortranarray(np.random.default_rng(1).uniform(-1.2, 1.2, (200, 2)) * scale)
    general, _ = model.predict(Q, return_conf=True)
    assert np.array_equal(model.predict(Q), general)
    assert np.array_equal(model.predict(Q, check_input=False), general)
    assert np.array_equal(model.predict(Q[:1], check_input=False), general[:1])


def test_confidence_grows_away_from_the_data(cross_model):
    inside = np.array([[0.0, 0.0], [0.3, -0.3]])
    edge = np.array([[1.15, 1.15], [-1.15, 1.15]])
    _, c_in = cross_model.predict(inside, return_conf=True)
    _, c_edge = cross_model.predict(edge, return_conf=True)
    assert np.all(c_in > 0) and c_edge.min() > c_in.max()


def test_float32_screen_keeps_every_field_inside_the_cut(cross_model):
    """Queries a hair inside and outside each field's cut predict the same bits with and without the screen."""
    from lwprfq.lwpr import _arithmetic as arithmetic
    from lwprfq.lwpr import _prediction as prediction
    store = cross_model.stores_[0]
    checked = cross_model._ensure_checked()
    gathered = prediction.gather_trusted(*store.arrays())
    centre_t, diag_t, screen = gathered[3], gathered[4], gathered[7]
    assert screen[-1] == 1.0  # the screen applies to this model
    cutoff = 0.001
    q_cut = arithmetic.q_limit(cutoff, 0)
    rng = np.random.default_rng(0)
    rel = np.array([-1e-6, -1e-9, -1e-13, 0.0, 1e-13, 1e-9, 1e-6])
    v = rng.standard_normal((centre_t.shape[1], rel.size, 2))
    v /= np.linalg.norm(v, axis=2, keepdims=True)
    X = centre_t.T[:, None, :] + np.sqrt(q_cut * (1 + rel)[None, :, None] / diag_t.T[:, None, :]) * v
    X = np.ascontiguousarray(X.reshape(-1, 2))
    # the float32 distances alone would drop fields inside the cut: the margin is needed
    d32 = X.astype(np.float32)[:, :, None] - gathered[5][None]
    q32 = gathered[6][0] * d32[:, 0] ** 2 + gathered[6][1] * d32[:, 1] ** 2
    d64 = X[:, :, None] - centre_t[None]
    q64 = diag_t[0] * d64[:, 0] ** 2 + diag_t[1] * d64[:, 1] ** 2
    assert np.any((q64 < q_cut) & (q32 >= q_cut))
    dims, par = checked["dims"], checked["par"]
    screened, plain = np.empty(len(X)), np.empty(len(X))
    assert prediction._predict_screened(dims, X, cutoff, *gathered[5:9], par, screened) == len(X)
    prediction.predict_mean(dims, X, 0, cutoff, *gathered[1:5], gathered[8], par, plain)
    assert np.array_equal(screened, plain)


def test_below_lists_the_fields_a_branch_would_pass_in_order():
    """The screen's branch-free list: every index whose distance is not at or above the bound, NaN included."""
    from lwprfq.lwpr import _prediction as prediction
    qs = np.array([3.0, 0.5, np.nan, 1.0, 0.9999, np.inf, -0.0, 2.0], dtype=np.float32)
    cand = np.full(qs.size, -7, dtype=np.int64)
    n = prediction.below(qs, 1.0, cand)
    assert cand[:n].tolist() == [t for t in range(qs.size) if not qs[t] >= 1.0] == [1, 2, 4, 6]


def test_bisquare_kernel_learns_and_its_learnt_metric_beats_the_constant_one():
    X, y = cross_data(500, seed=11)
    fit = lambda update_D: LWPR(2, init_D=30.0, w_gen=0.2, kernel="bisquare", update_D=update_D).fit(  # noqa: E731
        X, y, n_epochs=10, shuffle=True, random_state=0)
    g = np.linspace(-1, 1, 21)
    G = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    learnt, constant = (nmse(fit(u).predict(G), cross2d(G)) for u in (True, False))
    assert learnt < 0.1 and learnt < constant  # measured: 0.0585 against 0.0624


def test_receptive_field_view_is_read_only(cross_model):
    rfs = cross_model.receptive_fields()
    assert len(rfs) == cross_model.n_rfs
    with pytest.raises(ValueError):
        rfs.center[0, 0] = 1.0
    assert rfs.U.shape == (len(rfs), 2, 2) and rfs.trusted.dtype == bool


# ----------------------------------------------------------------------------
# state


def test_pickle_and_copy_round_trip_exactly(cross_model):
    X, y = cross_data(50, seed=12)
    for clone in (pickle.loads(pickle.dumps(cross_model)), copy.deepcopy(cross_model)):
        assert clone == cross_model
        assert np.array_equal(clone.predict(X), cross_model.predict(X))
        a, b = copy.deepcopy(cross_model), clone
        a.partial_fit(X, y)
        b.partial_fit(X, y)
        assert a == b


def test_a_diagonal_model_keeps_only_the_diagonals_and_loads_older_pickles(cross_model):
    # diag_only stores one row per metric (entry (i, i) at [k, f, 0, i]); a
    # model pickled when the full matrices were kept loads into that layout
    X, y = cross_data(50, seed=12)
    assert cross_model.stores_[0].mat.shape[2:] == (1, 2)
    assert LWPR(2, diag_only=False).fit(X, y).stores_[0].mat.shape[2:] == (2, 2)
    old = copy.deepcopy(cross_model)
    for store in old.stores_:
        full = np.zeros(store.mat.shape[:2] + (2, 2))
        full[:, :, [0, 1], [0, 1]] = store.mat[:, :, 0, :]
        store.mat = full
        store.repack()
    loaded = pickle.loads(pickle.dumps(old))
    assert loaded.stores_[0].mat.shape[2:] == (1, 2)
    assert loaded == cross_model
    a, b = copy.deepcopy(cross_model), loaded
    a.partial_fit(X, y)
    b.partial_fit(X, y)
    assert a == b


def test_same_seed_same_model():
    X, y = cross_data(200, seed=13)
    a = LWPR(2).fit(X, y, n_epochs=3, shuffle=True, random_state=5)
    b = LWPR(2).fit(X, y, n_epochs=3, shuffle=True, random_state=5)
    c = LWPR(2).fit(X, y, n_epochs=3, shuffle=True, random_state=6)
    assert a == b and a != c


def test_fit_resets():
    X, y = cross_data(200, seed=14)
    model = LWPR(2).fit(X, y)
    first = model.predict(X)
    model.fit(X, y)
    assert np.array_equal(model.predict(X), first) and model.n_data_ == 200


def test_compiled_and_pure_python_paths_agree(tmp_path):
    script = """
import json, sys
import numpy as np
from lwprfq import LWPR
from lwprfq.lwpr import datasets
from lwprfq.lwpr.datasets import cross2d
rng = np.random.default_rng(0)
X = rng.uniform(-1, 1, (150, 3)); y = cross2d(X) + 0.1 * rng.standard_normal(150)
out = {}
for name, kw in {"diag": {}, "full_meta": {"diag_only": False, "meta": True}}.items():
    m = LWPR(3, init_D=20.0, w_gen=0.3, **kw).fit(X, y, n_epochs=3, shuffle=True, random_state=1)
    p, c = m.predict(X[:40], return_conf=True)
    out[name] = {"n_rfs": m.n_rfs, "pred": p.tolist(), "conf": c.tolist(),
                 "D": m.receptive_fields().D.tolist(), "upd": m.update(X[0], float(y[0]))}
# the constant-D replay of Fitted-Q (vector lanes when compiled)
from lwprfq.lwpr.replay import ConstantDPlan
m = ConstantDPlan(lambda n: LWPR(n, init_D=20.0, w_gen=0.3, update_D=False), X).fit(y)
p, c = m.predict(X[:40], return_conf=True)
out["plan"] = {"n_rfs": m.n_rfs, "pred": p.tolist(), "conf": c.tolist(),
               "D": m.receptive_fields().D.tolist(), "upd": m.update(X[0], float(y[0]))}
json.dump(out, sys.stdout)
"""
    results = {}
    for jit in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
        results[jit] = json.loads(proc.stdout)
    for name in results["0"]:
        a, b = results["0"][name], results["1"][name]
        assert a["n_rfs"] == b["n_rfs"]
        for key in ("pred", "conf", "D", "upd"):
            np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------
# input checks


def test_predict_before_fit_raises():
    with pytest.raises(NotFittedError):
        LWPR(2).predict(np.zeros((1, 2)))


BAD_SAMPLES = [
    (np.array([np.nan, 0.0]), 1.0, "NaN"),
    (np.array([0.0, np.inf]), 1.0, "inf"),
    (np.array([0.0, 0.0]), np.nan, "finite"),
    (np.array([0.0, 0.0, 0.0]), 1.0, "features"),
    (np.array([[0.0, 0.0]]), 1.0, "1-D"),
    (np.array([0.0, 0.0]), [1.0, 2.0], "outputs"),
]


@pytest.mark.parametrize("x, y, message", BAD_SAMPLES)
def test_bad_samples_raise_and_leave_the_model_unchanged(cross_model, x, y, message):
    model = copy.deepcopy(cross_model)
    with pytest.raises(ValueError, match=message):
        model.update(x, y)
    assert model == cross_model


@pytest.mark.parametrize("x, y, message", BAD_SAMPLES)
def test_bad_samples_raise_on_the_fast_path_too(cross_model, x, y, message):
    # a first good update builds the fast path's arguments; the bad sample comes after
    model = copy.deepcopy(cross_model)
    model.update(np.array([0.1, -0.2]), 0.3)
    before = copy.deepcopy(model)
    with pytest.raises(ValueError, match=message):
        model.update(x, y)
    assert model == before


def test_update_follows_the_store_through_growth_parameter_changes_and_copies():
    # update() keeps the kernel's arguments between calls: they must follow
    # the store when partial_fit (or the store filling up) reallocates it,
    # when a parameter changes, and into copies
    X, y = cross_data(400, seed=11)
    steps = [("update", 0, 40), ("partial_fit", 40, 200), ("update", 200, 260), ("set", 0.3, None),
             ("update", 260, 300), ("copy", None, None), ("update", 300, 400)]
    a = LWPR(2, init_D=60.0, w_gen=0.2)
    b = LWPR(2, init_D=60.0, w_gen=0.2)
    for what, i, j in steps:
        if what == "update":
            for k in range(i, j):
                a.update(X[k], y[k])
            b.partial_fit(X[i:j], y[i:j])
        elif what == "partial_fit":
            a.partial_fit(X[i:j], y[i:j])
            b.partial_fit(X[i:j], y[i:j])
        elif what == "set":
            a.set_params(w_gen=i)
            b.set_params(w_gen=i)
        else:
            a = copy.deepcopy(a)
        assert a == b, what
    assert a.stores_[0].capacity > 16  # the store did grow


@pytest.mark.parametrize(
    "X, y, message",
    [
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), np.zeros(2), "NaN at index \\(1, 0\\)"),
        (np.zeros((2, 2)), np.array([0.0, np.inf]), "inf"),
        (np.zeros((2, 3)), np.zeros(2), "3 features"),
        (np.zeros((3, 2)), np.zeros(2), "different numbers of rows"),
        (np.zeros((0, 2)), np.zeros(0), "0 samples"),
        (np.zeros(2), np.zeros(2), "2-D"),
        (np.zeros((2, 2)) + 1j, np.zeros(2), "Complex"),
    ],
)
def test_bad_batches_raise_and_leave_the_model_unchanged(cross_model, X, y, message):
    model = copy.deepcopy(cross_model)
    with pytest.raises(ValueError, match=message):
        model.partial_fit(X, y)
    assert model == cross_model


@pytest.mark.parametrize(
    "X, message",
    [(np.array([[np.nan, 0.0]]), "NaN"), (np.zeros((1, 3)), "3 features"), (np.zeros(2), "2-D")],
)
def test_bad_queries_raise(cross_model, X, message):
    with pytest.raises(ValueError, match=message):
        cross_model.predict(X)


def test_strings_are_rejected():
    with pytest.raises((TypeError, ValueError)):
        LWPR(2).fit(np.array([["a", "b"]]), [1.0])


IMPOSSIBLE = [
    ({"init_D": -1.0}, "positive definite"),
    ({"init_D": [[1.0, 2.0], [2.0, 1.0]], "diag_only": False}, "positive definite"),
    ({"init_D": [[1.0, 0.5], [0.0, 1.0]], "diag_only": False}, "symmetric"),
    ({"init_D": [[2.0, 0.5], [0.5, 2.0]]}, "diagonal"),
    ({"init_D": [1.0, 2.0, 3.0]}, "length"),
    ({"init_D": np.nan}, "finite"),
    ({"init_alpha": 0.0}, "init_alpha"),
    ({"w_gen": 0.0}, "w_gen"),
    ({"w_gen": 1.5}, "w_gen"),
    ({"w_prune": -0.1}, "w_prune"),
    ({"penalty": -1e-6}, "penalty"),
    ({"init_lambda": 1.2}, "init_lambda"),
    ({"final_lambda": 0.0}, "final_lambda"),
    ({"tau_lambda": -0.1}, "tau_lambda"),
    ({"add_threshold": 0.0}, "add_threshold"),
    ({"init_S2": 0.0}, "init_S2"),
    ({"meta_rate": -1.0}, "meta_rate"),
    ({"meta": "yes"}, "meta"),
    ({"kernel": "triangle"}, "kernel"),
    ({"norm_in": 0.0}, "norm_in"),
    ({"norm_out": [1.0, 2.0]}, "norm_out"),
    ({"n_in": 0}, "n_in"),
    ({"w_gen": "0.1"}, "w_gen"),
]


@pytest.mark.parametrize("params, message", IMPOSSIBLE)
def test_impossible_parameters_raise_on_fit(params, message):
    X, y = cross_data(20)
    model = LWPR(None, **{k: v for k, v in params.items() if k != "n_in"})
    if "n_in" in params:
        model.set_params(n_in=params["n_in"])
    with pytest.raises(ValueError, match=message):
        model.fit(X, y)
    assert not hasattr(model, "n_in_")


@pytest.mark.parametrize("params, message", [p for p in IMPOSSIBLE if not {"n_in", "diag_only"} & set(p[0])])
def test_impossible_parameters_leave_a_fitted_model_unchanged(cross_model, params, message):
    model = copy.deepcopy(cross_model)
    before = copy.deepcopy(model)
    model.set_params(**params)
    X, y = cross_data(5, seed=1)
    with pytest.raises(ValueError, match=message):
        model.partial_fit(X, y)
    with pytest.raises(ValueError, match=message):
        model.update(X[0], float(y[0]))
    model.set_params(**before.get_params())
    assert model == before


def test_structural_parameters_cannot_change_after_fitting(cross_model):
    model = copy.deepcopy(cross_model)
    model.set_params(diag_only=False)
    with pytest.raises(ValueError, match="diag_only"):
        model.update(np.zeros(2), 0.0)
    model.set_params(diag_only=True, n_in=3)
    with pytest.raises(ValueError, match="n_in"):
        model.partial_fit(np.zeros((1, 2)), [0.0])


def test_unknown_parameter_is_named():
    with pytest.raises(ValueError, match="w_gne"):
        LWPR().set_params(w_gne=0.2)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-10, 10)), min_size=1, max_size=60),
)
def test_finite_data_give_finite_predictions(rows):
    data = np.array(rows)
    model = LWPR(2, init_D=5.0).fit(data[:, :2], data[:, 2])
    pred, conf = model.predict(data[:, :2], return_conf=True)
    assert np.isfinite(pred).all() and np.all(conf >= 0)


# ----------------------------------------------------------------------------
# scikit-learn


def test_get_params_returns_what_was_given():
    D = np.diag([1.0, 2.0])
    model = LWPR(2, init_D=D, w_gen=0.3)
    assert model.get_params()["init_D"] is D
    assert model.get_params()["w_gen"] == 0.3
    assert "w_gen=0.3" in repr(model)


def test_scikit_learn_check_estimator():
    import sklearn
    from sklearn.base import clone
    from sklearn.utils.estimator_checks import check_estimator

    check_estimator(LWPR())
    assert clone(LWPR(2, w_gen=0.3)).get_params() == LWPR(2, w_gen=0.3).get_params()
    assert sklearn.__version__


# ----------------------------------------------------------------------------
# per-row initial metrics (section VI of the Fitted-Q paper)


def test_per_row_metrics_equal_to_init_d_change_nothing():
    X, y = cross_data(300, seed=15)
    plain = LWPR(2, init_D=30.0).fit(X, y)
    rows = LWPR(2, init_D=30.0).fit(X, y, init_D_rows=np.full_like(X, 30.0))
    assert plain == rows


def test_new_fields_take_the_metric_of_the_row_that_creates_them():
    X, y = cross_data(400, seed=16)
    rows = np.column_stack([np.linspace(10, 90, 400), np.linspace(90, 10, 400)])
    model = LWPR(2, init_D=30.0, update_D=False).fit(X, y, init_D_rows=rows)
    rfs = model.receptive_fields()
    for c, D in zip(rfs.center, rfs.D):
        i = int(np.flatnonzero(np.all(X == c, axis=1))[0])
        assert np.array_equal(np.diag(D), rows[i]) and D[0, 1] == 0.0
    assert len({tuple(np.diag(D)) for D in rfs.D}) == len(rfs)


@pytest.mark.parametrize(
    "rows, params, message",
    [
        (np.ones((10, 3)), {}, "shape"),
        (np.zeros((10, 2)), {}, "positive"),
        (np.full((10, 2), np.nan), {}, "NaN"),
        (np.ones((10, 2)), {"diag_only": False, "init_D": np.eye(2)}, "diag_only"),
    ],
)
def test_bad_per_row_metrics_are_rejected(rows, params, message):
    X, y = cross_data(10, seed=17)
    model = LWPR(2, **params)
    with pytest.raises(ValueError, match=message):
        model.fit(X, y, init_D_rows=rows)
    assert not hasattr(model, "n_in_")
