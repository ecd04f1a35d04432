"""Analysis scripts: the paper's validation figures (Fig. 8, 10–13) from a simulation record.

``python -m flexkin.analysis RUN_DIR OUT_DIR`` loads a run written by ``flexkin simulate``,
evaluates the virtual sensor on it and writes the figures as PNG files plus ``analysis.json``.
"""

from flexkin.analysis.figures import (
    plot_rate_acc_errors,
    plot_tcp_error,
    plot_tcp_estimate,
    plot_tcp_trajectory,
    plot_tip_deflection,
    save_figure_atomic,
)

__all__ = [
    "plot_rate_acc_errors",
    "plot_tcp_error",
    "plot_tcp_estimate",
    "plot_tcp_trajectory",
    "plot_tip_deflection",
    "save_figure_atomic",
]
