"""Quick offscreen pictures of meshes, no OpenGL: for reports and for looking.

Two renderers. :func:`render_faces` is numpy alone (the light install's, for the repair's
report): a z-buffer of the faces projected orthographically along a view direction, flat shaded
by a headlight, supersampled twice, written by :func:`png_bytes` (zlib, no imaging library; equal
arrays give equal bytes). :func:`draw_mesh` draws into a matplotlib axis (the pipeline's plots):
faces sorted back to front (painter's algorithm) as flat polygons, optionally colored by a
per-vertex scalar. Both are good enough to see creases, flipped normals and holes.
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


def triangle_pixels(P, width: int, height: int):
    """Every pixel whose center ``(col + 0.5, row + 0.5)`` lies in a triangle: the candidates in
    each triangle's bounding box, made at once with ``np.repeat`` (the cost is the sum of the
    boxes' areas), tested by barycentric coordinates.

    Parameters
    ----------
    P : (t,3,2) float, the triangles' corners in pixel coordinates (column, row)
    width, height : int, the image's size

    Returns
    -------
    tri, row, col : (k,) int, each covered (triangle, pixel); lam : (k,3) its barycentrics
    """
    P = np.asarray(P, np.float64)
    top = np.array([width - 1, height - 1])
    lo = np.clip(np.floor(P.min(1) - 0.5).astype(np.int64), 0, top)
    hi = np.clip(np.ceil(P.max(1) - 0.5).astype(np.int64), 0, top)
    seen = (P.max(1) >= 0).all(1) & (P.min(1) <= [width, height]).all(1)   # off the image: none
    w = np.where(seen, hi[:, 0] - lo[:, 0] + 1, 0)
    h = np.where(seen, hi[:, 1] - lo[:, 1] + 1, 0)
    n = w * h
    tri = np.repeat(np.arange(len(P)), n)
    k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    col = lo[tri, 0] + k % w[tri]
    row = lo[tri, 1] + k // w[tri]
    a, b, c = P[tri, 0], P[tri, 1], P[tri, 2]
    px, py = col + 0.5, row + 0.5
    den = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = np.abs(den) > 1e-300
    den = np.where(ok, den, 1.0)
    l1 = ((px - a[:, 0]) * (c[:, 1] - a[:, 1]) - (py - a[:, 1]) * (c[:, 0] - a[:, 0])) / den
    l2 = ((b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (b[:, 1] - a[:, 1]) * (px - a[:, 0])) / den
    l0 = 1.0 - l1 - l2
    eps = -1e-9
    ins = ok & (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    return tri[ins], row[ins], col[ins], np.stack([l0[ins], l1[ins], l2[ins]], 1)


def look_at(direction, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """The rotation ``(3,3)`` whose rows are the screen's x, y (up) and the depth axis, for a
    camera looking along ``direction`` ``(3,)`` (toward the scene)."""
    d = np.asarray(direction, np.float64)
    d = d / (np.linalg.norm(d) + 1e-300)
    u = np.asarray(up, np.float64)
    if abs(float(d @ u)) > 0.95:                      # looking along the up axis: take another
        u = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.95 else np.array([1.0, 0.0, 0.0])
    x = np.cross(d, u)
    x /= np.linalg.norm(x)
    y = np.cross(x, d)
    return np.stack([x, y, d])


def render_faces(V, F, face_colors, *, direction=(0.0, 1.0, 0.0), center=None, radius=None,
                 size: int = 256, background=(255, 255, 255), corner_uv=None,
                 images=(), face_image=None) -> np.ndarray:
    """A z-buffered picture of the triangles ``(V, F)`` (module notes).

    Parameters
    ----------
    V : (n,3) float, F : (m,3) int
    face_colors : (m,3) uint8 or float 0..255, each face's color before shading
    direction : (3,) the view direction (from the camera into the scene)
    center : (3,) the point at the picture's middle (default: the faces' bounding-box center)
    radius : float, the half width shown (default: the faces' extent around ``center``)
    size : int, the picture is ``size x size``
    corner_uv : (m,3,2) float, optional, texture coordinates per corner (OBJ's: v up), with
        ``images`` (a list of (H,W,3|4) uint8 textures) and ``face_image`` (m,) each face's
        index into them (-1: none): a textured face's pixels take the texel under them
        (nearest, shaded) instead of its color

    Returns
    -------
    (size, size, 3) uint8; faces seen from behind are tinted red, as in :func:`draw_mesh`.
    """
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    ss = 2 * int(size)                                   # supersampled twice, then averaged
    img = np.empty((ss * ss, 3))
    img[:] = background
    if len(F) == 0:
        return _downsample(img.reshape(ss, ss, 3))
    R = look_at(direction)
    used = V[np.unique(F)]
    c = (used.min(0) + used.max(0)) / 2 if center is None else np.asarray(center, np.float64)
    W = (V - c) @ R.T                                    # screen x, y, depth
    r = float(np.abs(W[np.unique(F), :2]).max()) * 1.05 if radius is None else float(radius)
    r = max(r, 1e-12)
    uv = np.stack([(W[:, 0] / r + 1) * ss / 2, (1 - W[:, 1] / r) * ss / 2], 1)
    T = W[F]
    Tw = V[F]                                            # normals in the world (the screen
    n = np.cross(Tw[:, 1] - Tw[:, 0], Tw[:, 2] - Tw[:, 0])   # frame is left-handed)
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
    facing = -(n @ R[2])                                 # toward the camera
    shade = 0.3 + 0.7 * np.abs(facing)
    col = np.asarray(face_colors, np.float64)[:, :3] * shade[:, None]
    col[facing < 0] *= np.array([1.0, 0.55, 0.55])
    tri, row, col_, lam = triangle_pixels(uv[F], ss, ss)
    pix = row * ss + col_
    z = (lam[:, 0] * T[tri, 0, 2] + lam[:, 1] * T[tri, 1, 2] + lam[:, 2] * T[tri, 2, 2])
    order = np.lexsort((tri, z, pix))                    # per pixel the nearest, then lowest id
    first = np.r_[True, pix[order][1:] != pix[order][:-1]][: len(order)]
    sel = order[first]
    img[pix[sel]] = col[tri[sel]]
    if corner_uv is not None and len(images):
        cuv = np.asarray(corner_uv, np.float64)
        fim = np.asarray(face_image, np.int64)
        t = tri[sel]
        for i, image in enumerate(images):
            ok = (fim[t] == i) & np.isfinite(cuv[t]).all((1, 2))
            uvp = np.einsum("kj,kjc->kc", lam[sel][ok], cuv[t[ok]])
            H, Wd = image.shape[:2]
            x = np.clip((uvp[:, 0] * Wd).astype(np.int64), 0, Wd - 1)
            y = np.clip(((1.0 - uvp[:, 1]) * H).astype(np.int64), 0, H - 1)
            img[pix[sel][ok]] = np.asarray(image, np.float64)[y, x, :3] * shade[t[ok]][:, None]
    return _downsample(img.reshape(ss, ss, 3))


def _downsample(img) -> np.ndarray:
    h, w = img.shape[0] // 2, img.shape[1] // 2
    out = img.reshape(h, 2, w, 2, 3).mean((1, 3))
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def png_bytes(rgb) -> bytes:
    """An ``(H, W, 3)`` uint8 image as PNG bytes (8-bit RGB, no metadata: equal images, equal
    bytes)."""
    import struct
    import zlib

    a = np.ascontiguousarray(rgb, np.uint8)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"png_bytes: expected an (H, W, 3) image, got {a.shape}")
    h, w = a.shape[:2]
    raw = np.concatenate([np.zeros((h, 1), np.uint8), a.reshape(h, w * 3)], 1).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + \
            struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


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
