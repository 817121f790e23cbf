"""The figures' shared style: matplotlib on its Agg backend (no display needed), the font
size and resolution, and how a figure is finished and written."""
from __future__ import annotations

from pathlib import Path

try:
    import matplotlib
except ImportError as e:  # an optional extra: say which
    raise ImportError(f"llftc-plot (llftc_bench.plot) needs matplotlib ({e}); install it with "
                      "pip install 'llftc_bench[plot]'") from e

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the backend

FONT_SIZE = 10
DPI = 150


def save(fig, ax, path: Path | str) -> None:
    """A figure's grid and outside legend, then write it as a PNG and close it."""
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_SIZE - 1)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


__all__ = ["DPI", "FONT_SIZE", "plt", "save"]
