r"""The glider's outputs (wing acceleration, radiated power) for the sweep engine, on full
solutions and on reduced coordinates (:mod:`vibroacoustic.post.reduced`).

The sweep solves ``k`` drives as ``k`` right-hand sides: a solution is ``x`` of shape
``(n, k)`` (reduced coordinates ``y`` of shape ``(m, k)``), and every output has the drive
as its first dimension: ``accel`` ``(k,)``, ``accel_vector`` ``(k, 3)``, ``power``
``(k,)``. A one-dimensional ``x`` (``y``) is one drive.

The radiated power is one of :data:`POWER_METHODS`: the wet-surface power ``1/2 Re
\int p conj(v_n) dS`` (:func:`~vibroacoustic.post.power.wet_surface_power`), or the power
of the outgoing part of the field on the fluid/PML interface
(:class:`~vibroacoustic.post.outgoing.OutgoingWavePower`), which leaves out what the
truncation sends back (docs/low_frequency_power.md, "The outgoing-wave power").
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from geometry import names

from ..post.acceleration import SURFACE_AVERAGES, SurfaceAverages
from ..solve.frequency import Output

if TYPE_CHECKING:
    from ..post.acceleration import SurfaceAcceleration
    from ..post.outgoing import OutgoingWavePower

__all__ = ["GliderOutputs", "POWER_METHODS"]

#: What the ``power`` output is, by name.
POWER_METHODS = {
    "wet_surface": "radiated sound power 1/2 Re int p conj(v_n) dS over the wet surface, W",
    "outgoing": ("radiated sound power of the outgoing part of the field on the fluid/PML "
                 "interface, sum |a_nm|^2 / (2 rho c k^2) with p_nm(r) = a_nm h_n^(2)(kr) + "
                 "b_nm j_n(kr), W"),
}


def _columns(x: np.ndarray) -> np.ndarray:
    """``x`` as ``(rows, k)``: a one-dimensional ``x`` is one column."""
    x = np.asarray(x)
    return x.reshape(x.shape[0], -1)


class GliderOutputs:
    """The glider's outputs on the active unknowns: each embeds the solution (or the
    basis) into the full numbering and reads the structure's or the fluid's part.

    Parameters
    ----------
    n_full : int
        Unknowns of the full numbering (structure, then fluid).
    active : ndarray of int
        The solved unknowns in the full numbering.
    response : vibroacoustic.post.acceleration.SurfaceAcceleration
        The wing-front response.
    coupled : vibroacoustic.system.CoupledModel or None
        The coupled model (``None`` in vacuo: no power output).
    surface_average : {"rms", "mean_abs"}, optional
        Which surface average of ``|a|`` the ``accel`` output is (default ``rms``).
    power_method : {"wet_surface", "outgoing"}, optional
        What the ``power`` output is (:data:`POWER_METHODS`; default ``outgoing``, as in
        :class:`~vibroacoustic.models.glider.GliderSweep`).
        ``outgoing`` reads the pressure on the mesh's ``fluid_pml_interface`` (a sphere
        about the acoustic model's centre), with the harmonics up to the degree its nodes
        resolve (:func:`~vibroacoustic.post.outgoing.surface_degree`: 21 on the coarse
        glider).
    """

    def __init__(self, n_full: int, active: np.ndarray, response: SurfaceAcceleration,
                 coupled: Any, surface_average: str = "rms",
                 power_method: str = "outgoing") -> None:
        if surface_average not in SURFACE_AVERAGES:
            raise ValueError(f"surface_average={surface_average!r} is not allowed: must be "
                             f"one of {list(SURFACE_AVERAGES)}")
        if power_method not in POWER_METHODS:
            raise ValueError(f"power_method={power_method!r} is not allowed: must be one of "
                             f"{list(POWER_METHODS)}")
        self.n_full, self.active = n_full, active
        self.response, self.coupled = response, coupled
        self.surface_average = surface_average
        self.power_method = power_method
        self._outgoing: OutgoingWavePower | None = None
        self._reduced: tuple[np.ndarray, Any, Any] | None = None
        self._last: tuple[np.ndarray, float, SurfaceAverages] | None = None

    def full(self, x: np.ndarray) -> np.ndarray:
        out = np.zeros((self.n_full,) + x.shape[1:], dtype=complex)
        out[self.active] = x
        return out

    def acceleration(self, x: np.ndarray, omega: float) -> SurfaceAverages:
        """The wing's surface averages of a solution ``x`` (each with the drive first)."""
        return self._once(x, omega, lambda: self.response(self.full(_columns(x)), omega))

    def reduced_acceleration(self, basis: np.ndarray, y: np.ndarray, omega: float
                             ) -> SurfaceAverages:
        """The same from reduced coordinates ``y`` of ``basis``."""
        return self._once(y, omega, lambda: self.reduced(basis)[0](_columns(y), omega))

    def _once(self, x: np.ndarray, omega: float,
              compute: Callable[[], SurfaceAverages]) -> SurfaceAverages:
        """``compute()``, or its value for the same ``x`` (the object) and ``omega`` as the
        last call: ``accel_vector`` and ``accel`` are two outputs of one computation."""
        last = self._last
        if last is not None and last[0] is x and last[1] == omega:
            return last[2]
        value = compute()
        self._last = (x, omega, value)
        return value

    def _scalar(self, averages: SurfaceAverages) -> np.ndarray:
        return np.asarray(getattr(averages, self.surface_average), dtype=float)

    def outgoing(self) -> OutgoingWavePower:
        """The outgoing-wave power on the fluid/PML interface (built on first use)."""
        from ..post.outgoing import OutgoingWavePower

        if self.coupled is None:
            raise ValueError("coupled=None is not allowed for the outgoing power: in vacuo "
                             "nothing radiates")
        if self._outgoing is None:
            self._outgoing = OutgoingWavePower(self.coupled.acoustic,
                                               names.FLUID_PML_INTERFACE)
        return self._outgoing

    def power(self, x: np.ndarray, omega: float) -> np.ndarray:
        """Radiated power of each drive (:attr:`power_method`), W, ``(k,)``."""
        from ..post.power import wet_surface_power

        full = self.full(_columns(x))
        if self.power_method == "outgoing":
            pressure = self.coupled.split(full)[1]
            return np.asarray(self.outgoing().power(pressure, omega), dtype=float)
        return np.array([wet_surface_power(self.coupled, full[:, j], omega)
                         for j in range(full.shape[1])])

    def reduced(self, basis: np.ndarray) -> tuple[Any, Any]:
        """The reduced acceleration and power of ``basis`` (built once per basis)."""
        from ..post.reduced import (
            ReducedOutgoingPower,
            ReducedSurfaceAcceleration,
            ReducedWetSurfacePower,
        )

        if self._reduced is None or self._reduced[0] is not basis:
            full = self.full(basis)
            u_rows = full if self.coupled is None else self.coupled.split(full)[0]
            radiated: Any = None
            if self.coupled is not None and self.power_method == "outgoing":
                radiated = ReducedOutgoingPower(self.outgoing(), self.coupled.split(full)[1])
            elif self.coupled is not None:
                radiated = ReducedWetSurfacePower(self.coupled, full)
            self._reduced = (basis, ReducedSurfaceAcceleration(self.response, u_rows),
                             radiated)
        return self._reduced[1], self._reduced[2]

    def outputs(self, rows: np.ndarray) -> dict[str, Output]:
        """``accel_vector``, ``accel`` and, with a fluid, ``power``, each reading ``rows``."""
        out = {
            "accel_vector": Output(
                lambda x, w: self.acceleration(x, w).vector,
                lambda v: (lambda y, w: self.reduced_acceleration(v, y, w).vector), rows),
            "accel": Output(
                lambda x, w: self._scalar(self.acceleration(x, w)),
                lambda v: (lambda y, w: self._scalar(self.reduced_acceleration(v, y, w))),
                rows),
        }
        if self.coupled is not None:
            out["power"] = Output(
                self.power, lambda v: (lambda y, w: self.reduced(v)[1](_columns(y), w)), rows)
        return out
