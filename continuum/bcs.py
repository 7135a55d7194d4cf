"""Time functions of the boundary conditions, all as piecewise-linear tables (t_k, g_k), so the
compiled loop evaluates one kind of function: constant beyond the ends, a repeated time is a
jump.

    constant(value)                          g = value
    ramp(value, t_rise)                      0 -> value over t_rise, then value
    pulse(value, duration, rise=0)           trapezoid: rise, hold, fall to 0 at `duration`
                                             (rise = 0: a rectangular pulse, the paper's wave source)
    table(t, value)                          user table
"""
import numpy as np


class TimeFunctionError(ValueError):
    pass


def constant(value):
    return np.array([0.0]), np.array([float(value)])


def ramp(value, t_rise):
    if not t_rise > 0:
        raise TimeFunctionError(f"ramp: t_rise must be > 0, got {t_rise!r}")
    return np.array([0.0, t_rise]), np.array([0.0, float(value)])


def pulse(value, duration, rise=0.0):
    if not duration > 0:
        raise TimeFunctionError(f"pulse: duration must be > 0, got {duration!r}")
    if not 0 <= rise <= 0.5 * duration:
        raise TimeFunctionError(f"pulse: rise must be in [0, duration/2], got {rise!r}")
    v = float(value)
    if rise == 0:
        return np.array([0.0, duration, duration]), np.array([v, v, 0.0])
    return np.array([0.0, rise, duration - rise, duration]), np.array([0.0, v, v, 0.0])


def table(t, value):
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(value, dtype=np.float64)
    if t.ndim != 1 or t.shape != v.shape or t.size < 1:
        raise TimeFunctionError(f"table: t and value must be 1D lists of equal length, got {t.shape} and {v.shape}")
    if np.any(np.diff(t) < 0):
        raise TimeFunctionError("table: times must be non-decreasing")
    return t, v


FUNCTIONS = {"constant": constant, "ramp": ramp, "pulse": pulse, "table": table}


def from_spec(spec, where="function"):
    """A time function from a case-file table, e.g. {kind = "pulse", value = 1.0, duration = 1e-5}."""
    spec = dict(spec)
    kind = spec.pop("kind", "constant")
    if kind not in FUNCTIONS:
        raise TimeFunctionError(f"{where}: unknown function kind {kind!r}; expected one of {sorted(FUNCTIONS)}")
    try:
        return FUNCTIONS[kind](**spec)
    except TypeError as exc:
        raise TimeFunctionError(f"{where}: {kind}: {exc}") from None


def evaluate(tab, t):
    """Value of a table at time t, same rule as the kernel (kernels.table_value)."""
    tt, vv = tab
    if t <= tt[0]:
        return float(vv[0])
    for k in range(1, len(tt)):
        if t < tt[k]:
            if tt[k] <= tt[k - 1]:
                return float(vv[k])
            return float(vv[k - 1] + (vv[k] - vv[k - 1]) * (t - tt[k - 1]) / (tt[k] - tt[k - 1]))
    return float(vv[-1])


class TableSet:
    """The stacked tables of one run (CSR layout for the kernel)."""

    def __init__(self):
        self._tabs = []

    def add(self, tab):
        t, v = table(*tab)
        self._tabs.append((t, v))
        return len(self._tabs) - 1

    def arrays(self):
        if not self._tabs:
            return np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(1)
        ptr = np.cumsum([0] + [len(t) for t, _ in self._tabs]).astype(np.int64)
        return ptr, np.concatenate([t for t, _ in self._tabs]), np.concatenate([v for _, v in self._tabs])

    def values(self, t):
        return np.array([evaluate(tab, t) for tab in self._tabs]) if self._tabs else np.zeros(1)
