"""The benchmark problems of the paper, with gymnasium-style APIs."""

from .base import Environment
from .mountain_car import MountainCar
from .pendulum import InvertedPendulum
from .product import NoiseProblem, Product


def pendulum_with_noise(k: int) -> Product:
    """The inverted pendulum crossed with ``k`` noise problems (Table II)."""
    return Product(InvertedPendulum(), *[NoiseProblem() for _ in range(k)])


__all__ = ["Environment", "InvertedPendulum", "MountainCar", "NoiseProblem", "Product", "pendulum_with_noise"]
