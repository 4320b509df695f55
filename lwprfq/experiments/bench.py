"""Benchmarks of LWPR: accuracy, model size and throughput.

``python -m lwprfq bench`` runs every task over five seeds and prints, per
task, the nMSE on a noiseless test grid, the number of receptive fields,
updates per second of ``partial_fit`` (the compiled loop), predictions per
second of ``predict``, the overhead of one ``update`` call over the
compiled per-sample cost, and the whole cost of one ``update`` call.  Timings are wall-clock on one core; the first
call of each kernel (numba's compilation or cache load) is excluded.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from ..lwpr import LWPR, W_UPDATE
from ..lwpr.datasets import cross2d


@dataclass(frozen=True)
class Task:
    name: str
    n_in: int
    n_train: int
    n_epochs: int
    params: dict


TASKS = {
    t.name: t
    for t in (
        Task("cross2d", 2, 500, 20, dict(init_D=50.0, init_alpha=250.0, w_gen=0.2)),
        Task("cross2d_fixedD", 2, 500, 20, dict(init_D=50.0, init_alpha=250.0, w_gen=0.2, update_D=False)),
        # the learning-D variant's setting: metric learning with IDBD meta learning
        Task("cross2d_meta", 2, 500, 20, dict(init_D=50.0, init_alpha=250.0, w_gen=0.2, meta=True)),
        Task("cross10d", 10, 2000, 20, dict(init_D=0.5, init_alpha=250.0, w_gen=0.2, penalty=3e-3)),
    )
}


def _grid(n_in: int, rng: np.random.Generator) -> np.ndarray:
    g = np.linspace(-1.0, 1.0, 41)
    g1, g2 = np.meshgrid(g, g)
    G = rng.uniform(-1.0, 1.0, (g1.size, n_in))  # irrelevant inputs stay random
    G[:, 0], G[:, 1] = g1.ravel(), g2.ravel()
    return G


def run_task(task: Task, seed: int) -> dict:
    """One seed of one task: train, test, and time."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (task.n_train, task.n_in))
    y = cross2d(X) + 0.1 * rng.standard_normal(task.n_train)
    order = np.concatenate([rng.permutation(task.n_train) for _ in range(task.n_epochs)])
    model = LWPR(task.n_in, **task.params)
    model.partial_fit(X[:1], y[:1])  # compiles or loads the kernels
    model.update(X[1], float(y[1]))
    model.predict(X[:2])
    model = LWPR(task.n_in, **task.params)
    t0 = time.perf_counter()
    model.partial_fit(X[order], y[order])
    t_fit = time.perf_counter() - t0
    G = _grid(task.n_in, rng)
    truth = cross2d(G)
    pred = model.predict(G)
    queries = np.tile(G, (10, 1))
    t0 = time.perf_counter()
    model.predict(queries)
    t_pred = time.perf_counter() - t0
    return {
        "nmse": float(np.mean((pred - truth) ** 2) / np.var(truth)),
        "n_rfs": model.n_rfs,
        "updates_per_s": order.size / t_fit,
        "predictions_per_s": queries.shape[0] / t_pred,
        "update_overhead_us": _update_overhead(model, X, y),
        "update_call_us": _update_call(model, X, y),
    }


def _update_call(model: LWPR, X: np.ndarray, y: np.ndarray, n: int = 2000) -> float:
    """Microseconds of one ``update(x, y)`` call from Python, all in (validation included).

    A robot's control loop: rows of a float64 array and Python floats, one
    call each, on a copy of the trained model; the best of three loops.
    """
    rows = np.arange(n) % X.shape[0]
    xs = [X[i] for i in rows]
    ys = [float(y[i]) for i in rows]
    best = np.inf
    for _ in range(3):
        single = copy.deepcopy(model)
        t0 = time.perf_counter()
        for x, t in zip(xs, ys):
            single.update(x, t)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / n


