"""Quick offscreen pictures of meshes (matplotlib, no OpenGL): for reports and for looking.

Faces are projected orthographically after a view rotation, sorted back to front (painter's
algorithm) and drawn as flat polygons, shaded by a headlight and optionally colored by a
per-vertex scalar. Good enough to see creases, flipped normals and holes.
"""
from __future__ import annotations

import io

import numpy as np

from srcurvann.core.atomic import write_bytes


def _view(azim, elev):
    a, e = np.radians(azim), np.radians(elev)
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    # look along -y of the rotated frame: screen x = X, screen y = Z, depth = Y
    return Rx @ Rz


def draw_mesh(ax, V, F, values=None, *, azim=30.0, elev=20.0, cmap="jet", vlim=None):
    """Draw ``(V, F)`` into a matplotlib axis, colored by per-vertex ``values``: scalars through
    ``cmap`` (``vlim`` or the 2-98 percentiles), or ``(n,3)`` RGB in 0..255 as given."""
    from matplotlib import colormaps
    from matplotlib.collections import PolyCollection

    W = (V - V.mean(0)) @ _view(azim, elev).T
    tri = W[F]                                              # (m, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
    facing = -n[:, 1]                                       # toward the viewer at -y
    shade = 0.25 + 0.75 * np.clip(np.abs(facing), 0, 1)
    if values is None:
        base = np.tile([0.75, 0.75, 0.78], (len(F), 1))
    elif np.ndim(values) == 2:                               # per-vertex RGB in 0..255
        base = np.asarray(values, dtype=np.float64)[F].mean(1) / 255.0
    else:
        lo, hi = vlim if vlim is not None else np.percentile(values, [2, 98])
        t = np.clip((values[F].mean(1) - lo) / max(hi - lo, 1e-12), 0, 1)
        base = colormaps[cmap](t)[:, :3]
    color = base * shade[:, None]
    color[facing < 0] *= np.array([1.0, 0.55, 0.55])        # back faces tinted red
    order = np.argsort(-tri[:, :, 1].mean(1), kind="stable")   # far to near
    polys = tri[order][:, :, [0, 2]]
    ax.add_collection(PolyCollection(polys, facecolors=color[order], edgecolors="none"))
    r = np.abs(W[:, [0, 2]]).max() * 1.05
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axis("off")


def mesh_sheet(meshes, path, *, titles=None, values=None, cols=4, size=3.0, **kw) -> None:
    """A grid of mesh pictures written to ``path`` (PNG), atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = int(np.ceil(len(meshes) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(cols * size, rows * size), dpi=100,
                             squeeze=False)
    for i, ax in enumerate(axes.flat):
        if i < len(meshes):
            V, F = meshes[i]
            draw_mesh(ax, V, F, None if values is None else values[i], **kw)
            if titles:
                ax.set_title(titles[i], fontsize=9)
        else:
            ax.axis("off")
    fig.tight_layout()
    save_png(fig, path)


def save_png(fig, path) -> None:
    """Write a matplotlib figure as PNG atomically, without the version stamp, then close it.

    Equal figures give equal bytes, so report PNGs stay reproducible DVC outputs.
    """
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())
