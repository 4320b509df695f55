"""The benchmark problems of the paper, with gymnasium-style APIs."""

from ..utils.validation import check_number
from .base import Environment
from .mountain_car import MountainCar
from .pendulum import InvertedPendulum
from .product import NoiseProblem, Product


def pendulum_with_noise(k: int) -> Product:
    """The inverted pendulum crossed with ``k`` noise problems (Table II); ``k`` an integer >= 0.

    Examples
    --------
    >>> from lwprfq import pendulum_with_noise
    >>> env = pendulum_with_noise(2)
    >>> env.state_dim, env.n_actions    # the pendulum's angle and velocity, and two noise inputs; 3 x 1 x 1 actions
    (4, 3)
    """
    k = check_number(k, "k", low=0, integer=True)
    return Product(InvertedPendulum(), *[NoiseProblem() for _ in range(k)])


__all__ = ["Environment", "InvertedPendulum", "MountainCar", "NoiseProblem", "Product", "pendulum_with_noise"]
