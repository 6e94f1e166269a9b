"""The paper's figures from a simulation's results: VoI over time, delay box plot, encounters.

matplotlib is imported here only (Agg backend), so nothing else pays for it. Every figure is
written atomically (rendered to memory, then `atomic.write_bytes`).
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uavmon.atomic import write_bytes


def write_plots(results: Sequence[Mapping[str, Any]], delays: Mapping[str, np.ndarray], out_dir: Path,
                subtitle: str) -> list[Path]:
    """Write voi_over_time.png, delay_boxplot.png and encounters.png into `out_dir`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for name, draw in (("voi_over_time.png", _voi_over_time), ("delay_boxplot.png", _delay_boxplot),
                       ("encounters.png", _encounters)):
        fig, ax = plt.subplots(figsize=(7.0, 4.5), dpi=120)
        try:
            draw(ax, results, delays)
            ax.set_title(f"{ax.get_title()}\n{subtitle}", fontsize=10)
            fig.tight_layout()
            buf = io.BytesIO()
            fig.savefig(buf, format="png")
        finally:
            plt.close(fig)
        path = out_dir / name
        write_bytes(path, buf.getvalue())
        written.append(path)
    return written


def _voi_over_time(ax: Any, results: Sequence[Mapping[str, Any]], delays: Mapping[str, np.ndarray]) -> None:
    for r in results:
        mean = np.asarray(r["voi_curve"])
        std = np.asarray(r.get("voi_curve_std", np.zeros_like(mean)))
        hours = np.arange(1, len(mean) + 1)
        (line,) = ax.plot(hours, mean, label=f"{r['planner']} (n = {r['runs']})")
        ax.fill_between(hours, mean - std, mean + std, color=line.get_color(), alpha=0.15, linewidth=0)
    ax.set_xlabel("simulation time (hours)")
    ax.set_ylabel("cumulative VoI collected")
    ax.set_title("VoI over time (mean ± std over runs)")
    ax.legend()
    ax.grid(alpha=0.3)


def _delay_boxplot(ax: Any, results: Sequence[Mapping[str, Any]], delays: Mapping[str, np.ndarray]) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    names = [r["planner"] for r in results]
    data = [delays.get(n, np.zeros(0)) for n in names]
    ax.boxplot([d if len(d) else [np.nan] for d in data], showfliers=False,
               medianprops={"color": "tab:orange"})
    means = [float(np.mean(d)) if len(d) else np.nan for d in data]
    ax.plot(range(1, len(names) + 1), means, "D", color="tab:blue")
    ax.legend(handles=[Line2D([], [], color="tab:orange", label="median"),
                       Line2D([], [], color="tab:blue", marker="D", linestyle="", label="mean"),
                       Patch(facecolor="none", edgecolor="black", label="q1–q3")])
    ax.set_xticks(range(1, len(names) + 1), names)
    ax.set_xlabel("planner")
    ax.set_ylabel("message delay (minutes)")
    ax.set_title("Message delay of collected events (all runs; whiskers 1.5 IQR)")
    ax.grid(axis="y", alpha=0.3)


def _encounters(ax: Any, results: Sequence[Mapping[str, Any]], delays: Mapping[str, np.ndarray]) -> None:
    names = [r["planner"] for r in results]
    mean = [r["encounters"]["mean"] for r in results]
    std = [r["encounters"]["std"] for r in results]
    ax.bar(names, mean, yerr=std, capsize=6, color="tab:green", alpha=0.8, label="mean ± std over runs")
    ax.set_xlabel("planner")
    ax.set_ylabel("animals encountered (Σ over rounds)")
    ax.set_title("Animals within the observation radius")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
