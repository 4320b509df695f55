"""The relevance of each input to a fitted LWPR model."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq import LWPR
from lwprfq.lwpr.relevance import relevance


def _fit(update_D, seed=0, n=4000):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 4))  # inputs 0 and 1 matter, 2 and 3 are noise
    y = np.sin(2 * X[:, 0]) + X[:, 1] ** 2
    model = LWPR(4, init_D=4.0, update_D=update_D, meta=update_D, penalty=1e-4)
    return model.fit(X, y, n_epochs=3)


@pytest.fixture(scope="module")
def constant():
    return _fit(False)


def test_pls_directions_weigh_the_relevant_inputs(constant):
    rel = relevance(constant)
    assert rel.directions.shape == (int(constant.receptive_fields().trusted.sum()), 4)
    np.testing.assert_allclose(rel.directions.sum(axis=1), 1.0)
    overall = rel.overall_directions
    assert overall[:2].sum() > 0.8, overall
    assert overall[2:].max() < 0.25 / 2, overall  # below half the uniform share


def test_a_constant_metric_is_uniform_and_a_learnt_one_is_not(constant):
    np.testing.assert_allclose(relevance(constant).metric, 0.25)
    learnt = relevance(_fit(True)).metric
    np.testing.assert_allclose(learnt.sum(axis=1), 1.0)
    assert np.abs(learnt - 0.25).max() > 0.01


def test_relevance_needs_an_lwpr_model():
    with pytest.raises(ValueError, match="LWPR"):
        relevance(object())
