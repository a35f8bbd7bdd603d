"""The colours of muacp's figures and animations: one per vehicle, from matplotlib's
``tab10`` (up to ten vehicles) or ``tab20``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def colours(n: int) -> list:
    """``n`` colours, one per vehicle, repeating after the map's last."""
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]
