"""Figures of the balancing cases (matplotlib, Agg, imported lazily)."""

from __future__ import annotations

from pathlib import Path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_series(res, out: Path) -> list[Path]:
    """Shaking force, shaking moment and CoM path of every method; returns the PNG paths."""
    import numpy as np

    from robomech.core.results import save_figure

    plt = _plt()
    files = []
    t, F = res.series["shaking_force"]
    _, Mz = res.series["shaking_moment"]
    step = max(1, t.size // 600)          # plotting every sample only slows the vector output down
    t = t[::step]
    F = {k: v[::step] for k, v in F.items()}
    Mz = {k: v[::step] for k, v in Mz.items()}
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    for k in F:
        ax[0].plot(t, F[k], label=k, lw=1.2)
        ax[1].plot(t, Mz[k], label=k, lw=1.2)
    ax[0].set(xlabel="t (s)", ylabel="|shaking force| (N)", title=res.data["case"])
    ax[1].set(xlabel="t (s)", ylabel="shaking moment about base joint (N m)")
    ax[0].legend(fontsize=7)
    stem = out / f"{res.name}_shaking"
    save_figure(fig, stem)
    files.append(stem.with_suffix(".png"))
    _, com = res.series["com"]
    fig, ax = plt.subplots(figsize=(4.5, 4))
    for k, c in com.items():
        c = c[::step]
        ax.plot(c[:, 0], c[:, 1], label=k, marker="." if float(np.ptp(c[:, 0]) + np.ptp(c[:, 1])) < 1e-9 else None)
    ax.set(xlabel="x (m)", ylabel="y (m)", title="total centre of mass", aspect="equal")
    ax.legend(fontsize=7)
    stem = out / f"{res.name}_com"
    save_figure(fig, stem)
    files.append(stem.with_suffix(".png"))
    return files


def plot_comparison(rows, stem: Path, title: str) -> Path:
    """Bar chart: total mass, reduced inertia, peak torque (relative to unbalanced)."""
    import numpy as np

    from robomech.core.results import save_figure

    plt = _plt()
    base = rows[0]
    keys = [("total_mass", "total mass"), ("reduced_inertia", "reduced inertia"), ("torque_peak", "peak torque"),
            ("kinetic_energy_peak", "peak kinetic energy")]
    fig, ax = plt.subplots(figsize=(8, 3.4))
    w = 0.8 / len(rows)
    x = np.arange(len(keys))
    for i, r in enumerate(rows):
        vals = [getattr(r, k) / max(getattr(base, k), 1e-300) for k, _ in keys]
        ax.bar(x + i * w, vals, w, label=r.method)
    ax.set_xticks(x + 0.4 - w / 2, [lbl for _, lbl in keys])
    ax.set(ylabel="relative to unbalanced", title=title)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.legend(fontsize=7)
    save_figure(fig, stem)
    return stem.with_suffix(".png")
