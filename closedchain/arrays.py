"""Array helpers: read-only arrays for frozen results (a result's arrays cannot be edited
behind it), and the bound on pairwise temporaries."""

from __future__ import annotations

import numpy as np

#: Elements of one block of pairwise joint differences (rows × rows × joints): all pairs of
#: a few thousand samples at once would take gigabytes, a block a few tens of MB.
PAIR_BLOCK = 2_000_000


def readonly(a: np.ndarray) -> np.ndarray:
    """``a`` as a float or int array that refuses writes (a view; no copy if possible)."""
    out = np.asarray(a)
    if out.flags.writeable:
        out = out.view()
        out.flags.writeable = False
    return out
