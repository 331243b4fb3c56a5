r"""One projection per right-hand side, seen as one basis: a reduced model per drive.

With ``k`` right-hand sides (the glider's drive directions) one shared basis holds the
moments of all of them, ``m = k m_1`` vectors, and every reduced solve costs ``m^3``. The
responses to different drives need different vectors (an axial force excites other modes
than a vertical one), so a basis per right-hand side, ``m_1`` vectors each, solves the same
systems for ``k m_1^3``: ``k^2`` times less if the drives need disjoint vectors. The
expansion samples (the factorisations) stay shared; each right-hand side's moments go to
its own :class:`Projection`. Whether it pays depends on how far the drives' bases overlap:
on the coarse glider, drives x and z need 590 and 599 vectors each where one basis for
both needs 930, and the split is dearer (``benchmarks/README.md``).

:class:`SplitProjection` keeps the parts and gives their union the interface of one
projection: the basis is ``[V_1, ..., V_k]`` and the coordinates of right-hand side ``j``
are zero outside the block of ``V_j``, so ``x_j = [V_1 ... V_k] y_j`` as with one basis.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ...system.affine import AffineOperator
from .projection import Projection
from .sweep import _output_weighted

__all__ = ["SplitProjection"]


class SplitProjection:
    """The projections of one operator onto one basis per right-hand side (or one for all).

    Parameters
    ----------
    operator : AffineOperator
    rhs : ndarray, shape (n,) or (n, k)
    row_scale : ndarray, shape (n,)
    sketch : sparse matrix, shape (s, n)
        As for :class:`~vibroacoustic.solve.reduced.projection.Projection`.
    separate : bool
        One basis per column of ``rhs`` (``k`` parts); otherwise one basis for all (one
        part: exactly a :class:`Projection`).
    """

    def __init__(self, operator: AffineOperator, rhs: np.ndarray, row_scale: np.ndarray,
                 sketch: sp.csr_matrix, separate: bool) -> None:
        self.rhs = rhs
        self.separate = bool(separate and rhs.ndim == 2 and rhs.shape[1] > 1)
        right = [rhs[:, j] for j in range(rhs.shape[1])] if self.separate else [rhs]
        self.parts = [Projection(operator, b, row_scale, sketch) for b in right]

    @property
    def size(self) -> int:
        """Columns of the union of the bases."""
        return sum(p.size for p in self.parts)

    @property
    def sizes(self) -> list[int]:
        return [p.size for p in self.parts]

    @property
    def basis(self) -> np.ndarray:
        """``[V_1, ..., V_k]`` (one part: its basis)."""
        if len(self.parts) == 1:
            return self.parts[0].basis
        return np.column_stack([p.basis for p in self.parts])

    @property
    def nbytes(self) -> int:
        """Bytes of the bases."""
        return sum(int(p.basis.nbytes) for p in self.parts)

    def state(self) -> dict[str, np.ndarray]:
        """The arrays of every part (a single part's under its own names)."""
        if len(self.parts) == 1:
            return self.parts[0].state()
        return {f"part{i}_{key}": value for i, p in enumerate(self.parts)
                for key, value in p.state().items()}

    def restore(self, state: dict[str, Any]) -> None:
        """Put back a :meth:`state` of the same system and split."""
        if len(self.parts) == 1:
            self.parts[0].restore(state)
            return
        for i, p in enumerate(self.parts):
            prefix = f"part{i}_"
            mine = {key[len(prefix):]: value for key, value in state.items()
                    if key.startswith(prefix)}
            if not mine:
                raise ValueError(f"the checkpoint has no basis for right-hand side {i}: it "
                                 "is not of this system and split")
            p.restore(mine)

    def combine(self, parts: list[np.ndarray]) -> np.ndarray:
        """The parts' coordinates, ``(m_j, n_f)`` each (one part: as it returns them), in
        the union's basis: ``(m, k, n_f)``."""
        if not self.separate:
            return parts[0]
        n_f = parts[0].shape[-1]
        out = np.zeros((self.size, len(self.parts), n_f), dtype=complex)
        start = 0
        for j, (p, y) in enumerate(zip(self.parts, parts)):
            out[start:start + p.size, j] = y
            start += p.size
        return out

    def split(self, coords: np.ndarray) -> list[np.ndarray]:
        """The inverse of :meth:`combine`."""
        if not self.separate:
            return [coords]
        out, start = [], 0
        for j, p in enumerate(self.parts):
            out.append(coords[start:start + p.size, j])
            start += p.size
        return out

    def solve(self, theta: np.ndarray, rows: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates in the union's basis and the indicator, the worst over the
        right-hand sides, at the rows of ``theta`` (output-weighted to the basis rows
        ``rows`` if given): ``(m, n_f)`` or ``(m, k, n_f)``, and ``(n_f,)``."""
        solved = [p.solve(theta) for p in self.parts]
        coords = self.combine([c for c, _ in solved])
        return coords, self._worst([i for _, i in solved], [c for c, _ in solved], rows)

    def indicator(self, theta: np.ndarray, coords: np.ndarray,
                  rows: np.ndarray | None = None) -> np.ndarray:
        """The indicator of given coordinates (in the union's basis), as :meth:`solve`."""
        parts = self.split(coords)
        values = [p.indicator(theta, y) for p, y in zip(self.parts, parts)]
        return self._worst(values, parts, rows)

    def _worst(self, values: list[np.ndarray], coords: list[np.ndarray],
               rows: np.ndarray | None) -> np.ndarray:
        out = []
        for p, value, y in zip(self.parts, values, coords):
            if rows is not None:
                value = _output_weighted(value, y, p.basis[rows])
            out.append(value.max(axis=0) if value.ndim == 2 else value)
        return np.max(out, axis=0)
