"""Figure creation and saving without pyplot: no global figure registry, no backend switch;
figures are drawn by Agg (PNG) and the PDF backend."""

from __future__ import annotations

from contextlib import contextmanager
from functools import wraps
from pathlib import Path

from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
}

STATE_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


@contextmanager
def style():
    """Apply the project's figure style for the duration of a block."""
    with rc_context(STYLE):
        yield


def styled(func):
    """Decorator: build the whole figure under the project style."""

    @wraps(func)
    def wrapper(*args, **kwargs):
        with style():
            return func(*args, **kwargs)

    return wrapper


def new_figure(width_in: float = 6.0, height_in: float = 4.0, layout: str | None = "constrained") -> Figure:
    """A figure outside pyplot; ``layout=None`` for grids of polar / 3D axes (faster to save)."""
    with style():
        fig = Figure(figsize=(width_in, height_in), layout=layout)
    FigureCanvasAgg(fig)  # Agg rendering, no pyplot and no global backend switch
    return fig


def save_figure(fig: Figure, out_dir: Path, name: str, formats=("png", "pdf"), dpi: int = 150) -> dict[str, Path]:
    """Write ``name.<fmt>`` for every format; returns format → path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    with style():
        for fmt in formats:
            p = out_dir / f"{name}.{fmt}"
            fig.savefig(p, dpi=dpi)
            paths[fmt] = p
    return paths