def _update_overhead(model: LWPR, X: np.ndarray, y: np.ndarray, n: int = 2000) -> float:
    """Microseconds one ``update`` call costs beyond the compiled loop.

    Two copies of the trained model learn the same ``n`` rows, one through
    ``partial_fit`` and one through ``update`` calls; the difference per row
    is the Python-side overhead of a single update.
    """
    rows = np.arange(n) % X.shape[0]
    batch, single = copy.deepcopy(model), copy.deepcopy(model)
    t0 = time.perf_counter()
    batch.partial_fit(X[rows], y[rows])
    t_batch = time.perf_counter() - t0
    xs = [X[i] for i in rows]
    ys = [float(y[i]) for i in rows]
    t0 = time.perf_counter()
    for x, t in zip(xs, ys):
        single.update(x, t)
    t_single = time.perf_counter() - t0
    return 1e6 * (t_single - t_batch) / n


def run(task_names=None, seeds=range(5)) -> dict[str, list[dict]]:
    names = list(TASKS) if not task_names else list(task_names)
    unknown = set(names) - set(TASKS)
    if unknown:
        raise ValueError(f"unknown task(s) {sorted(unknown)}; choose from {sorted(TASKS)}")
    return {name: [run_task(TASKS[name], s) for s in seeds] for name in names}


def format_results(results: dict[str, list[dict]]) -> str:
    cols = ("nmse", "n_rfs", "updates_per_s", "predictions_per_s", "update_overhead_us", "update_call_us")
    head = f"{'task':<16}" + "".join(f"{c:>26}" for c in cols)
    lines = [head, "-" * len(head)]
    for name, runs in results.items():
        cells = []
        for c in cols:
            v = np.array([r[c] for r in runs], dtype=float)
            fmt = ".4f" if c == "nmse" else ".1f" if c in ("n_rfs", "update_overhead_us", "update_call_us") else ",.0f"
            cells.append(f"{format(v.mean(), fmt)} +- {format(v.std(), fmt)}".rjust(26))
        lines.append(f"{name:<16}" + "".join(cells))
    lines.append(f"({len(next(iter(results.values())))} seeds; mean +- sd)")
    return "\n".join(lines)


def fitted_q_benchmark(seed: int = 0, n_transitions: int = 20_000, d: float = 5.0) -> dict:
    """Time Fitted-Q on mountain car: one iteration, and a greedy evaluation.

    ``n_transitions`` random transitions (trajectories of at most 200 steps);
    constant D = d I.  Reports the median time of iterations 2..11 with the
    receptive-field structure cached (the default) and with fresh models fitted
    every iteration, the one-off cost of the cached structure (in iteration 1),
    and the time to evaluate the greedy policy after 150 iterations from 500
    starts for up to 2000 steps.
    """
    from ..envs import MountainCar
    from ..fitted_q.evaluation import steps_to_goal
    from ..fitted_q.iteration import FittedQ
    from ..fitted_q.regressors import LWPRRegressor
    from ..fitted_q.transitions import random_trajectories

    env = MountainCar()
    rng = np.random.default_rng(seed)
    T = random_trajectories(env, int(n_transitions / 150) + 10, 200, rng=rng)[:n_transitions]
    FittedQ(LWPRRegressor(d=d), max_iterations=1).fit(T[:100])  # load the kernels
    FittedQ(LWPRRegressor(d=d), max_iterations=1, cache_structure=False).fit(T[:100])
    times = {}
    for cached in (True, False):
        fq = FittedQ(LWPRRegressor(d=d), max_iterations=11, cache_structure=cached).fit(T)
        secs = np.array([h.seconds for h in fq.history_])
        times[cached] = (float(np.median(secs[1:])), float(secs[0] - np.median(secs[1:])))
    fq = FittedQ(LWPRRegressor(d=d), max_iterations=150).fit(T)
    starts = env.sample_starts(500, rng)
    t0 = time.perf_counter()
    res = steps_to_goal(env, fq.greedy_action, starts, 2000)
    t_eval = time.perf_counter() - t0
    return {
        "n_transitions": len(T),
        "iteration_ms": 1e3 * times[True][0],
        "structure_ms": 1e3 * times[True][1],
        "fresh_iteration_ms": 1e3 * times[False][0],
        "eval_s": t_eval,
        "E[n]": res.mean_steps,
        "success": res.success_fraction,
        "n_rfs": fq.history_[-1].n_rfs,
    }


