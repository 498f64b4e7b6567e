"""A textured scan's texture carried through its repair: the originals' corners kept bit for bit,
texture coordinates and texels for the fill.

1. **Kept faces** (:func:`kept_corners`): each output face the repair kept is found among the
   input's faces by its corners' exact positions (the repair never moves a vertex; the cleaning
   may reorder, re-wind, weld or drop faces), and takes that face's corner UVs and material, each
   corner by its position, so re-wound faces keep theirs too.
2. **The fill** (:func:`fill_texture`), per connected piece of fill faces:
   - *inside one chart*: the faces around its boundary share one material and give every
     boundary vertex one UV (no seam on the boundary). The new vertices get the harmonic
     interpolation of the boundary UVs (:func:`srcurvann.repair.attributes.harmonic_values`),
     kept only if no UV triangle flips against the chart's orientation and every new UV stays
     inside the boundary's UV polygon and in ``[0, 1]``;
   - *a chart of its own* otherwise (a seam on the boundary, a fold): the piece's harmonic disk
     map (:func:`srcurvann.images.parametrize.parametrize`; a planar projection for a piece that
     is no disk), packed into a cell of a texture of the fill's own (``srcurvann_fill``), so that
     no original corner's UV and no atlas pixel an original face uses changes.
3. **Texels** (:func:`paint`): the fill's texels are a harmonic blend of the colors around the
   hole (sampled from the atlas at the boundary's UVs, interpolated over the fill like the UVs,
   then barycentrically per texel): smooth, never black, never a smear. In the atlas only texels
   that no original face's UV triangle covers are painted. ``fill_color`` paints them flat.
   Decoding and encoding atlases needs Pillow (the ``texture`` extra, also in ``pipeline``);
   without it the UVs are made and the images copied, unpainted, with a note.
"""
from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo
from srcurvann.mesh.texture import Material, Texture
from srcurvann.repair.attributes import harmonic_values
from srcurvann.viz import png_bytes, triangle_pixels

FILL_MATERIAL = "srcurvann_fill"     # the material of fill charts of their own (own image)
FILL_IMAGE = "srcurvann_fill.png"
CELL = 64                            # texels per side of a fill chart's cell


def _corner_keys(P):
    """A void key per face from its three corner positions ``(m,3,3)``, order-free."""
    s = np.ascontiguousarray(P, np.float64).reshape(len(P), 3, 3)
    flat = s.view(np.dtype((np.void, 24))).reshape(len(P), 3)
    flat = np.sort(flat, axis=1)
    return np.ascontiguousarray(flat).view(np.dtype((np.void, 72))).ravel()


def kept_corners(V_in, F_in, tex: Texture, V_out, F_out, kept):
    """Corner UV indices ``(m_out,3)`` and materials ``(m_out,)`` of the output faces
    ``kept`` (bool) from the input face with the same corner positions (-1 where none)."""
    V_in, V_out = np.asarray(V_in, np.float64), np.asarray(V_out, np.float64)
    F_in, F_out = np.asarray(F_in, np.int64), np.asarray(F_out, np.int64)
    fuv = np.full((len(F_out), 3), -1, np.int64)
    mat = np.full(len(F_out), -1, np.int64)
    ki = np.flatnonzero(kept)
    if not len(ki):
        return fuv, mat
    a = _corner_keys(V_in[F_in])
    b = _corner_keys(V_out[F_out[ki]])
    order = np.argsort(a, kind="stable")
    pos = np.minimum(np.searchsorted(a[order], b), len(a) - 1)
    hit = a[order][pos] == b
    g = order[pos[hit]]
    f = ki[hit]
    Pin, Pout = V_in[F_in[g]], V_out[F_out[f]]                   # (k,3,3)
    same = (Pout[:, :, None, :] == Pin[:, None, :, :]).all(-1)   # (k, out corner, in corner)
    c = np.argmax(same, axis=2)
    fuv[f] = np.take_along_axis(tex.fuv[g], c, 1)
    mat[f] = tex.material[g]
    return fuv, mat


@dataclass
class FillResult:
    """What :func:`fill_texture` made: the output's texture and how each piece was charted."""
    texture: Texture
    shared: int                 # pieces in the chart around them
    own: int                    # pieces in a chart of their own
    painted: bool


