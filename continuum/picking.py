"""Wave arrival picking and speed measurement, shared by the DEM and the continuum code
(docs/model.md section 5).  One function, one protocol, so that DEM and FE speeds compare.

Protocol: a slab signal is the mean velocity component (vertical for p, horizontal for s) of
the particles or nodes in a horizontal slab, sampled in time.  Its arrival is the first time
|signal| reaches `fraction` of its first peak (linear interpolation between samples); the
speed is the least-squares slope of slab position against arrival time over interior slabs.
The default fraction, 0.5 of the first peak, is the project's protocol for both solvers: a
disordered bonded-disk medium is dispersive and an earlier pick runs ahead of the long-wave
speed (docs/dem.md section 4: picks at 0.2 exceed the affine upper bound; at 0.5 a bonded chain
gives its analytic long-wave speed within 0.6%).
"""
import numpy as np

PICK_FRACTION = 0.5


def first_peak(signal):
    """Index of the first local maximum of |signal| that reaches half its global maximum."""
    a = np.abs(np.asarray(signal, dtype=np.float64))
    top = a.max()
    if not np.isfinite(top) or top <= 0.0:
        return -1
    above = np.nonzero(a >= 0.5 * top)[0][0]
    k = above
    while k + 1 < a.size and a[k + 1] >= a[k]:
        k += 1
    return k


def pick_arrival(t, signal, fraction=PICK_FRACTION):
    """First time |signal| reaches `fraction` of its first peak; NaN if the signal is flat."""
    t = np.asarray(t, dtype=np.float64)
    a = np.abs(np.asarray(signal, dtype=np.float64))
    k = first_peak(a)
    if k < 0:
        return np.nan
    level = fraction * a[k]
    j = np.nonzero(a[: k + 1] >= level)[0][0]
    if j == 0:
        return float(t[0])
    # linear interpolation between samples j-1 (below) and j (at or above)
    w = (level - a[j - 1]) / (a[j] - a[j - 1])
    return float(t[j - 1] + w * (t[j] - t[j - 1]))


def arrival_times(t, signals, fraction=PICK_FRACTION):
    """Arrival time of each column of `signals` (shape (n_t, n_slabs))."""
    signals = np.asarray(signals, dtype=np.float64)
    return np.array([pick_arrival(t, signals[:, s], fraction) for s in range(signals.shape[1])])


def measure_wave_speed(t, signals, positions, fraction=PICK_FRACTION, interior=(0.2, 0.8)):
    """Wave speed from slab signals: least-squares slope of position against arrival time.

    t          (n_t,) sample times
    signals    (n_t, n_slabs) slab-mean velocity component
    positions  (n_slabs,) slab centre positions along the propagation direction
    interior   (lo, hi) fractions of the position range kept (away from source and far boundary)
    Returns dict(speed, intercept, arrivals, positions, used, residual) with residual the rms
    misfit of the fitted line in position units.
    """
    positions = np.asarray(positions, dtype=np.float64)
    arr = arrival_times(t, signals, fraction)
    lo = positions.min() + interior[0] * np.ptp(positions)
    hi = positions.min() + interior[1] * np.ptp(positions)
    used = (positions >= lo) & (positions <= hi) & np.isfinite(arr)
    if used.sum() < 2:
        raise ValueError(f"measure_wave_speed: {int(used.sum())} interior slabs with an arrival; need at least 2")
    A = np.stack([arr[used], np.ones(used.sum())], axis=1)
    (speed, intercept), *_ = np.linalg.lstsq(A, positions[used], rcond=None)
    resid = positions[used] - (speed * arr[used] + intercept)
    return {"speed": float(speed), "intercept": float(intercept), "arrivals": arr, "positions": positions,
            "used": used, "residual": float(np.sqrt(np.mean(resid ** 2)))}