def format_fitted_q(result: dict) -> str:
    r = result
    return (
        f"Fitted-Q, mountain car, {r['n_transitions']} transitions, constant D: "
        f"{r['iteration_ms']:.1f} ms per iteration with the structure cached "
        f"(+{r['structure_ms']:.0f} ms once), {r['fresh_iteration_ms']:.1f} ms fitting fresh models; "
        f"greedy evaluation of 500 starts x 2000 steps after 150 iterations: {r['eval_s']:.2f} s "
        f"(E[n] = {r['E[n]']:.1f}, success {100 * r['success']:.0f}%, RFs per action {r['n_rfs']})"
    )


def learning_d_benchmark(seed: int = 0, n_trajectories: int = 500, iterations: int = 3, repeats: int = 3) -> dict:
    """Time the learning-D variant's fit where it spends its time: wide fields, nearly all active.

    Mountain car, ``n_trajectories`` random trajectories of at most 200
    steps, LWPR with D learnt from d = 25 with P = 1e-4 (the largest
    setting of figures 2 and 4).  After ``iterations`` Fitted-Q iterations,
    one action's model is fitted afresh to that iteration's targets
    ``repeats`` times; the best time is reported per sample and per field
    update.  The fields active at a sample are counted on the fitted model
    at its training states (activation above LWPR's w_update = 0.001).
    cross2d_meta learns D with meta too, but its fields are narrow: about 7
    of 52 are active per sample.  Here, with the defaults, about 66 of 74
    are, so each sample costs some 66 full field updates.
    """
    from ..envs import MountainCar
    from ..fitted_q.iteration import FittedQ
    from ..fitted_q.regressors import LWPRRegressor
    from ..fitted_q.transitions import random_trajectories

    regressor = LWPRRegressor(d=25.0, update_D=True, penalty=1e-4)
    T = random_trajectories(MountainCar(), n_trajectories, 200, rng=np.random.default_rng(seed))
    fq = FittedQ(regressor, max_iterations=iterations).fit(T)
    rows = T.actions == 0
    X = fq.normalise(T.states[rows])
    y = (T.rewards + fq.gamma * (~T.terminal) * fq.q_values(T.next_states).max(axis=1))[rows]
    best = np.inf
    for _ in range(repeats):
        model = regressor(X.shape[1])
        t0 = time.perf_counter()
        model.fit(X, y)
        best = min(best, time.perf_counter() - t0)
    rf = model.receptive_fields(0)
    dx = X[:, None, :] - rf.center[None]
    q = np.einsum("nki,kij,nkj->nk", dx, rf.D, dx)
    active = float((np.exp(-0.5 * q) > W_UPDATE).sum(axis=1).mean())  # the Gaussian kernel, the default
    return {
        "n_samples": int(X.shape[0]),
        "n_rfs": len(rf),
        "active_per_sample": active,
        "fit_s": best,
        "us_per_sample": 1e6 * best / X.shape[0],
        "ns_per_field_update": 1e9 * best / (X.shape[0] * active),
    }


def format_learning_d(r: dict) -> str:
    return (
        f"LWPR learning D on mountain car's Fitted-Q targets: {r['n_samples']} samples, {r['n_rfs']} fields, "
        f"{r['active_per_sample']:.1f} active per sample; fit {r['fit_s']:.3f} s (best), "
        f"{r['us_per_sample']:.1f} us per sample, {r['ns_per_field_update']:.0f} ns per field update"
    )


