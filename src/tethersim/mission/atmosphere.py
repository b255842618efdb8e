"""Atmospheric density as a piecewise-exponential function of geometric altitude.

Between two nodes ``(h_k, rho_k)`` and ``(h_k+1, rho_k+1)`` the density is
``rho_k exp(-(h - h_k) / H_k)`` with ``1 / H_k = ln(rho_k / rho_k+1) / (h_k+1 - h_k)``: the
log-linear interpolation of the table, exactly. Each interval is a *layer*; the flight
integrator (:mod:`tethersim.mission.flight`) carries one layer's three numbers as runtime
parameters and switches layer at located altitude events, so that its Taylor series never
straddles a kink of the density. Below the first node and above the last one the end
layers are extended.

:data:`US76` is the U.S. Standard Atmosphere 1976 from 0 to 1000 km (geometric altitude):

- 0 to 86 km: computed here from the standard's defining equations (hydrostatic layers of
  constant molecular-scale-temperature gradient in geopotential altitude, its constants
  ``r0, g0', M0, R*``, ``T0 = 288.15 K``, ``P0 = 101325 Pa``) at every kilometre and at the
  layer boundaries, so that no kink of the temperature profile falls inside an interval.
  The log-linear interpolation error between these nodes is below 5e-4 (the curvature of
  ``ln rho`` in a gradient layer is ``(g0' M0 / (R* L) - 1) (L / T)^2``, at most
  3.7e-3 km^-2 just below the tropopause, times ``dh^2 / 8``).
- 86 to 1000 km: the standard's tabulated densities at 23 altitudes (4 significant digits;
  U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562, NASA-TM-X-74335, Table I). Between
  these sparse nodes the log-linear interpolation departs from the standard by up to about
  3 % at mid-interval between 100 and 130 km, where the scale height changes fastest
  (``dh^2 / 8 * d(1/H)/dh`` with ``dh = 10 km``); this barely matters for an entry, whose
  deceleration and heating peak below 80 km.

Why a table and not a package: the U.S. 1976 implementations on PyPI either stop at 86 km
(they implement the lower atmosphere only) or bring heavy dependencies the numeric core
forbids (``ussa1976`` returns xarray Datasets and needs netCDF4; it also departs from the
printed table above 110 km by up to 7 %, e.g. 2.617e-10 vs 2.541e-10 kg/m^3 at 200 km in
version 0.3.4). And the flight integrator needs the density as a heyoka expression, which
a piecewise exponential is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from tethersim.mission.errors import CapsuleError, require_positive

__all__ = [
    "US76",
    "US76_LOWER_LAYERS",
    "US76_UPPER_TABLE",
    "Layer",
    "PiecewiseExponentialAtmosphere",
    "exponential_atmosphere",
    "us76_lower_density",
]

# U.S. Standard Atmosphere 1976 constants (NOAA-S/T 76-1562, section 1.2).
US76_EARTH_RADIUS = 6356766.0  # m, r0 of the geopotential altitude
US76_G0 = 9.80665  # m^2 s^-2 m'^-1 (standard gravity per geopotential metre)
US76_MOLAR_MASS = 28.9644  # kg/kmol, M0, sea-level mean molecular weight
US76_GAS_CONSTANT = 8.31432e3  # J kmol^-1 K^-1, R*
US76_T0 = 288.15  # K
US76_P0 = 101325.0  # Pa

#: Base geopotential altitude [m'] and molecular-scale-temperature gradient [K/m'] of the
#: seven layers from 0 to 84.852 km' (86 km geometric).
US76_LOWER_LAYERS = (
    (0.0, -6.5e-3),
    (11000.0, 0.0),
    (20000.0, 1.0e-3),
    (32000.0, 2.8e-3),
    (47000.0, 0.0),
    (51000.0, -2.8e-3),
    (71000.0, -2.0e-3),
)
US76_LOWER_TOP = 84852.0  # m', geopotential altitude of 86 km geometric

#: Density [kg/m^3] of the U.S. Standard Atmosphere 1976 at geometric altitudes [m] from
#: 86 to 1000 km, as tabulated in NOAA-S/T 76-1562 (Table I, 4 significant digits).
US76_UPPER_TABLE = (
    (86e3, 6.958e-6), (90e3, 3.416e-6), (100e3, 5.604e-7), (110e3, 9.708e-8), (115e3, 4.289e-8),
    (120e3, 2.222e-8), (130e3, 8.152e-9), (140e3, 3.831e-9), (150e3, 2.076e-9), (175e3, 6.339e-10),
    (180e3, 5.194e-10), (200e3, 2.541e-10), (250e3, 6.073e-11), (300e3, 1.916e-11),
    (350e3, 7.014e-12), (400e3, 2.803e-12), (450e3, 1.184e-12), (500e3, 5.215e-13),
    (600e3, 1.137e-13), (700e3, 3.070e-14), (800e3, 1.136e-14), (900e3, 5.759e-15),
    (1000e3, 3.561e-15),
)


def _lower_bases() -> list[tuple[float, float, float, float]]:
    """(H_b, L_b, T_b, P_b) of each lower layer, from the sea-level values up."""
    bases = []
    T, P = US76_T0, US76_P0
    tops = [b for b, _ in US76_LOWER_LAYERS[1:]] + [US76_LOWER_TOP]
    for (H_b, L_b), H_top in zip(US76_LOWER_LAYERS, tops):
        bases.append((H_b, L_b, T, P))
        T, P = _layer_temperature_pressure(H_top, H_b, L_b, T, P)
    return bases


def _layer_temperature_pressure(H: float, H_b: float, L_b: float, T_b: float, P_b: float) -> tuple[float, float]:
    """Molecular-scale temperature [K] and pressure [Pa] at geopotential ``H`` [m'] in a layer."""
    exponent = US76_G0 * US76_MOLAR_MASS / US76_GAS_CONSTANT  # K/m'
    if L_b == 0.0:
        return T_b, P_b * math.exp(-exponent * (H - H_b) / T_b)
    T = T_b + L_b * (H - H_b)
    return T, P_b * (T_b / T) ** (exponent / L_b)


def us76_lower_density(altitude: float) -> float:
    """U.S. Standard Atmosphere 1976 density [kg/m^3] at geometric ``altitude`` in [0, 86] km [m].

    From the defining equations: ``rho = P M0 / (R* T_M)`` with the molecular-scale
    temperature ``T_M`` (which also accounts for the molecular-weight change above 80 km).
    """
    if not 0.0 <= altitude <= 86e3:
        raise CapsuleError(f"altitude = {altitude!r} m: the lower U.S. 1976 atmosphere covers 0 to 86000 m")
    H = US76_EARTH_RADIUS * altitude / (US76_EARTH_RADIUS + altitude)
    H = min(H, US76_LOWER_TOP)
    bases = _lower_bases()
    H_b, L_b, T_b, P_b = next(b for b in reversed(bases) if b[0] <= H)
    T, P = _layer_temperature_pressure(H, H_b, L_b, T_b, P_b)
    return P * US76_MOLAR_MASS / (US76_GAS_CONSTANT * T)


@dataclass(frozen=True)
class Layer:
    """One exponential layer: ``rho = base_density exp(-(h - base_altitude) * inverse_scale_height)``.

    Attributes
    ----------
    lower, upper : float
        Altitude range of the layer [m] (``-inf`` / ``+inf`` for the extended end layers).
    base_altitude : float
        [m].
    base_density : float
        [kg/m^3].
    inverse_scale_height : float
        ``1 / H`` [1/m].
    """

    lower: float
    upper: float
    base_altitude: float
    base_density: float
    inverse_scale_height: float


class PiecewiseExponentialAtmosphere:
    """Density interpolated log-linearly in a table of (altitude, density) nodes.

    Parameters
    ----------
    altitudes : sequence of float
        Geometric altitudes of the nodes [m], strictly increasing, at least two.
    densities : sequence of float
        Densities at the nodes [kg/m^3], positive (a density that grows with altitude
        is accepted: its layer has a negative scale height).
    name : str
        A label for results and messages.
    """

    def __init__(self, altitudes: ArrayLike, densities: ArrayLike, name: str) -> None:
        h = np.asarray(altitudes, dtype=float)
        rho = np.asarray(densities, dtype=float)
        if h.ndim != 1 or h.shape != rho.shape or h.size < 2:
            raise CapsuleError(f"altitudes (shape {h.shape}) and densities (shape {rho.shape}): expected two "
                               "1-D sequences of the same length, at least 2")
        if not (np.all(np.isfinite(h)) and np.all(np.diff(h) > 0.0)):
            raise CapsuleError(f"altitudes = {h.tolist()!r} m: must be finite and strictly increasing")
        if not (np.all(np.isfinite(rho)) and np.all(rho > 0.0)):
            bad = float(rho[~(np.isfinite(rho) & (rho > 0.0))][0])
            raise CapsuleError(f"density = {bad!r} kg/m^3 in the table: every density must be positive and finite")
        self.name = name
        self.altitudes = h
        self.densities = rho
        self.inverse_scale_heights = np.log(rho[:-1] / rho[1:]) / np.diff(h)

    @property
    def n_layers(self) -> int:
        """Number of layers (intervals between nodes)."""
        return self.altitudes.size - 1

    def layer_index(self, altitude: float) -> int:
        """Index of the layer holding ``altitude`` [m]; a node belongs to the layer above it."""
        k = int(np.searchsorted(self.altitudes, altitude, side="right")) - 1
        return min(max(k, 0), self.n_layers - 1)

    def layer(self, index: int) -> Layer:
        """The layer of index ``index`` (0 is the lowest)."""
        if not 0 <= index < self.n_layers:
            raise CapsuleError(f"layer index = {index!r}: expected 0 to {self.n_layers - 1}")
        lower = -math.inf if index == 0 else float(self.altitudes[index])
        upper = math.inf if index == self.n_layers - 1 else float(self.altitudes[index + 1])
        return Layer(lower, upper, float(self.altitudes[index]), float(self.densities[index]),
                     float(self.inverse_scale_heights[index]))

    def density(self, altitude: float | np.ndarray) -> float | np.ndarray:
        """Density [kg/m^3] at geometric ``altitude`` [m] (scalar or array)."""
        h = np.asarray(altitude, dtype=float)
        k = np.clip(np.searchsorted(self.altitudes, h, side="right") - 1, 0, self.n_layers - 1)
        rho = self.densities[k] * np.exp(-(h - self.altitudes[k]) * self.inverse_scale_heights[k])
        return float(rho) if rho.ndim == 0 else rho

    def __repr__(self) -> str:
        return (f"PiecewiseExponentialAtmosphere({self.name!r}, {self.n_layers} layers, "
                f"{self.altitudes[0]:.6g} to {self.altitudes[-1]:.6g} m)")


def exponential_atmosphere(surface_density: float, scale_height: float) -> PiecewiseExponentialAtmosphere:
    """``rho = surface_density exp(-h / scale_height)`` everywhere (one layer).

    Parameters
    ----------
    surface_density : float
        ``rho0`` at ``h = 0`` [kg/m^3].
    scale_height : float
        ``H`` [m].
    """
    rho0 = require_positive("surface_density", surface_density, "kg/m^3")
    H = require_positive("scale_height", scale_height, "m")
    return PiecewiseExponentialAtmosphere([0.0, H], [rho0, rho0 / math.e],
                                          name=f"exponential (rho0 = {rho0:.6g} kg/m^3, H = {H:.6g} m)")


def _us76_nodes() -> tuple[np.ndarray, np.ndarray]:
    """The nodes of :data:`US76`: every km and each layer boundary to 86 km, then the table."""
    r0 = US76_EARTH_RADIUS
    boundaries = [r0 * H / (r0 - H) for H, _ in US76_LOWER_LAYERS[1:]]  # geometric altitudes [m]
    lower = np.union1d(np.arange(0.0, 86e3, 1e3), np.asarray(boundaries))
    lower_rho = [us76_lower_density(h) for h in lower]
    upper_h = [h for h, _ in US76_UPPER_TABLE]
    upper_rho = [rho for _, rho in US76_UPPER_TABLE]
    return np.concatenate([lower, upper_h]), np.concatenate([lower_rho, upper_rho])


#: The U.S. Standard Atmosphere 1976, 0 to 1000 km (see the module notes).
US76 = PiecewiseExponentialAtmosphere(*_us76_nodes(), name="U.S. Standard Atmosphere 1976")
