"""The error of the capsule package and its checks; every message names the field, value and unit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["CapsuleError", "require_finite", "require_non_negative", "require_positive", "require_vector3"]


class CapsuleError(ValueError):
    """An input of the release, orbit or flight computations is impossible."""


def require_finite(name: str, value: object, unit: str) -> float:
    """``value`` as a float; raises :class:`CapsuleError` naming ``name`` and ``unit`` if it is not a finite real."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        # numpy scalars, and whatever else float() takes: it raises the errors caught here for
        # the rest, which is why the value is passed on untyped.
        convertible: Any = value
        try:
            number = float(convertible)
        except (TypeError, ValueError):
            raise CapsuleError(f"{name} = {value!r} {unit}: expected a real number") from None
    else:
        number = float(value)
    if not math.isfinite(number):
        raise CapsuleError(f"{name} = {value!r} {unit}: must be finite")
    return number


def require_positive(name: str, value: object, unit: str) -> float:
    """``value`` as a float, checked finite and ``> 0``."""
    number = require_finite(name, value, unit)
    if number <= 0.0:
        raise CapsuleError(f"{name} = {value!r} {unit}: must be positive")
    return number


def require_non_negative(name: str, value: object, unit: str) -> float:
    """``value`` as a float, checked finite and ``>= 0``."""
    number = require_finite(name, value, unit)
    if number < 0.0:
        raise CapsuleError(f"{name} = {value!r} {unit}: cannot be negative")
    return number


def require_vector3(name: str, value: ArrayLike, unit: str) -> np.ndarray:
    """``value`` as a float array of shape (3,), checked finite."""
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,):
        raise CapsuleError(f"{name} = {value!r} {unit}: expected 3 components, got shape {vector.shape}")
    if not np.all(np.isfinite(vector)):
        raise CapsuleError(f"{name} = {vector.tolist()!r} {unit}: every component must be finite")
    return vector