def _signed_area(uv, T):
    a, b, c = uv[T[:, 0]], uv[T[:, 1]], uv[T[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _inside(points, seg_a, seg_b):
    """Even-odd: whether each point ``(k,2)`` lies inside the polygon of segments."""
    px, py = points[:, 0][:, None], points[:, 1][:, None]
    ax, ay, bx, by = seg_a[:, 0][None], seg_a[:, 1][None], seg_b[:, 0][None], seg_b[:, 1][None]
    cross = (ay > py) != (by > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = ax + (py - ay) * (bx - ax) / (by - ay)
    return ((cross & (px < x)).sum(1) % 2) == 1


def fill_texture(V, F, filled, new, fuv_kept, mat_kept, tex: Texture, *, fill_color=None):
    """The output's :class:`Texture` (module notes): the kept faces' corners as
    :func:`kept_corners` gave them, each fill piece charted and its texels painted.

    Parameters
    ----------
    V : (n,3), F : (m,3) the repaired mesh; ``filled`` (m,) bool its fill faces, ``new`` (n,)
        bool its new vertices
    fuv_kept, mat_kept : :func:`kept_corners`' output
    tex : the input's texture (its ``uv`` rows are kept first, unchanged)
    fill_color : (r, g, b), optional, the fill's texels flat in this color
    """
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    filled = np.asarray(filled, bool)
    fuv = fuv_kept.copy()
    mat = mat_kept.copy()
    uv_rows = [np.asarray(tex.uv, np.float64)]
    n_uv = len(tex.uv)
    materials = list(tex.materials)
    images = _decode_images(materials) if filled.any() else {}
    shared = own = 0
    own_pieces = []
    paint_jobs = []                        # (material, fill faces, boundary edges, their UVs)
    if filled.any():
        fi = np.flatnonzero(filled)
        _, lab = topo.face_components(F[fi])            # connected through shared edges
        # every kept face's corners, by vertex: edge -> kept face lookup for the boundaries
        kept_idx = np.flatnonzero(~filled)
        KE = np.sort(F[kept_idx][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), 1)
        kkey = topo.pair_keys(KE, len(V))
        kface = np.repeat(kept_idx, 3)
        korder = np.argsort(kkey, kind="stable")
        kkey_s = kkey[korder]
        by_piece = np.argsort(lab, kind="stable")
        starts = np.r_[0, np.flatnonzero(np.diff(lab[by_piece])) + 1, len(lab)]
        for p in range(len(starts) - 1):
            faces = fi[by_piece[starts[p]:starts[p + 1]]]
            T = F[faces]
            E = np.sort(T[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), 1)
            ekey = topo.pair_keys(E, len(V))
            pos = np.minimum(np.searchsorted(kkey_s, ekey), len(kkey_s) - 1)
            hit = kkey_s[pos] == ekey if len(kkey_s) else np.zeros(len(ekey), bool)
            j = korder[pos[hit]]
            g = kface[j]                                   # the kept face across each edge
            ends = E[hit]
            Fg = F[g]
            # the UV index each boundary end has in the kept face across the edge
            ia = np.where(Fg == ends[:, [0]], fuv[g], -1).max(1)
            ib = np.where(Fg == ends[:, [1]], fuv[g], -1).max(1)
            Vl, Tl, verts = topo.submesh(V, F, faces)         # the piece in local ids
            res = _chart_in_place(Vl, Tl, verts, new, ends, ia, ib, mat[g], uv_rows[0])
            if res is not None:
                vuv, m = res
                rows = np.full(len(verts), -1, np.int64)      # per local vertex: its UV row
                keep_b = ~new[verts]
                rows[keep_b] = vuv[keep_b, 0].astype(np.int64)
                rows[~keep_b] = n_uv + np.arange(int((~keep_b).sum()))
                uv_rows.append(vuv[~keep_b, 1:])
                n_uv += int((~keep_b).sum())
                fuv[faces] = rows[Tl]
                mat[faces] = m
                shared += 1
                paint_jobs.append((m, faces, ends, ia, ib))
            else:
                mg = mat[g][mat[g] >= 0]                    # the material mostly around it
                own_pieces.append((faces, ends, ia, ib,
                                   int(np.bincount(mg).argmax()) if len(mg) else None))
                own += 1
    if own_pieces:
        k = int(np.ceil(np.sqrt(len(own_pieces))))
        fill_m = len(materials)
        materials.append(Material(FILL_MATERIAL, ["Kd 1 1 1", f"map_Kd {FILL_IMAGE}"],
                                  {"map_Kd": (FILL_IMAGE, None)}))
        for q, (faces, ends, ia, ib, mg) in enumerate(own_pieces):
            Vl, Tl, verts = topo.submesh(V, F, faces)
            cell = np.array([q % k, q // k], np.float64)
            uvq = (cell + 0.08 + 0.84 * _own_chart(Vl, Tl)) / k
            uvq[:, 1] = 1.0 - uvq[:, 1]                       # OBJ's v grows upwards
            uv_rows.append(uvq)
            fuv[faces] = n_uv + Tl
            n_uv += len(verts)
            mat[faces] = fill_m
        paint_own = (k, own_pieces)
    else:
        paint_own = None
    out = Texture(np.concatenate(uv_rows), fuv, mat, materials, list(tex.notes))
    painted = paint(V, F, out, images, paint_jobs, paint_own, fill_color=fill_color)
    return FillResult(out, shared, own, painted)


def _chart_in_place(Vl, Tl, verts, new, ends, ia, ib, mats, uv):
    """The piece's UVs inside the chart around it, or None (module notes). ``(Vl, Tl, verts)``:
    the piece as :func:`srcurvann.mesh.topology.submesh` gives it. Returns ``(rows (k,3): per local vertex its UV index or -1, u, v;
    the material)``."""
    if len(ends) == 0 or (ia < 0).any() or (ib < 0).any():
        return None
    if len(np.unique(mats)) != 1 or mats[0] < 0:
        return None
    bv = np.concatenate([ends[:, 0], ends[:, 1]])
    bi = np.concatenate([ia, ib])
    order = np.argsort(bv, kind="stable")
    bv, bi = bv[order], bi[order]
    first = np.r_[True, bv[1:] != bv[:-1]]
    vals = uv[bi]
    # one UV per boundary vertex: every corner of it across the boundary gives the same value
    if not np.array_equal(vals, vals[first][np.cumsum(first) - 1]):
        return None
    b_ids, b_uv, b_idx = bv[first], vals[first], bi[first]
    if new[b_ids].any():
        return None
    known = ~new[verts]
    pos = topo.local_ids(b_ids, verts[known])
    if (pos < 0).any():
        return None                               # an original vertex off the boundary
    full = np.zeros((len(verts), 2))
    full[known] = b_uv[pos]
    full[~known] = harmonic_values(Vl, Tl, known, full)
    # checks: no flip against the chart, inside the boundary polygon, inside [0, 1]
    area = _signed_area(full, Tl)
    orient = np.sign(np.median(area)) if len(area) else 0.0
    if orient == 0 or (np.sign(area) != orient).any() or (np.abs(area) < 1e-14).any():
        return None
    inner = full[~known]
    if len(inner) and (((inner < 0) | (inner > 1)).any()
                       or not _inside(inner, uv[ia], uv[ib]).all()):
        return None
    rows = np.c_[np.full(len(verts), -1.0), full]
    rows[known, 0] = b_idx[pos]
    return rows, int(mats[0])


def _own_chart(Vl, Tl):
    """A piece's own chart in ``[0, 1]^2`` (its local vertices ``Vl``, triangles ``Tl``): its
    harmonic disk map, or a planar projection when it is no disk."""
    from srcurvann.images.parametrize import parametrize

    try:
        uv = np.asarray(parametrize(Vl, Tl, method="harmonic", size=1, margin=0).uv, np.float64)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):
        c = Vl - Vl.mean(0)
        _, _, Wt = np.linalg.svd(c, full_matrices=False)
        uv = c @ Wt[:2].T
    lo, hi = uv.min(0), uv.max(0)
    return (uv - lo) / max(float((hi - lo).max()), 1e-300)


def _decode_images(materials) -> dict:
    """``{material index: (H, W, C) uint8}`` of the diffuse images Pillow can decode."""
    try:
        from PIL import Image
    except ImportError:
        return {}
    out = {}
    for i, m in enumerate(materials):
        data = m.diffuse
        if data:
            try:
                out[i] = np.array(Image.open(io.BytesIO(data)).convert("RGBA"))
            except Exception:  # noqa: BLE001 - an undecodable image is left as it is
                continue
    return out


def _sample(img, uv):
    """Bilinear samples ``(k, C)`` of an image at OBJ UVs ``(k,2)`` (v up)."""
    h, w = img.shape[:2]
    x = np.clip(uv[:, 0] * w - 0.5, 0, w - 1)
    y = np.clip((1.0 - uv[:, 1]) * h - 0.5, 0, h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    at = lambda r, c: img[r, c].astype(np.float64)       # noqa: E731 (the samples only)
    return ((at(y0, x0) * (1 - fx) + at(y0, x1) * fx) * (1 - fy)
            + (at(y1, x0) * (1 - fx) + at(y1, x1) * fx) * fy)


def _raster(img_shape, uvT, colors):
    """Texels ``(rows, cols, colors)`` covered by UV triangles ``(t,3,2)`` (OBJ's: v up) with
    per-corner colors ``(t,3,C)`` or None, barycentric (:func:`srcurvann.viz.triangle_pixels`)."""
    h, w = img_shape[:2]
    P = np.stack([uvT[..., 0] * w, (1.0 - uvT[..., 1]) * h], -1)
    t, r, c, lam = triangle_pixels(P, w, h)
    col = None if colors is None else np.einsum("kj,kjc->kc", lam, colors[t])
    return r, c, col


def _corner_colors(V, F, faces, img, ends, ia, ib, uv):
    """``(colors (k, C), the piece's faces in local ids)`` of the fill piece ``faces``: the
    atlas at the boundary's UVs, harmonic inside."""
    Vl, Tl, verts = topo.submesh(V, F, faces)
    bv = np.concatenate([ends[:, 0], ends[:, 1]])
    bi = np.concatenate([ia, ib])
    ok = bi >= 0
    vals = np.zeros((len(verts), img.shape[2] if img is not None else 4))
    known = np.zeros(len(verts), bool)
    if ok.any() and img is not None:
        loc = topo.local_ids(verts, bv[ok])
        np.add.at(vals, loc, _sample(img, uv[bi[ok]]))
        cnt = np.bincount(loc, minlength=len(verts)).astype(np.float64)
        known = cnt > 0
        vals[known] /= cnt[known][:, None]
    if not known.any():
        vals[:] = 160.0
        return vals, Tl
    vals[~known] = harmonic_values(Vl, Tl, known, vals)
    return vals, Tl


def paint(V, F, tex: Texture, images: dict, jobs, own, *, fill_color=None) -> bool:
    """Paint the fill's texels (module notes); returns whether any image was painted (False
    without Pillow or decodable images). Updates ``tex.materials``' image bytes in place."""
    try:
        from PIL import Image
    except ImportError:
        Image = None
        if jobs or own:
            tex.notes.append("the fill's texels are not painted from the atlas: pip install "
                             "'srcurvann[texture]' (Pillow)")
    painted = False
    uv0 = tex.uv
    covered, touched = {}, set()       # per material: the texels the kept faces use (once)
    for m, faces, ends, ia, ib in jobs:
        img = images.get(m)
        if img is None:
            continue
        if m not in covered:
            covered[m] = _covered(img.shape, uv0, tex, m,
                                  np.concatenate([j[1] for j in jobs if j[0] == m]))
        colors, Tl = _corner_colors(V, F, faces, img, ends, ia, ib, uv0)
        if fill_color is not None:
            colors[:, :3] = fill_color
        r, c, col = _raster(img.shape, uv0[tex.fuv[faces]], colors[Tl])
        keep = ~covered[m][r, c]
        img[r[keep], c[keep], :col.shape[1]] = np.clip(np.rint(col[keep]), 0, 255)
        painted = True
        touched.add(m)
    for i in sorted(touched):                      # (decoded images: Pillow is there)
        mtr = tex.materials[i]
        name = mtr.images["map_Kd"][0]
        buf = io.BytesIO()
        Image.fromarray(images[i]).save(buf, format="PNG")
        png = name if name.lower().endswith(".png") else name.rsplit(".", 1)[0] + ".png"
        mtr.images["map_Kd"] = (png, buf.getvalue())
        mtr.statements = [(" ".join(st.split()[:-1] + [png]) if st.split()[0] == "map_Kd"
                           else st) for st in mtr.statements]
    if own is not None:
        k, pieces = own
        size = k * CELL
        canvas = np.zeros((size, size, 4), np.float64)
        have = np.zeros((size, size), bool)
        for faces, ends, ia, ib, mg in pieces:
            img = images.get(mg) if mg is not None else None
            colors, Tl = _corner_colors(V, F, faces, img, ends, ia, ib, uv0)
            if colors.shape[1] == 3:
                colors = np.c_[colors, np.full(len(colors), 255.0)]
            if fill_color is not None:
                colors[:, :3] = fill_color
            r, c, col = _raster((size, size), tex.uv[tex.fuv[faces]], colors[Tl])
            canvas[r, c] = col
            have[r, c] = True
        if have.any():
            from scipy.ndimage import distance_transform_edt

            _, (ri, ci) = distance_transform_edt(~have, return_indices=True)
            canvas = canvas[ri, ci]                  # the cells' margins: the nearest texel
        pix = np.clip(np.rint(canvas), 0, 255).astype(np.uint8)
        if Image is not None:
            buf = io.BytesIO()
            Image.fromarray(pix).save(buf, format="PNG")
            data = buf.getvalue()
        else:                                      # no Pillow: our own writer, RGB
            data = png_bytes(pix[..., :3])
        fm = next(m for m in tex.materials if m.name == FILL_MATERIAL)
        fm.images["map_Kd"] = (FILL_IMAGE, data)
        painted = painted or Image is not None
    return painted


GRID = 256                           # cells per side of the coarse grid that finds kept faces near


def _covered(shape, uv, tex: Texture, m: int, fill_faces):
    """Texels of material ``m``'s image that kept faces' UV triangles cover, near the fill:
    only kept faces whose UV box meets a cell of a coarse grid that a fill face's UV box
    meets are drawn, so the cost is the fill's neighbourhood in the atlas, not the atlas."""
    h, w = shape[:2]
    mask = np.zeros((h, w), bool)

    def cells(T):
        lo = np.clip(np.floor(T.min(1) * GRID).astype(np.int64), 0, GRID - 1)
        hi = np.clip(np.floor(T.max(1) * GRID).astype(np.int64), 0, GRID - 1)
        return lo, hi

    flo, fhi = cells(uv[tex.fuv[fill_faces]])
    diff = np.zeros((GRID + 1, GRID + 1), np.int64)      # the fill's boxes, as a 2D difference
    np.add.at(diff, (flo[:, 1], flo[:, 0]), 1)
    np.add.at(diff, (flo[:, 1], fhi[:, 0] + 1), -1)
    np.add.at(diff, (fhi[:, 1] + 1, flo[:, 0]), -1)
    np.add.at(diff, (fhi[:, 1] + 1, fhi[:, 0] + 1), 1)
    occ = (diff.cumsum(0).cumsum(1)[:GRID, :GRID] > 0).astype(np.int64)
    S = np.zeros((GRID + 1, GRID + 1), np.int64)
    S[1:, 1:] = occ.cumsum(0).cumsum(1)
    sel = (tex.material == m) & (tex.fuv >= 0).all(1)
    sel[fill_faces] = False
    idx = np.flatnonzero(sel)
    if not len(idx):
        return mask
    klo, khi = cells(uv[tex.fuv[idx]])
    hits = (S[khi[:, 1] + 1, khi[:, 0] + 1] - S[klo[:, 1], khi[:, 0] + 1]
            - S[khi[:, 1] + 1, klo[:, 0]] + S[klo[:, 1], klo[:, 0]]) > 0
    if hits.any():
        r, c, _ = _raster(shape, uv[tex.fuv[idx[hits]]], None)
        mask[r, c] = True
    return mask


def carry_texture(V_in, F_in, tex: Texture, V, F, report, *, fill_color=None) -> Texture:
    """The repaired mesh's texture from the input's (module notes): ``report`` is the repair's
    :class:`~srcurvann.repair.run.RepairReport` (its ``filled_face`` and ``new_vertex``). A
    note in the texture says how the fill was charted."""
    filled = np.asarray(report.filled_face, bool)
    fuv, mat = kept_corners(V_in, F_in, tex, V, F, ~filled)
    # kept faces that found no input face with UVs (none where the input had faces without)
    lost = int(((fuv < 0).any(1) & ~filled).sum()) if (tex.fuv >= 0).all() else 0
    res = fill_texture(V, F, filled, np.asarray(report.new_vertex, bool), fuv, mat, tex,
                       fill_color=fill_color)
    out = res.texture
    if lost:
        out.notes.append(f"{lost} kept faces without texture coordinates")
    if res.shared or res.own:
        out.notes.append(f"texture: {res.shared} fill pieces in the chart around them, "
                         f"{res.own} in a chart of their own"
                         + ("" if res.painted else " (texels not painted)"))
    return out
