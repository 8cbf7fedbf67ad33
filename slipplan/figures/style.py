"""The shared look of every slipplan figure: sizes readable at the saved size, legends off the data."""

from __future__ import annotations

import matplotlib.pyplot as plt

WHEEL_COLORS = ("tab:blue", "tab:red")  # wheel 1 (right), wheel 2 (left)
#: The wheels as every figure names them: wheel 1 is the right wheel (docs/model.md, Sect. 4).
WHEEL_NAMES = ("right wheel", "left wheel")
BASELINE_STYLE = dict(linestyle="--", alpha=0.7)  # the 0S run overlaid on a 0S+1S figure
OPTIMUM_STYLE = dict(linestyle=":", linewidth=1.8)  # the optimal plan in the same basis
MIN_FONT = 8  # [pt] the smallest text of a figure at its saved size
RC = {
    "figure.dpi": 110,
    "savefig.dpi": 120,
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "legend.fontsize": MIN_FONT,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.3,
}
#: The four integrals of Table 3 in mathtext (slipplan.simulation.augmented's labels are ASCII).
INTEGRAL_MATH = {
    "energy_int": r"$\frac{1}{2}\int u^T u\,dt$",
    "slip_int": r"$\int \|A\dot{w}\|^2\,dt$",
    "motion_int": r"$\int v^T v\,dt$",
    "smooth_int": r"$\int \dot{v}^T \dot{v}\,dt$",
}
INTEGRAL_UNITS_MATH = {
    "energy_int": r"N$^2$ m$^2$ s",
    "slip_int": r"m$^2$/s",
    "motion_int": r"m$^2$/s",
    "smooth_int": r"m$^2$/s$^3$",
}


#: The parameters in perturbation labels ("k_s 0.9", "eps x10") as mathtext.
PARAMETER_MATH = {"k_s": "$k_s$", "c1": "$c_1$", "eps": r"$\varepsilon$"}


def pretty(name: str) -> str:
    """A perturbation or column label with its parameter as mathtext: 'k_s 0.9' -> '$k_s$ 0.9'."""
    kind, space, rest = name.partition(" ")
    return PARAMETER_MATH.get(kind, kind) + space + rest


def short(value: float) -> str:
    """A cell's number in at most four characters: 12, 1.4, 0.05, 5e-4 (NaN: none)."""
    if not value == value:  # NaN
        return ""
    if abs(value) >= 10:
        return f"{value:.0f}"
    if abs(value) >= 1:
        return f"{value:.1f}"
    if abs(value) >= 0.01:
        return f"{value:.2f}"
    mantissa, _, exponent = f"{value:.0e}".partition("e")
    return f"{mantissa}e{int(exponent)}"


def log_ticks(ax) -> None:
    """Log y ticks without minor labels; an axis spanning less than two decades ticks 1, 2, 5 x 10^k."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    lo, hi = ax.get_ylim()
    if hi / lo < 100:
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def new_figure(n_rows: int, n_cols: int, width: float = 10.0, height: float = 9.0):
    """A fixed grid (a constrained layout doubles the rendering time on this kind of machine)."""
    plt.rcParams.update(RC)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(width, height), squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.96, bottom=0.1, hspace=0.42, wspace=0.25)
    return fig, axes.ravel()


def panel_label(ax, letter: str, title: str) -> None:
    ax.set_title(f"({letter}) {title}", loc="left")


def figure_legend(fig, handles, labels=None, *, top: float = 1.0, ncol: int = 6):
    """One legend for the whole figure, centred above the panels (the panels' top must leave room)."""
    if labels is None:
        labels = [h.get_label() for h in handles]
    return fig.legend(
        handles, labels, loc="upper center", bbox_to_anchor=(0.5, top), ncol=ncol, frameon=False,
        columnspacing=1.4, handlelength=2.4,
    )  # fmt: skip


def legend_above(ax, ncol: int = 3, **kwargs):
    """A panel's own legend above its axes, right-aligned beside its left-aligned title."""
    return ax.legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=ncol, frameon=False, borderaxespad=0.1,
        columnspacing=1.0, handlelength=1.8, **kwargs,
    )  # fmt: skip


def legend_right(ax, **kwargs):
    """A panel's own legend to the right of its axes (the figure's right margin must leave room)."""
    return ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False, **kwargs)


CAPTION_WIDTH = 150  # characters per caption line at 8 pt on a 10 in figure


def caption(fig, text: str) -> None:
    """A caption under the panels (inside the figure, so no tight-bbox redraw is needed).

    Mathtext in ``text`` must hold no spaces: the caption is wrapped at spaces, and each line's
    ``$`` must pair up.
    """
    import textwrap

    width = round(CAPTION_WIDTH * fig.get_figwidth() / 10.0)
    fig.text(0.5, 0.006, "\n".join(textwrap.wrap(text, width)), ha="center", va="bottom", fontsize=MIN_FONT)


def save(fig, stem) -> list[str]:
    """Write ``stem``.png and ``stem``.pdf; return their paths."""
    paths = [f"{stem}.png", f"{stem}.pdf"]
    for path in paths:
        fig.savefig(path)
    plt.close(fig)
    return paths
