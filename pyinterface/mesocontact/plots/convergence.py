"""Plot of the time-step convergence: error against run time and against dt (PNG).

Takes the results of :func:`mesocontact.scenes.crosschecks.convergence.run_case`; like the
other plots, matplotlib's object API on the Agg canvas, data in, path out.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot"]


def plot(results, path: str) -> str:
    """Error against wall time (left) and against dt/t_c (right), log-log.

    One line per engine and case; the exact solver's cost is the dashed
    vertical line (its error is round-off). Writes ``path`` (PNG) and
    returns it.
    """
    results = [results] if isinstance(results, dict) else list(results)
    fig = Figure(figsize=(11, 4.6), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax, bx = fig.subplots(1, 2)
    markers = {"lammps": "o", "reference": "s"}
    styles = {"lammps": "-", "reference": "--"}
    colors = ["C0", "C1", "C2", "C3", "C4", "C5"]
    floor = 1e-16
    for k, res in enumerate(results):
        col = colors[k % len(colors)]
        multi = len(results) > 1
        for eng, fit in res["order"].items():
            rows = sorted((r for r in res["rows"] if r["engine"] == eng), key=lambda r: r["n"])
            err = np.maximum([r["error"] for r in rows], floor)
            wall = [r["wall_s"] for r in rows]
            dtn = [r["dt_over_tc"] for r in rows]
            lab = f"{res['case'] + ' ' if multi else ''}{eng} (p = {fit['p']:.2f})"
            c = col if multi else ("C0" if eng == "lammps" else "C1")
            ax.loglog(wall, err, styles[eng], marker=markers[eng], color=c, label=lab, ms=4)
            bx.loglog(dtn, err, styles[eng], marker=markers[eng], color=c, label=lab, ms=4)
            if not multi and eng == "lammps":
                for r, er in zip(rows, err):
                    if r["n"] in (rows[0]["n"], rows[-1]["n"]) or abs(math.log10(r["n"]) % 1) < 1e-9:
                        ax.annotate(f"N={r['n']:.0f}", (r["wall_s"], er), fontsize=7,
                                    textcoords="offset points", xytext=(4, 4))
        ax.axvline(res["exact"]["wall_s"], color=col if multi else "k", ls=":", lw=1.2,
                   label=f"{res['case'] + ' ' if multi else ''}exact solver "
                         f"({1e3 * res['exact']['wall_s']:.1f} ms, round-off)")
    # guide slopes on the right panel
    x = np.array([1e-4, 1e-1])
    ref = results[0]
    r0 = [r for r in ref["rows"] if r["engine"] == next(iter(ref["order"]))]
    if r0:
        rmid = r0[len(r0) // 2]
        for p, ls in ((1, (0, (1, 3))), (2, (0, (5, 3)))):
            y = rmid["error"] * (x / rmid["dt_over_tc"]) ** p
            bx.loglog(x, y, color="0.6", ls=ls, lw=1, label=f"slope {p}")
    ax.set_xlabel("wall time of one impact (s)")
    ax.set_ylabel("|e - e_exact|")
    ax.set_title("accuracy against run time")
    bx.set_xlabel("dt / t_c(kp)")
    bx.set_ylabel("|e - e_exact|")
    bx.set_title("convergence in the time step")
    for a in (ax, bx):
        a.grid(True, which="major", alpha=0.3)
        a.legend(fontsize=7)
    fig.savefig(path, dpi=120)
    return path
