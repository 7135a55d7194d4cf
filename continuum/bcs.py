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
    """g(t) = value for all t >= 0.

    value: the amplitude (m/s for a velocity condition; a dimensionless factor that multiplies
    the traction vector or the pressure of a traction/pressure condition).
    Returns the table (t_k, g_k) = ([0], [value])."""
    return np.array([0.0]), np.array([float(value)])


def ramp(value, t_rise):
    """g rises linearly from 0 at t = 0 to `value` at t = t_rise (s), then stays at `value`.

    Raises TimeFunctionError unless t_rise > 0.  Returns ([0, t_rise], [0, value])."""
    if not t_rise > 0:
        raise TimeFunctionError(f"ramp: t_rise must be > 0, got {t_rise!r}")
    return np.array([0.0, t_rise]), np.array([0.0, float(value)])


def pulse(value, duration, rise=0.0):
    """A trapezoid: g rises from 0 to `value` over `rise` (s), holds, and falls back to 0 over
    the last `rise` before t = `duration` (s); 0 afterwards.  rise = 0 gives a rectangular
    pulse (value from t = 0, a jump to 0 at t = duration), the paper's wave source.

    Raises TimeFunctionError unless duration > 0 and 0 <= rise <= duration / 2."""
    if not duration > 0:
        raise TimeFunctionError(f"pulse: duration must be > 0, got {duration!r}")
    if not 0 <= rise <= 0.5 * duration:
        raise TimeFunctionError(f"pulse: rise must be in [0, duration/2], got {rise!r}")
    v = float(value)
    if rise == 0:
        return np.array([0.0, duration, duration]), np.array([v, v, 0.0])
    return np.array([0.0, rise, duration - rise, duration]), np.array([0.0, v, v, 0.0])


def table(t, value):
    """A user table: g(t) is linear between the points (t_k, value_k), value_0 before t_0 and
    the last value after the last time; a repeated time is a jump (the later value applies
    from that time on).

    t (s) and value: 1D sequences of equal, non-zero length, t non-decreasing; otherwise
    TimeFunctionError.  Returns the two float64 arrays."""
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
    """Value of a table (t_k, g_k) at time t (s), by the rule the compiled loop uses
    (kernels.table_value): g_0 up to t_0, linear interpolation between points, a jump at a
    repeated time, the last value after the end."""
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
