"""Models written by the LWPR C library, read by LWPR.load: what the C library computes from the same files.

The files and the C library's own predictions on them are in
tests/data/lwpr_c_models (copied from shared/; its README says how they
were made).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lwprfq import LWPR
from lwprfq.lwpr.cformat import LWPRFileError

DATA = Path(__file__).resolve().parent / "data" / "lwpr_c_models"
MODELS = ("cross2d_meta", "sinc1d_bisquare", "multi3d2out")


def expected(name):
    return np.load(DATA / f"{name}.npz")


def as_c(a, like):
    return np.asarray(a).reshape(like.shape)


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("suffix, prefix", [("bin", ""), ("xml", "xml_")])
def test_a_c_model_predicts_what_the_c_library_predicts_from_the_same_file(name, suffix, prefix):
    c = expected(name)
    model = LWPR.load(DATA / f"{name}.{suffix}")
    assert model.n_rfs_per_output == tuple(int(k) for k in c["n_rfs"])
    y, conf = model.predict(c["X_test"], return_conf=True)
    np.testing.assert_allclose(as_c(y, c[prefix + "y"]), c[prefix + "y"], rtol=1e-10, atol=0)
    # 1e20 where no trusted field is active, as the C library; one sinc point's bound is 3e-10 there
    # and 0 here (a variance that cancels to rounding), hence the absolute tolerance
    np.testing.assert_allclose(as_c(conf, c[prefix + "conf"]), c[prefix + "conf"], rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("name", MODELS)
def test_every_parameter_and_statistic_comes_back(name):
    binary, xml = LWPR.load(DATA / f"{name}.bin"), LWPR.load(DATA / f"{name}.xml")
    params, from_xml = binary.get_params(), xml.get_params()
    assert params.keys() == from_xml.keys()
    for key, value in params.items():  # the XML's six decimals: the same parameters to 1e-6
        if isinstance(value, (str, bool, type(None))):
            assert from_xml[key] == value, key
        else:
            np.testing.assert_allclose(np.asarray(from_xml[key], float), np.asarray(value, float), rtol=1e-6,
                                       atol=1e-6, err_msg=key)
    assert binary.n_data_ == xml.n_data_ > 0 and binary.name_ == xml.name_
    np.testing.assert_allclose(binary.mean_x_, xml.mean_x_, atol=1e-6)
    assert binary.n_pruned == xml.n_pruned


def test_the_c_files_parameters_are_those_their_readme_states():
    cross = LWPR.load(DATA / "cross2d_meta.bin").get_params()
    assert (cross["diag_only"], cross["update_D"], cross["meta"], cross["meta_rate"]) == (False, True, True, 250.0)
    assert cross["w_gen"] == 0.2 and cross["penalty"] == 1e-6
    np.testing.assert_array_equal(cross["init_D"], 50.0 * np.eye(2))
    sinc = LWPR.load(DATA / "sinc1d_bisquare.xml").get_params()
    assert sinc["kernel"] == "bisquare" and sinc["w_prune"] == 0.9
    multi = LWPR.load(DATA / "multi3d2out.bin").get_params()
    np.testing.assert_array_equal(multi["norm_in"], [3.0, 10.0, 0.025])
    np.testing.assert_array_equal(multi["norm_out"], [0.5, 2.0])


@pytest.mark.parametrize("name", MODELS)
def test_a_loaded_model_learns_on_as_the_c_library_does(name):
    c = expected(name)
    model = LWPR.load(DATA / f"{name}.bin")
    Y = c["Y_more"] if c["Y_more"].shape[1] > 1 else c["Y_more"][:, 0]
    model.partial_fit(c["X_more"], Y)
    assert model.n_rfs_per_output == tuple(int(k) for k in c["n_rfs_after"])
    y, conf = model.predict(c["X_test"], return_conf=True)
    np.testing.assert_allclose(as_c(y, c["after_y"]), c["after_y"], rtol=1e-7, atol=0)
    np.testing.assert_allclose(as_c(conf, c["after_conf"]), c["after_conf"], rtol=1e-7, atol=1e-9)


def damaged(tmp_path, name, edit):
    data = (DATA / name).read_bytes()
    path = tmp_path / name
    path.write_bytes(edit(data))
    return path


@pytest.mark.parametrize("name, edit, says", [
    ("sinc1d_bisquare.bin", lambda b: b[:1000], "truncated: the file ends in"),
    ("sinc1d_bisquare.bin", lambda b: b"JUNK" + b[4:], "not a model of the LWPR C library"),
    ("sinc1d_bisquare.bin", lambda b: b[:4] + (-2).to_bytes(4, "little", signed=True) + b[8:],
     "binary format version -2"),
    ("sinc1d_bisquare.bin", lambda b: b + b"extra", "bytes follow the end mark"),
    ("sinc1d_bisquare.bin", lambda b: b.replace(b"SUBM", b"SUBX", 1), "expected 'SUBM'"),
    ("sinc1d_bisquare.xml", lambda b: b[: len(b) // 2], "not well-formed XML"),
    ("sinc1d_bisquare.xml", lambda b: b.replace(b"name='w_gen'", b"name='w_gem'", 1), "no element named 'w_gen'"),
    ("sinc1d_bisquare.xml", lambda b: b.replace(b"<scalar name='beta0'>", b"<scalar name='beta0'> x1", 1),
     "beta0 holds a value that does not parse"),
    ("sinc1d_bisquare.xml", lambda b: b.replace(b"numRFS='22'", b"numRFS='23'", 1),
     "declares 23 fields and holds 22"),
])
def test_a_bad_file_is_refused_naming_the_file_and_what_is_wrong(tmp_path, name, edit, says):
    path = damaged(tmp_path, name, edit)
    with pytest.raises(LWPRFileError) as err:
        LWPR.load(path)
    assert str(path) in str(err.value) and says in str(err.value)


def test_a_missing_file_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        LWPR.load(tmp_path / "nothing.bin")


@pytest.mark.parametrize("name", MODELS)
def test_saving_a_c_model_writes_the_c_librarys_own_bytes(tmp_path, name):
    model = LWPR.load(DATA / f"{name}.bin")
    model.save(tmp_path / "again.bin")
    assert (tmp_path / "again.bin").read_bytes() == (DATA / f"{name}.bin").read_bytes()


@pytest.mark.parametrize("name", MODELS)
def test_our_xml_keeps_every_digit(tmp_path, name):
    model = LWPR.load(DATA / f"{name}.bin")
    model.save(tmp_path / "model.xml")
    assert (tmp_path / "model.xml").read_bytes().startswith(b"<?xml version='1.0' encoding='US-ASCII' ?>\n<LWPR ")
    again = LWPR.load(tmp_path / "model.xml")
    assert again == model and again.name_ == model.name_
    np.testing.assert_array_equal(again.predict(expected(name)["X_test"]), model.predict(expected(name)["X_test"]))
    model.save(tmp_path / "model.dat", format="xml")  # the format chosen by argument, not by suffix
    assert LWPR.load(tmp_path / "model.dat") == model


def test_a_model_of_ours_survives_saving_and_loading_in_both_formats(tmp_path):
    from lwprfq.lwpr.datasets import cross_data

    X, y = cross_data(300, n_in=3, seed=5)
    Y = np.column_stack([y, -2.0 * y + X[:, 2]])
    for params in ({"diag_only": False, "meta": True}, {"kernel": "bisquare", "norm_in": [1.0, 2.0, 0.5]}):
        model = LWPR(3, init_D=20.0, w_gen=0.2, **params).fit(X, Y, n_epochs=3)
        for suffix in ("bin", "xml"):
            model.save(tmp_path / f"m.{suffix}")
            again = LWPR.load(tmp_path / f"m.{suffix}")
            # every field of every output, bit for bit (the parameters may now be matrices: compared below)
            assert again.n_data_ == model.n_data_ and all(a.equals(b) for a, b in zip(again.stores_, model.stores_))
            p, q = model.get_params(), again.get_params()
            for key in ("w_gen", "w_prune", "penalty", "meta", "meta_rate", "diag_only", "update_D", "kernel",
                        "init_lambda", "final_lambda", "tau_lambda", "init_S2", "add_threshold"):
                assert p[key] == q[key], key
            # the rest come back as the vectors and matrices the model used
            np.testing.assert_array_equal(q["norm_in"], np.broadcast_to(p["norm_in"], 3))
            np.testing.assert_array_equal(q["init_D"], np.full(3, 20.0) if p["diag_only"] else 20.0 * np.eye(3))
            np.testing.assert_array_equal(q["init_alpha"], np.full((3, 3), 50.0))
            assert (q["n_in"], q["n_out"]) == (3, 2)
            np.testing.assert_array_equal(again.predict(X[:50]), model.predict(X[:50]))
            again.partial_fit(X[:20], Y[:20])  # and learning goes on as it would have
            np.testing.assert_array_equal(again.predict(X[:50]), _learnt_on(model, X[:20], Y[:20]).predict(X[:50]))


def _learnt_on(model, X, Y):
    import copy

    other = copy.deepcopy(model)
    return other.partial_fit(X, Y)


def test_save_refuses_an_unknown_format_and_an_unfitted_model(tmp_path):
    model = LWPR.load(DATA / "sinc1d_bisquare.bin")
    with pytest.raises(ValueError, match="format must be 'binary' or 'xml'"):
        model.save(tmp_path / "m.bin", format="json")
    from lwprfq import NotFittedError

    with pytest.raises(NotFittedError):
        LWPR(2).save(tmp_path / "m.bin")


def close(ours, theirs, rtol):
    """Equal within ``rtol`` of each value, or of the array's scale where a value is near 0 (rounding)."""
    ok = np.isfinite(theirs)
    scale = np.max(np.abs(theirs[ok])) if ok.any() else 1.0
    np.testing.assert_allclose(ours[ok], theirs[ok], rtol=rtol, atol=rtol * scale)


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("suffix, prefix", [("bin", ""), ("xml", "xml_")])
def test_derivatives_and_activations_are_the_c_librarys(name, suffix, prefix):
    c = expected(name)
    model = LWPR.load(DATA / f"{name}.{suffix}")
    X = c["X_test"]
    y, J, conf, Jconf = model.predict_jacobian(X, return_conf=True)
    y2, J2, H = model.predict_hessian(X)
    np.testing.assert_array_equal(y, y2)
    np.testing.assert_array_equal(J, J2)
    np.testing.assert_allclose(as_c(y, c[prefix + "y"]), c[prefix + "y"], rtol=1e-10)
    close(as_c(J, c[prefix + "J"]), c[prefix + "J"], 1e-8)
    close(as_c(H, c[prefix + "H"]), c[prefix + "H"], 1e-8)
    close(as_c(Jconf, c[prefix + "Jconf"]), c[prefix + "Jconf"], 1e-8)  # NaN in C where conf is 0: see below
    assert np.all(as_c(Jconf, c[prefix + "Jconf"])[np.isnan(c[prefix + "Jconf"])] == 0.0)
    np.testing.assert_array_equal(conf, model.predict(X, return_conf=True)[1])
    np.testing.assert_allclose(as_c(model.max_activation(X), c[prefix + "max_w"]), c[prefix + "max_w"], rtol=1e-10)


