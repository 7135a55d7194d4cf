"""The paper's Figures 3-8 regenerated as PNG (matplotlib, headless)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from .sample import bond_geometry, orientation_histogram  # noqa: E402


def _save(fig, path):
    """Write the PNG and release the figure; returned, its axes stay readable."""
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return fig


def _bond_segments(smp):
    i, j = smp.bonds
    dx = smp.pos[0, j] - smp.pos[0, i]
    dx -= smp.width * np.floor(dx / smp.width + 0.5)
    a = np.stack([np.mod(smp.pos[0, i], smp.width), smp.pos[1, i]], axis=1)
    b = a + np.stack([dx, smp.pos[1, j] - smp.pos[1, i]], axis=1)
    return np.stack([a, b], axis=1) * 1e3


def _disks(ax, smp, face="0.9"):
    x = np.mod(smp.pos[0], smp.width) * 1e3
    pc = PatchCollection([Circle((x[k], smp.pos[1, k] * 1e3), smp.rad[k] * 1e3) for k in range(smp.n)],
                         facecolor=face, edgecolor="0.5", linewidth=0.3)
    ax.add_collection(pc)
    ax.set_xlim(-1, smp.width * 1e3 + 1)
    ax.set_ylim(-1, (smp.pos[1] + smp.rad).max() * 1e3 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def fig3_sample(smp, path):
    """Fig. 3: the assembly and its bonds."""
    fig, ax = plt.subplots(figsize=(7, 7.5))
    _disks(ax, smp)
    ax.add_collection(LineCollection(_bond_segments(smp), colors="k", linewidths=0.6))
    ax.set_title(f"DEM assembly: {smp.n} particles, {smp.n_bonds} bonds (periodic in x)")
    return _save(fig, path)


def fig4_orientation(smp, path):
    """Fig. 4: bond orientations in 18 bins of 10 degrees, with the mean and one std."""
    theta, _, _ = bond_geometry(smp)
    counts, edges = orientation_histogram(theta)
    m, s = counts.mean(), counts.std()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar(0.5 * (edges[1:] + edges[:-1]), counts, width=9.0, color="0.6", edgecolor="k")
    ax.axhline(m, color="k", ls="--", label=f"mean {m:.1f} bonds/bin")
    ax.axhspan(m - s, m + s, color="C0", alpha=0.2, label=f"one std {s:.1f} ({100 * s / m:.1f} %)")
    ax.set_xlabel("bond orientation from horizontal (deg)")
    ax.set_ylabel("bonds per 10-degree bin (count)")
    ax.set_xticks(np.arange(0, 181, 30))
    ax.legend(loc="lower right")
    ax.set_title(f"Orientation of the {smp.n_bonds} bonds (paper: 161.4 per bin, ~10 %)")
    return _save(fig, path)


def fig_damage(smp, pattern, alpha, path, title):
    """Figs. 5-6: bonds drawn with width and colour by their intact fraction (alpha - beta)/alpha."""
    theta, _, _ = bond_geometry(smp)
    intact = np.clip((alpha - pattern(theta)) / alpha, 0, 1)
    fig, ax = plt.subplots(figsize=(7, 7.5))
    _disks(ax, smp, face="0.97")
    lc = LineCollection(_bond_segments(smp), array=intact, cmap="viridis", linewidths=0.3 + 2.5 * intact)
    lc.set_clim(0, 1)
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, shrink=0.6, label="intact fraction (alpha - beta) / alpha (dimensionless)")
    ax.set_title(title)
    return _save(fig, path)


def _form_factor_axes(results, title):
    """The DEM's form factor per row, its mean (dashed) and one-sigma band; returns (fig, ax)."""
    k = np.arange(1, len(results) + 1)
    K = np.array([r["form_factor"] for r in results])
    isp = np.array([r["wave"] == "p" for r in results])
    m, s = K.mean(), K.std()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.axhspan(m - s, m + s, color="C0", alpha=0.15, label=f"one sigma ({100 * s / m:.2f} %)")
    ax.axhline(m, color="k", ls="--", lw=2, label=f"mean {m:.1f} m/s")
    ax.plot(k[isp], K[isp], "o", color="C0", label="DEM, p")
    ax.plot(k[~isp], K[~isp], "s", color="C3", label="DEM, s")
    ax.axvline(18.5, color="0.7", lw=0.8)
    ax.set_xlabel("row of Tables 1-2 (1-18: Table 1, 19-42: Table 2)")
    ax.set_ylabel("form factor K = c / sqrt(angular integral) (m/s)")
    ax.set_title(title)
    return fig, ax


def _legend_and_save(fig, ax, path):
    """Legend below the axes (it hides no row), then save."""
    ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    return _save(fig, path)


def fig7_form_factors(results, path, title):
    """Fig. 7: the form factor of every row with the paper's values for the same rows (its
    1042-disk sample) as crosses and the paper's mean dotted."""
    fig, ax = _form_factor_axes(results, title)
    Kp = np.array([r["paper_form_factor"] for r in results])
    ax.plot(np.arange(1, Kp.size + 1), Kp, "x", color="0.4",
            label=f"paper, 1042 disks (mean {Kp.mean():.1f} m/s, {100 * Kp.std() / Kp.mean():.2f} %)")
    ax.axhline(Kp.mean(), color="0.4", ls=":", lw=1.5)
    return _legend_and_save(fig, ax, path)


def fig8_form_factors(results, path, title, paper):
    """Fig. 8: the form factors of the 270-disk sample beside the paper's 270-disk result,
    which the paper gives only as a mean and a spread (`paper` = {"mean", "percent"}): its
    mean dotted and its one-sigma band hatched."""
    fig, ax = _form_factor_axes(results, title)
    m, pct = paper["mean"], paper["percent"]
    ax.axhspan(m * (1 - pct / 100), m * (1 + pct / 100), facecolor="none", edgecolor="0.5", hatch="//",
               lw=0.0, label=f"paper, 270 disks: one sigma ({pct:.1f} %)")
    ax.axhline(m, color="0.4", ls=":", lw=2, label=f"paper, 270 disks: mean {m:.1f} m/s")
    return _legend_and_save(fig, ax, path)
