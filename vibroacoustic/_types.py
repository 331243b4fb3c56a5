"""Type aliases shared by the package's signatures (for annotations: import them under
``if TYPE_CHECKING:``)."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import scipy.sparse as sp

__all__ = ["MatrixLike"]

#: A matrix argument: any SciPy sparse matrix or array, or a dense NumPy array (the
#: functions taking one convert it, e.g. to CSR or CSC, and check its shape).
MatrixLike: TypeAlias = "sp.spmatrix | sp.sparray | np.ndarray"