@settings(max_examples=12, deadline=None)
@given(kernel=st.sampled_from(["gaussian", "bisquare"]), diag_only=st.booleans(), n_out=st.integers(1, 3),
       seed=st.integers(0, 10_000))
def test_derivatives_are_those_of_the_prediction_by_finite_differences(kernel, diag_only, n_out, seed):
    from lwprfq.lwpr.datasets import cross_data

    rng = np.random.default_rng(seed)
    X, y = cross_data(400, n_in=3, seed=seed)
    Y = np.column_stack([y * (o + 1) + o * X[:, 2] for o in range(n_out)])
    model = LWPR(3, init_D=8.0, w_gen=0.3, kernel=kernel, diag_only=diag_only, meta=not diag_only,
                 norm_in=[1.0, 2.0, 0.5], norm_out=np.arange(1.0, n_out + 1.0)).fit(X, Y, n_epochs=2)
    Q = rng.uniform(-0.8, 0.8, (20, 3))
    shape = (len(Q), n_out, 3)
    _, J, conf, Jconf = model.predict_jacobian(Q, return_conf=True, cutoff=0.0)
    _, J2, H = model.predict_hessian(Q, cutoff=0.0)
    J, Jconf, H = np.reshape(J, shape), np.reshape(Jconf, shape), np.reshape(H, shape + (3,))
    h = 1e-6
    for j in range(3):
        step = np.zeros(3)
        step[j] = h
        up, upc = model.predict(Q + step, return_conf=True, cutoff=0.0)
        down, downc = model.predict(Q - step, return_conf=True, cutoff=0.0)
        fd = (np.reshape(up, shape[:2]) - np.reshape(down, shape[:2])) / (2 * h)
        fdc = (np.reshape(upc, shape[:2]) - np.reshape(downc, shape[:2])) / (2 * h)
        np.testing.assert_allclose(J[:, :, j], fd, rtol=1e-5, atol=1e-5 * np.abs(J).max())
        np.testing.assert_allclose(Jconf[:, :, j], fdc, rtol=1e-4, atol=1e-4 * np.abs(Jconf).max())
        fdH = (np.reshape(model.predict_jacobian(Q + step, cutoff=0.0)[1], shape)
               - np.reshape(model.predict_jacobian(Q - step, cutoff=0.0)[1], shape)) / (2 * h)
        np.testing.assert_allclose(H[:, :, :, j], fdH, rtol=1e-4, atol=1e-4 * np.abs(H).max())
    np.testing.assert_allclose(H, np.swapaxes(H, 2, 3), rtol=1e-12, atol=1e-12 * np.abs(H).max())


