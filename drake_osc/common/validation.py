"""Checks of user input, in one place: each names the field, the value and what
is allowed, and raises ValueError.

    finite_real("controller.k", value, above=0.0, units="1/s")
        -> float, or ValueError "controller.k = -1.0: allowed one finite
           number > 0 [1/s]"
    real_vector("controller.k_s", value, 6, at_least=0.0, units="1/s")
        -> read-only numpy array of 6 finite values >= 0
    choice("controller.integrator", value, ("rk4", "euler"))
    boolean("controller.damping_enabled", value)
    integer("station.encoders.seed", value, at_least=0)

A bool is never a number here (YAML's `true` is not 1), and NaN and infinity
are never finite: `x < 0` style checks let both through. Config dataclasses
call these in `validate()`; systems call them in their constructors with the
system's name as the field prefix (e.g. "VelocityObserver.k").
"""

import math
import numbers

import numpy as np


def _is_real(value):
    return (isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
            and math.isfinite(value))


def _bounds_text(at_least, above, at_most, below):
    parts = []
    if at_least is not None:
        parts.append(f">= {at_least:g}")
    if above is not None:
        parts.append(f"> {above:g}")
    if at_most is not None:
        parts.append(f"<= {at_most:g}")
    if below is not None:
        parts.append(f"< {below:g}")
    return " and ".join(parts)


def _within(x, at_least, above, at_most, below):
    return ((at_least is None or x >= at_least) and (above is None or x > above)
            and (at_most is None or x <= at_most) and (below is None or x < below))


def _allowed(what, at_least, above, at_most, below, units):
    bounds = _bounds_text(at_least, above, at_most, below)
    return (what + (f" {bounds}" if bounds else "")
            + (f" [{units}]" if units else ""))


def _shown(value):
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    return repr(value)


def finite_real(field, value, *, at_least=None, above=None, at_most=None,
                below=None, units=None):
    """`value` as a float if it is one finite real number within the bounds."""
    if not (_is_real(value) and _within(float(value), at_least, above, at_most,
                                        below)):
        raise ValueError(f"{field} = {_shown(value)}: allowed "
                         + _allowed("one finite number", at_least, above,
                                    at_most, below, units))
    return float(value)


def real_vector(field, value, size, *, at_least=None, above=None, at_most=None,
                below=None, units=None, writeable=False):
    """`value` as a numpy array of `size` finite reals within the bounds.

    size: an int, or a tuple of the allowed sizes. The array is a copy,
    read-only unless `writeable`."""
    sizes = (size,) if isinstance(size, int) else tuple(size)
    sizes_text = " or ".join(str(s) for s in sizes)
    allowed = _allowed(f"{sizes_text} finite values, each", at_least, above,
                       at_most, below, units)
    if isinstance(value, (str, bytes, dict)) or np.ndim(value) != 1:
        raise ValueError(f"{field} = {_shown(value)}: allowed {allowed}")
    items = list(value)
    if len(items) not in sizes:
        raise ValueError(f"{field} = {_shown(value)} has {len(items)} values: "
                         f"allowed {allowed}")
    for i, x in enumerate(items):
        if not (_is_real(x) and _within(float(x), at_least, above, at_most,
                                        below)):
            raise ValueError(f"{field}[{i}] = {_shown(x)} (in {_shown(value)}): "
                             f"allowed {allowed}")
    vector = np.array(items, dtype=float)
    vector.setflags(write=writeable)
    return vector


def choice(field, value, allowed):
    """`value` if it is one of `allowed` (compared with ==, types too)."""
    if not any(type(value) is type(a) and value == a for a in allowed):
        raise ValueError(f"{field} = {_shown(value)}: allowed "
                         + ", ".join(repr(a) for a in allowed))
    return value


def boolean(field, value):
    """`value` if it is a bool."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{field} = {_shown(value)}: allowed true or false")
    return bool(value)


def integer(field, value, *, at_least=None, at_most=None):
    """`value` as an int if it is an integer (not a bool) within the bounds."""
    if not (isinstance(value, numbers.Integral)
            and not isinstance(value, (bool, np.bool_))
            and _within(int(value), at_least, None, at_most, None)):
        raise ValueError(f"{field} = {_shown(value)}: allowed "
                         + _allowed("one integer", at_least, None, at_most,
                                    None, None))
    return int(value)


def time_step(field, value):
    """A control period or plant step: one finite number > 0 [s]."""
    return finite_real(field, value, above=0.0, units="s")


def task_gains(field, value, *, positive=False):
    """6 diagonal task-space gains [x y z φx φy φz], each finite and >= 0
    (> 0 with `positive`) [1/s]; a missing (None) value is an error that
    says so (a library class takes its gains explicitly)."""
    if value is None:
        raise ValueError(f"{field} is missing: 6 gains [1/s], [x y z φx φy "
                         "φz] (the thesis' are presets in "
                         "drake_osc.thesis.presets)")
    return real_vector(field, value, 6, at_least=None if positive else 0.0,
                       above=0.0 if positive else None, units="1/s")
