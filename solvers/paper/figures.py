"""Figures 1-4 of the paper as PNG files (needs the ``plot`` extra: matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...models.atomic import atomic_path

__all__ = ["write_figures"]

HIST_BINS = 18  # K of section 2.1: 10-degree bins over [0, 180]


def _histograms(ax_row, angles: dict[str, np.ndarray], labels: list[tuple[str, str]]) -> None:
    for ax, (label, title) in zip(ax_row, labels):
        a = angles[label].ravel()
        ax.hist(
            a,
            bins=HIST_BINS,
            range=(0, 180),
            weights=np.full(a.size, 100.0 / a.size),
            color="tab:blue",
            edgecolor="white",
        )
        ax.axvline(90, color="tab:red", lw=1, ls="--")
        ax.set_title(title)
        ax.set_xlabel("e [deg]")
        ax.set_xlim(0, 180)
    ax_row[0].set_ylabel("frequency [%]")


#: Figs 1-3: (file, title, [(row label of Tables 2-4, panel title)]).
HISTOGRAM_FIGURES: tuple[tuple[str, str, list[tuple[str, str]]], ...] = (
    (
        "fig1.png",
        "Fig. 1: SCARA, eq 15 distribution",
        [("Jacobian transp.", "(a) Jacobian transpose"), ("L–M modified", "(b) modified L-M")],
    ),
    (
        "fig2.png",
        "Fig. 2: SCARA, first-order approximation",
        [(f"1st approx. a{k}", f"({c}) alpha{k}") for c, k in zip("abc", (1, 2, 5))],
    ),
    (
        "fig3.png",
        "Fig. 3: SCARA, second-order approximation",
        [(f"2nd approx. a{k}", f"({c}) alpha{k}") for c, k in zip("abc", (1, 2, 5))],
    ),
)

#: Legend of Fig. 4 per method, as the paper numbers them.
TRAJECTORY_NAMES = {
    "pinv": "(1) J#",
    "transpose": "(2) J^T",
    "mlm": "(3) mLM",
    "approx1": "(4) appr1",
    "approx2": "(5) appr2",
}


def _trajectories(ax, paths: dict, task: int, three_d: bool) -> None:
    """One panel of Fig. 4: every method's path of ``task``, in the order of ``paths``."""
    for (t, method), p in paths.items():
        if t != task:
            continue
        label = TRAJECTORY_NAMES.get(method, method)
        if three_d:
            ax.plot(p[:, 0], p[:, 1], p[:, 2], label=label)
        else:
            ax.plot(p[:, 0], p[:, 1], label=label)
    start = next(p for (t, _), p in paths.items() if t == task)[0]
    if three_d:
        ax.scatter(*start[:3], color="k", s=15)
        ax.set_zlabel("z [m]")
    else:
        ax.plot(*start[:2], "ko", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def write_figures(out: Path, angles: dict[str, np.ndarray], paths: dict) -> list[Path]:
    """Write fig1.png-fig3.png (SCARA histograms) and fig4.png (Table 6 trajectories).

    Args:
        out: Output directory (created).
        angles: Eq 15 angles [deg] per row label of Table 3, from
            :func:`jacobian_ik.solvers.paper.reproduce.eq15_angles`.
        paths: Task-space trajectories ``{(task, method): (T, m)}`` of Tasks 1-3 (the first
            method of each task gives the start dot), from
            :func:`jacobian_ik.solvers.paper.reproduce.table6`.

    Returns:
        The paths of the four files.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for fname, title, labels in HISTOGRAM_FIGURES:
        fig, axes = plt.subplots(1, len(labels), figsize=(4 * len(labels), 3.2), sharey=True)
        _histograms(np.atleast_1d(axes), angles, labels)
        fig.suptitle(title)
        fig.tight_layout()
        with atomic_path(out / fname) as tmp:
            fig.savefig(tmp, dpi=110)
        plt.close(fig)
        written.append(out / fname)

    fig = plt.figure(figsize=(15, 4.6))
    for k, task in enumerate((1, 2, 3)):
        three_d = task == 3
        ax = fig.add_subplot(1, 3, k + 1, projection="3d" if three_d else None)
        _trajectories(ax, paths, task, three_d)
        ax.set_title(f"({'abc'[k]}) Task {task}")
        if k == 0:
            ax.legend(fontsize=8)
    fig.suptitle("Fig. 4: task-space trajectories (black dot: start)")
    fig.tight_layout()
    with atomic_path(out / "fig4.png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    written.append(out / "fig4.png")
    return written
