"""Success rate versus each perturbation axis with its 95 % interval band, as PNG files.

matplotlib is optional (it is not a dependency of the lab): without it the plots are skipped
and the summary says so. The Agg backend is forced so that no display is needed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def write_plots(summary: dict[str, Any], out: Path) -> list[Path] | str:
    """One PNG per axis under ``out`` (a line per scenario); a reason string when skipped."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return "matplotlib is not installed (pip install matplotlib for the plots)"
    axes = sorted({a for b in summary["scenarios"].values() for a in b["axes"]})
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for axis in axes:
        fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
        for name, block in summary["scenarios"].items():
            bins = block["axes"].get(axis)
            if not bins:
                continue
            x = [(b["low"] + b["high"]) / 2 for b in bins]
            y = [100 * b["rate"] for b in bins]
            lo = [100 * b["ci95"][0] for b in bins]
            hi = [100 * b["ci95"][1] for b in bins]
            style = {"color": "black", "lw": 2.2} if name == "all" else {"lw": 1.3}
            (line,) = ax.plot(x, y, marker="o", label=name, **style)
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.12)
        ax.set_xlabel(axis)
        ax.set_ylabel("success rate [%] (band: 95 % Wilson)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title(f"campaign {summary['campaign']}: success vs {axis}")
        fig.tight_layout()
        p = out / f"success_vs_{axis}.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    return paths
