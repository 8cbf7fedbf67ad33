"""The shared look of every slipplan figure."""

from __future__ import annotations

import matplotlib.pyplot as plt

WHEEL_COLORS = ("tab:blue", "tab:red")  # wheel 1 (right), wheel 2 (left)
BASELINE_STYLE = dict(linestyle="--", alpha=0.7)  # the 0S run overlaid on a 0S+1S figure
OPTIMUM_STYLE = dict(linestyle=":", linewidth=1.8)  # the optimal plan in the same basis
RC = {
    "figure.dpi": 110,
    "savefig.dpi": 120,
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.3,
}


def new_figure(n_rows: int, n_cols: int, width: float = 10.0, height: float = 9.0):
    """A fixed grid (a constrained layout doubles the rendering time on this kind of machine)."""
    plt.rcParams.update(RC)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(width, height))
    fig.subplots_adjust(left=0.08, right=0.98, top=0.96, bottom=0.1, hspace=0.42, wspace=0.25)
    return fig, axes.ravel()


def panel_label(ax, letter: str, title: str) -> None:
    ax.set_title(f"({letter}) {title}", loc="left")


CAPTION_SPACE = 0.045  # fraction of the figure height kept free for the caption line


def caption(fig, text: str) -> None:
    """A caption under the panels (inside the figure, so no tight-bbox redraw is needed)."""
    import textwrap

    fig.text(
        0.5, CAPTION_SPACE / 2, "\n".join(textwrap.wrap(text, 170)), ha="center", va="center", fontsize=7
    )


def save(fig, stem) -> list[str]:
    """Write ``stem``.png and ``stem``.pdf; return their paths."""
    paths = [f"{stem}.png", f"{stem}.pdf"]
    for path in paths:
        fig.savefig(path)
    plt.close(fig)
    return paths
