"""Small 3-vector products of the 1 ms loop, written out.

np.cross dispatches through some twenty Python calls (about 20 µs on a 3-vector
here); the controllers, the task frame and the tool-weight compensation call a
cross product every tick, so they share this one.
"""

import numpy as np


def cross3(a, b):
    """a × b of two 3-vectors (the same products, in the same order, as the
    textbook formula)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])