def trees_benchmark(seed: int = 0, n_trajectories: int = 100) -> dict:
    """Tree-based Fitted-Q on mountain car: fitting, and prediction compiled vs scikit-learn's.

    A forest is fitted to Q-like targets on ``n_trajectories`` random
    trajectories with the action as an input; predictions are timed for one
    iteration's batch (every distinct state with every action) and for the
    small batches of a greedy evaluation (10 rows per call).
    """
    from ..envs import MountainCar
    from ..fitted_q.baselines import ExtraTrees, require_sklearn
    from ..fitted_q.transitions import random_trajectories

    rng = np.random.default_rng(seed)
    T = random_trajectories(MountainCar(), n_trajectories, 200, rng=rng)
    X = np.column_stack([T.states, T.actions])
    y = 0.95 ** rng.integers(0, 150, len(T))  # discounted returns, as Fitted-Q's targets
    factory = ExtraTrees(random_state=seed)
    factory(3).fit(X[:50], y[:50]).predict(X[:5])  # load the compiled kernels
    t0 = time.perf_counter()
    forest = factory(3).fit(X, y)
    fit_s = time.perf_counter() - t0
    reference = require_sklearn()(50, max_features=None, random_state=0, n_jobs=1).fit(X, y)
    batch = np.tile(X, (3, 1))
    small = X[:10]

    def per_call(fn, data, repeat):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn(data)
        return (time.perf_counter() - t0) / repeat

    return {"n_samples": len(T), "n_nodes": forest.n_nodes_, "fit_s": fit_s,
            "batch_rows": len(batch), "batch_s": per_call(forest.predict, batch, 3),
            "batch_sklearn_s": per_call(reference.predict, batch, 1),
            "small_us": 1e6 * per_call(forest.predict, small, 2000),
            "small_sklearn_us": 1e6 * per_call(reference.predict, small, 50)}


def format_trees(r: dict) -> str:
    return (f"extra trees (50, K = all, n_min = 2) on {r['n_samples']} mountain-car samples: fit {r['fit_s']:.2f} s "
            f"({r['n_nodes']} nodes); predict {r['batch_rows']} rows {r['batch_s']:.2f} s compiled vs "
            f"{r['batch_sklearn_s']:.2f} s scikit-learn; 10 rows per call {r['small_us']:.0f} us vs "
            f"{r['small_sklearn_us']:.0f} us")


def trees_iterations(mc_sizes=(20, 50), mc_iterations=(50, 150), noise=(1, 4), noise_iterations=(20, 50)) -> list[dict]:
    """Tree-based Fitted-Q with fewer iterations than LWPR: what does it cost?

    Run 0 of the baselines' experiments (the seeds of the LWPR runs beside
    them) with each iteration count: mountain car's criteria for each size,
    Table II's average balance time for each number of noise problems.  The
    measurement behind the baselines' 50 and 20 iterations (notebooks 02 and
    03); it runs for about ten minutes.
    """
    from . import baselines
    from .runner import seed_sequence

    def run(problem, value, iterations):
        if problem == "mountain_car":
            seed = seed_sequence("mountain_car_constant_D", {"d": 25.0, "n_trajectories": value}, 0)
            setting, fn = {"method": "trees", "n_trajectories": value}, baselines.run_mountain_car
        else:
            seed = seed_sequence("table2", {"n_noise": value}, 0)
            setting, fn = {"method": "trees", "n_noise": value}, baselines.run_table2
        return fn(setting, np.random.default_rng(seed), trees_iterations=iterations)

    rows = []
    for n in mc_sizes:
        for its in mc_iterations:
            r = run("mountain_car", n, its)
            rows.append({"problem": "mountain_car", "size": n, "iterations": its, "E[n]": r["E[n]"],
                         "success": r["success"], "bellman_residual": r["bellman_residual"]})
    for k in noise:
        for its in noise_iterations:
            r = run("table2", k, its)
            rows.append({"problem": f"pendulum + {k} noise", "size": r["n_transitions"], "iterations": its,
                         "average_length": r["average_length"]})
    return rows


