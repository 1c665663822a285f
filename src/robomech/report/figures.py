"""Report-level figures (the per-study figures are made by the studies themselves)."""

from __future__ import annotations

from pathlib import Path

_COLORS = {"reproduced": "#2e8b57", "differs": "#e0a030", "not-reproducible": "#c0392b", "not-implemented": "#b0b0b0"}


def claims_overview(records, out_stem: Path) -> list[Path]:
    """Stacked bars: claims of each study by status."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from robomech.core.results import save_figure
    from robomech.studies import STATUSES

    names = [r.study.name for r in records]
    counts = np.array([[sum(1 for _, res in r.claims if res.status == s) for s in STATUSES] for r in records])
    fig, ax = plt.subplots(figsize=(9, 0.8 + 0.45 * max(len(names), 1)))
    left = np.zeros(len(names))
    for j, s in enumerate(STATUSES):
        ax.barh(names, counts[:, j], left=left, color=_COLORS[s], label=s)
        left += counts[:, j]
    ax.invert_yaxis()
    ax.set_xlabel("number of thesis claims")
    ax.set_title("Thesis claims by status")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return save_figure(fig, out_stem)
