"""Oriented facet sets that survive pickling.

:class:`skfem.generic_utils.OrientedBoundary` is an ``ndarray`` of facet indices carrying
the side each facet's normal leaves in its attribute ``ori``. NumPy pickles an ``ndarray``
subclass without its attributes, so an unpickled one has no ``ori``, and every facet
basis built from it on a Dask worker fails (``AttributeError: 'OrientedBoundary' object
has no attribute 'ori'``). :class:`OrientedFacets` is the same array with a
``__reduce__`` that keeps ``ori``; the package builds every oriented facet set with it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from skfem.generic_utils import OrientedBoundary

__all__ = ["OrientedFacets", "oriented_facets"]


class OrientedFacets(OrientedBoundary):
    """An :class:`~skfem.generic_utils.OrientedBoundary` that pickles with its ``ori``."""

    def __reduce__(self) -> tuple[Any, ...]:
        return (oriented_facets, (np.asarray(self), np.asarray(self.ori)))


def oriented_facets(facets: ArrayLike, ori: ArrayLike) -> OrientedFacets:
    """Facet indices (as ``int32``) with the side (0 or 1) each normal leaves."""
    return OrientedFacets(np.asarray(facets, dtype=np.int32), ori)
