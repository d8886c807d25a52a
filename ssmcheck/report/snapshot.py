"""The scene at a violation's peak as a PNG: two orthographic views (top x-y, side x-z).

Robot segments as thick lines, the human cloud coloured by body region, the binding pair
(robot point -> human point) in red. All coordinates in the robot's base frame [m].
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..audit.result import PeakSnapshot  # noqa: E402

VIEWS = (("top view (x-y)", 0, 1), ("side view (x-z)", 0, 2))


def _limits(snap: PeakSnapshot, a: int, b: int) -> tuple[tuple[float, float], tuple[float, float]]:
    pts = [snap.r_a, snap.r_b]
    if snap.point_xyz is not None:
        pts.append(snap.point_xyz[None, :])
    if len(snap.points):
        pts.append(snap.points)
    allp = np.vstack([p for p in pts if len(p)]) if any(len(p) for p in pts) else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo)[[a, b]].max()) / 2 + 0.1, 0.3)
    return (centre[a] - half, centre[a] + half), (centre[b] - half, centre[b] + half)


def scene_png(snap: PeakSnapshot, region_names: list[str], title: str) -> bytes:
    """PNG bytes of the two views of one peak snapshot."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.8), dpi=110)
    cmap = plt.get_cmap("tab10")
    present = sorted({int(r) for r in np.asarray(snap.region)})
    for ax, (name, a, b) in zip(axes, VIEWS):
        for k in present:
            sel = np.asarray(snap.region) == k
            label = region_names[k] if 0 <= k < len(region_names) else f"region {k}"
            ax.scatter(
                snap.points[sel, a], snap.points[sel, b], s=2, color=cmap(k % 10), label=label, alpha=0.6
            )
        for i in range(len(snap.r_a)):
            ax.plot(
                [snap.r_a[i, a], snap.r_b[i, a]],
                [snap.r_a[i, b], snap.r_b[i, b]],
                "-o",
                color="#333",
                lw=3,
                ms=4,
                label="robot segments" if i == 0 else None,
            )
        if snap.link_xyz is not None and snap.point_xyz is not None:
            ax.plot(
                [snap.link_xyz[a], snap.point_xyz[a]],
                [snap.link_xyz[b], snap.point_xyz[b]],
                "-",
                color="#d00",
                lw=2.5,
                label="binding pair",
            )
            ax.plot(snap.point_xyz[a], snap.point_xyz[b], "*", color="#d00", ms=12)
        xl, yl = _limits(snap, a, b)
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[a] + " [m]")
        ax.set_ylabel("xyz"[b] + " [m]")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    axes[1].legend(loc="upper right", fontsize=7, markerscale=3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()
