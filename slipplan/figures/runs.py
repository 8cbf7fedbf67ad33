"""Which stored runs each paper figure shows (plain data: importing it loads no pandas or matplotlib)."""

#: figure -> (the experiment it shows, the experiment overlaid for comparison or None)
FIGURE_RUNS = {
    "fig3": ("fig3", None),
    "fig4": ("fig4", None),
    "fig5": ("fig5", None),
    "fig6": ("fig6", None),
    "fig7": ("table3_1a_energy", "table3_1a"),
    "fig8": ("table3_1b_energy", "table3_1b"),
    "fig9": ("table3_2a_slip", "table3_2a"),
    "fig10": ("table3_2b_slip", "table3_2b"),
}
