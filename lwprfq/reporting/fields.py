"""Receptive fields drawn: the activation ellipses of a 2-D LWPR model (notebook 00)."""

from __future__ import annotations

import numpy as np


def rf_ellipse(center, D, w: float = 0.1, n: int = 100) -> np.ndarray:
    """Points (n, 2) of the contour where a 2-D receptive field's activation is ``w``."""
    radius = np.sqrt(-2.0 * np.log(w))
    vals, vecs = np.linalg.eigh(np.asarray(D)[:2, :2])
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return (vecs @ (circle * (radius / np.sqrt(vals))[:, None])).T + np.asarray(center)[:2]


def plot_receptive_fields(model, ax=None, w: float = 0.1, output: int = 0, **line):
    """Draw each receptive field of a 2-D LWPR model as its activation-``w`` ellipse."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    rfs = model.receptive_fields(output)
    opts = {"color": "C3", "lw": 0.8, "marker": ""} | line
    for c, D in zip(rfs.center, rfs.D):
        pts = rf_ellipse(c, D, w)
        ax.plot(pts[:, 0], pts[:, 1], **opts)
    ax.plot(rfs.center[:, 0], rfs.center[:, 1], "+", color=opts["color"], ms=5, lw=0)
    ax.set_aspect("equal")
    return ax