def test_derivative_calls_refuse_bad_input_as_predict_does():
    model = LWPR.load(DATA / "multi3d2out.bin")
    with pytest.raises(ValueError, match="X has 2 features"):
        model.predict_jacobian(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="contains NaN"):
        model.predict_hessian(np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(ValueError, match="cutoff must lie in"):
        model.predict_jacobian(np.zeros((1, 3)), cutoff=1.5)
    from lwprfq import NotFittedError

    with pytest.raises(NotFittedError):
        LWPR(2).max_activation(np.zeros((1, 2)))


def test_one_element_targets_update_as_floats_do_and_derivatives_follow_learning():
    model = LWPR.load(DATA / "sinc1d_bisquare.bin")
    twin = LWPR.load(DATA / "sinc1d_bisquare.bin")
    x = np.array([0.3])
    before = model.predict_jacobian(x[None])[1].copy()
    assert model.update(x, np.array([0.9])) == twin.update(x, 0.9)
    assert model == twin
    after = model.predict_jacobian(x[None])[1]  # the cached field maps follow the new state
    np.testing.assert_array_equal(after, twin.predict_jacobian(x[None])[1])
    assert not np.array_equal(after, before)


def test_one_row_predictions_are_the_batchs_and_refuse_what_predict_refuses():
    from lwprfq.lwpr.datasets import cross_data

    X, y = cross_data(300, seed=2)
    model = LWPR(2, init_D=50.0, w_gen=0.2).fit(X, y, n_epochs=3)
    rows = np.array([model.predict(X[i:i + 1])[0] for i in range(100)])  # the first builds the path, the rest use it
    np.testing.assert_array_equal(rows, model.predict(X[:100]))
    for bad, says in ((np.array([[np.nan, 0.0]]), "contains NaN"), (np.zeros((1, 3)), "X has 3 features")):
        with pytest.raises(ValueError, match=says):
            model.predict(bad)
    model.update(X[0], 2.0)  # a new state: the path follows it
    np.testing.assert_array_equal(model.predict(X[:1]), model.predict(X[:2])[:1])
    model.kernel = "bisquare"  # a new parameter: so does it
    np.testing.assert_array_equal(model.predict(X[:1]), model.predict(X[:2])[:1])


def test_one_row_jacobians_are_the_batchs():
    from lwprfq.lwpr.datasets import cross_data

    X, y = cross_data(300, seed=4)
    model = LWPR(2, init_D=50.0, w_gen=0.2).fit(X, y, n_epochs=3)
    rows = [model.predict_jacobian(X[i:i + 1]) for i in range(50)]
    batch_y, batch_J = model.predict_jacobian(X[:50])
    np.testing.assert_array_equal(np.concatenate([r[0] for r in rows]), batch_y)
    np.testing.assert_array_equal(np.concatenate([r[1] for r in rows]), batch_J)
    with pytest.raises(ValueError, match="contains inf"):
        model.predict_jacobian(np.array([[np.inf, 0.0]]))
    model.update(X[0], -1.0)
    np.testing.assert_array_equal(model.predict_jacobian(X[:1])[1], model.predict_jacobian(X[:2])[1][:1])


@pytest.mark.parametrize("learn", ["partial_fit", "fit", "update"])
def test_the_one_row_paths_follow_every_way_of_learning(learn):
    from lwprfq.lwpr.datasets import cross_data

    X, y = cross_data(300, seed=5)
    model = LWPR(2, init_D=50.0, w_gen=0.2).fit(X[:100], y[:100])
    for _ in range(2):  # builds both paths
        model.predict(X[:1])
        model.predict_jacobian(X[:1])
    with pytest.raises(ValueError, match="contains NaN"):
        model.predict(np.array([[0.0, np.nan]]))  # refused on the path, which stays
    if learn == "update":
        for i in range(100, 104):  # the first builds update's own fast path, the others take it
            model.update(X[i], float(y[i]))
            here, batch = X[i:i + 1], X[[i, 0]]  # where the update changed the fields
            assert model.predict(here)[0] == model.predict(batch)[0]
            assert (model.predict_jacobian(here)[1][0] == model.predict_jacobian(batch)[1][0]).all()
    else:
        getattr(model, learn)(X[100:], y[100:])
    np.testing.assert_array_equal(model.predict(X[:1]), model.predict(X[:2])[:1])
    np.testing.assert_array_equal(model.predict_jacobian(X[:1])[1], model.predict_jacobian(X[:2])[1][:1])
