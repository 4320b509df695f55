"""Locally Weighted Projection Regression."""

from .model import LWPR, ReceptiveFields

__all__ = ["LWPR", "ReceptiveFields"]