def files_benchmark(n_in: int = 10, n_samples: int = 1000, seed: int = 0, repeats: int = 3) -> dict:
    """Seconds to save and load a model of ``n_in`` inputs and about a thousand fields, in both file formats.

    The model: ``n_samples`` uniform inputs and the cross function of the
    first two, narrow fields (``init_D = 50``), so that most samples open a
    field of their own.  Best of ``repeats``; the files go to a temporary folder.
    """
    import tempfile
    from pathlib import Path

    from ..lwpr.datasets import cross_data

    X, y = cross_data(n_samples, n_in=n_in, seed=seed)
    model = LWPR(n_in, init_D=50.0, update_D=False).fit(X, y)
    out = {"n_in": n_in, "n_rfs": model.n_rfs}
    folder = Path(tempfile.mkdtemp(prefix="lwprfq-bench-"))
    for fmt in ("binary", "xml"):
        path = folder / f"model.{'xml' if fmt == 'xml' else 'bin'}"
        save_s = load_s = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            model.save(path)
            save_s = min(save_s, time.perf_counter() - t0)
            t0 = time.perf_counter()
            LWPR.load(path)
            load_s = min(load_s, time.perf_counter() - t0)
        out[fmt] = {"save_s": save_s, "load_s": load_s, "bytes": path.stat().st_size}
    return out


def format_files(r: dict) -> str:
    return "\n".join(f"C library's {fmt} file, {r['n_in']} inputs, {r['n_rfs']} fields ({r[fmt]['bytes']} bytes): "
                     f"save {1e3 * r[fmt]['save_s']:.1f} ms, load {1e3 * r[fmt]['load_s']:.1f} ms"
                     for fmt in ("binary", "xml"))


def derivatives_benchmark(seed: int = 0, n_rows: int = 1_000_000, n_calls: int = 2000, c_library=None) -> dict:
    """Rows per second of predict_jacobian and predict on cross2d's model, and microseconds of one-row calls.

    The model is the bench's cross2d task (learnt metric, about 50 fields);
    batch figures are on ``n_rows`` uniform rows, one-row figures the best of
    three loops of ``n_calls`` calls (``predict(x[None, :])``,
    ``predict_jacobian(x[None, :])``, ``update(x, y)`` with y a float and a
    one-element array, each update on a copy of the model).  With
    ``c_library`` (the path of the C library's ``liblwpr.so``) the C
    library's ``lwpr_predict``, ``lwpr_predict_J`` and ``lwpr_update`` on the
    same model through ctypes are timed too, each loop interleaved with ours.
    """
    task = TASKS["cross2d"]
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (task.n_train, 2))
    y = cross2d(X) + 0.1 * rng.standard_normal(task.n_train)
    model = LWPR(2, **task.params).fit(X, y, n_epochs=task.n_epochs, shuffle=True, random_state=seed)
    Q = rng.uniform(-1.0, 1.0, (n_rows, 2))
    model.predict_jacobian(Q[:2])  # compiles or loads the kernels
    model.predict(Q[:2])
    t0 = time.perf_counter()
    model.predict_jacobian(Q)
    t_jac = time.perf_counter() - t0
    t0 = time.perf_counter()
    model.predict(Q)
    t_pred = time.perf_counter() - t0
    rows = [X[i % X.shape[0]][None, :].copy() for i in range(n_calls)]

    def per_call(f):
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            for i in range(n_calls):
                f(i)
            best = min(best, time.perf_counter() - t0)
        return 1e6 * best / n_calls

    floats = [float(v) for v in y[np.arange(n_calls) % y.size]]
    arrays = [np.array([v]) for v in floats]
    single, single_a = copy.deepcopy(model), copy.deepcopy(model)
    calls = {"predict_us": lambda i: model.predict(rows[i]),
             "jacobian_us": lambda i: model.predict_jacobian(rows[i]),
             "update_float_us": lambda i: single.update(rows[i][0], floats[i]),
             "update_array_us": lambda i: single_a.update(rows[i][0], arrays[i])}
    if c_library is not None:
        calls |= _c_library_calls(c_library, model, rows, arrays)
    times = {name: np.inf for name in calls}
    for _ in range(3):  # interleaved: a slower spell of the machine falls on every call alike
        for name, f in calls.items():
            times[name] = min(times[name], per_call(f))
    return {"n_rfs": model.n_rfs, "jacobian_rows_per_s": n_rows / t_jac, "predict_rows_per_s": n_rows / t_pred,
            **times}


#: bytes reserved for the C library's ``LWPR_Model`` struct (a few hundred bytes of parameters and pointers)
_C_MODEL_BYTES = 1 << 16


def _c_library_calls(library, model, rows, arrays) -> dict:
    """The C library's one-row calls through ctypes on the same model (our writer, its reader), by name.

    Pointers are made once, before timing: the C library's best case.
    """
    import ctypes
    import tempfile
    from pathlib import Path

    lib = ctypes.CDLL(str(library))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.lwpr_predict.argtypes = [ctypes.c_void_p, dp, ctypes.c_double, dp, dp, dp]
    lib.lwpr_predict_J.argtypes = [ctypes.c_void_p, dp, ctypes.c_double, dp, dp]
    lib.lwpr_update.argtypes = [ctypes.c_void_p, dp, dp, dp, dp]
    handles = []
    for _ in range(2):  # one to predict from, one to learn
        handle = ctypes.create_string_buffer(_C_MODEL_BYTES)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "model.bin"
            model.save(path)
            if lib.lwpr_read_binary(handle, str(path).encode()) != 1:
                raise RuntimeError(f"{library}: lwpr_read_binary could not read the model we wrote")
        handles.append(handle)
    keep = [np.ascontiguousarray(r[0]) for r in rows] + list(arrays)
    xs = [a.ctypes.data_as(dp) for a in keep[:len(rows)]]
    ys = [a.ctypes.data_as(dp) for a in keep[len(rows):]]
    out, J = np.zeros(1), np.zeros(model.n_in_)
    out_p, J_p = out.ctypes.data_as(dp), J.ctypes.data_as(dp)
    calls = {"c_predict_us": lambda i: lib.lwpr_predict(handles[0], xs[i], 0.001, out_p, None, None),
             "c_jacobian_us": lambda i: lib.lwpr_predict_J(handles[0], xs[i], 0.001, out_p, J_p),
             "c_update_us": lambda i: lib.lwpr_update(handles[1], xs[i], ys[i], out_p, None)}
    for f in calls.values():
        f.keeps = (keep, out, J, handles)  # the arrays and structs the pointers point into live as long as the calls
    return calls


def format_derivatives(r: dict) -> str:
    return (f"cross2d ({r['n_rfs']} fields): predict_jacobian {r['jacobian_rows_per_s'] / 1e6:.2f}M rows/s, predict "
            f"{r['predict_rows_per_s'] / 1e6:.2f}M rows/s "
            f"(ratio {r['predict_rows_per_s'] / r['jacobian_rows_per_s']:.2f}); "
            f"one row: predict {r['predict_us']:.2f} us, predict_jacobian {r['jacobian_us']:.2f} us, update "
            f"{r['update_float_us']:.2f} us (float y), {r['update_array_us']:.2f} us (array y)"
            + (f"; the C library through ctypes: predict {r['c_predict_us']:.2f} us, predict_J "
               f"{r['c_jacobian_us']:.2f} us, update {r['c_update_us']:.2f} us" if "c_predict_us" in r else ""))
