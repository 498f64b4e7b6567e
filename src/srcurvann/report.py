"""A picture of every repair: ``srcurvann repair ... --report DIR``.

For one mesh, :func:`write_mesh_report` writes ``report.html`` and, per hole, PNGs of the surface
around it before and after the repair (the fill in its own color), the curvature image of the
coarse fill, the same with the pixels to inpaint grey (what the image source was shown) and the
source's completion, beside the hole's figures (edges, diameter, status, reason, seconds). For a
folder, :func:`write_index` writes one page with a row per mesh, linking to each mesh's page.

Everything is numpy (:func:`srcurvann.viz.render_faces`, :func:`srcurvann.viz.png_bytes`):
offscreen, no display, no imaging library, so it runs in the light install. Each hole's view is
local: the faces within a few hole diameters of its loop, found through one KD-tree of the face
centers, so the cost is the holes' neighbourhoods, not the mesh's size per hole. The camera
looks at the fill along its area-weighted normal (the loop's vector area for a hole left open).
"""
from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import write_bytes
from srcurvann.mesh.io import FILL_COLOR
from srcurvann.viz import png_bytes, render_faces

SURFACE = (200, 200, 200)      # the input's faces in the pictures
VIEW_DIAMETERS = 1.6           # a hole's picture shows this many hole diameters across
PICTURE = 256                  # pixels per picture side
IMAGE_ZOOM = 2                 # curvature images are shown this many times their size


def hole_view(V, F, filled, loop, near):
    """Where to look at one hole: ``(center (3,), radius, direction (3,))``.

    ``loop`` ``(k,)`` the hole's boundary vertex ids, ``near`` the ids of the faces around it.
    The direction looks into the surface against the fill's area-weighted normal, or against
    the loop's vector area oriented like the faces around it when the hole has no fill."""
    P = V[loop]
    center = P.mean(0)
    diam = float(np.linalg.norm(P.max(0) - P.min(0)))
    T = V[F[near]]
    An = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    fill = filled[near]
    if fill.any():
        n = An[fill].sum(0)
    else:
        n = 0.5 * np.cross(P, np.roll(P, -1, 0)).sum(0)
        if n @ An.sum(0) < 0:
            n = -n
    if np.linalg.norm(n) < 1e-300:
        n = np.array([0.0, 0.0, 1.0])
    return center, max(diam * VIEW_DIAMETERS / 2, 1e-9), -n / np.linalg.norm(n)


def _zoom(img, k: int = IMAGE_ZOOM):
    return np.repeat(np.repeat(np.asarray(img, np.uint8), k, 0), k, 1)


def hole_pictures(V, F, filled, loops, records, *, fill_color=FILL_COLOR, size=PICTURE):
    """Per hole ``h`` (an index of ``loops``), a dict of pictures ``(H, W, 3)`` uint8:
    ``before`` (the output's input faces around it), ``after`` (with the fill in
    ``fill_color``) and, when the hole was deformed, its fine pass's ``fill``, ``input`` and
    ``inpainted`` curvature images (:func:`srcurvann.repair.hole.roi_pictures`)."""
    from scipy.spatial import cKDTree

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    filled = np.asarray(filled, bool)
    tree = cKDTree(V[F].mean(1))
    by_loop = {r["loop_index"]: r for r in records}
    out = []
    for h, loop in enumerate(loops):
        loop = np.asarray(loop, np.int64)
        P = V[loop]
        diam = float(np.linalg.norm(P.max(0) - P.min(0)))
        near = np.asarray(sorted(tree.query_ball_point(P.mean(0), diam * VIEW_DIAMETERS)),
                          np.int64)
        if len(near) == 0:
            near = np.flatnonzero(np.isin(F, loop).any(1))
        center, radius, direction = hole_view(V, F, filled, loop, near)
        col = np.tile(np.asarray(SURFACE, np.float64), (len(near), 1))
        col[filled[near]] = fill_color
        kept = ~filled[near]
        pics = {"before": render_faces(V, F[near[kept]], col[kept], direction=direction,
                                       center=center, radius=radius, size=size),
                "after": render_faces(V, F[near], col, direction=direction, center=center,
                                      radius=radius, size=size)}
        imgs = (by_loop.get(h) or {}).get("images", {}).get("fine")
        if imgs:
            pics.update({k: _zoom(v) for k, v in imgs.items()})
        out.append(pics)
    return out


CSS = ("body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:4px 6px;vertical-align:top;font-size:13px}"
       "th{background:#f2f2f2}td:first-child{min-width:17em}img{display:block;width:220px;"
       "height:auto;image-rendering:pixelated}.open{color:#b00}.fig td{border:none;"
       "padding:0 4px}.fig td:first-child{min-width:0;white-space:nowrap}")
COLUMNS = (("before", "before (the input's faces kept)"), ("after", "after (fill marked)"),
           ("fill", "curvature of the coarse fill"), ("input", "shown to the source"),
           ("inpainted", "inpainted"))


def _page(title: str, body: str) -> bytes:
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{CSS}</style></head><body>\n{body}\n</body></html>\n"
            ).encode("utf-8")


def write_mesh_report(folder, row: dict, V, F, report, *, fill_color=None) -> Path:
    """Write one mesh's ``report.html`` and PNGs into ``folder`` (made if missing), each file
    atomically; ``row`` is :func:`srcurvann.api.repair_file`'s summary row, ``(V, F)`` the
    output and ``report`` its :class:`~srcurvann.repair.run.RepairReport` (repaired with
    ``images=True`` for the curvature images). Returns the page's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    color = tuple(fill_color) if fill_color is not None else FILL_COLOR
    pics = hole_pictures(V, F, report.filled_face, report.loops, report.records,
                         fill_color=color)
    rows = []
    for h, (hole, p) in enumerate(zip(report.holes, pics)):
        cells = []
        for key, _ in COLUMNS:
            if key in p:
                name = f"hole{h:04d}_{key}.png"
                write_bytes(folder / name, png_bytes(p[key]))
                cells.append(f"<td><img src='{name}' alt='hole {h} {key}'></td>")
            else:
                cells.append("<td>–</td>")
        st = hole["status"]
        secs = hole.get("seconds")
        figs = (f"<table class='fig'><tr><td>edges</td><td>{hole['edges']}</td></tr>"
                f"<tr><td>diameter</td><td>{hole['diameter']:.4g} "
                f"({hole['diameter_rel']:.3g} of the diagonal)</td></tr>"
                f"<tr><td>status</td><td class='{'open' if st == 'skipped' else ''}'>"
                f"{'left open' if st == 'skipped' else st}</td></tr>"
                f"<tr><td>new vertices</td><td>{hole.get('new_vertices', 0)}</td></tr>"
                f"<tr><td>seconds</td><td>{f'{secs:.3f}' if secs else '–'}</td></tr>"
                f"<tr><td>reason</td><td>{html.escape(str(hole.get('reason') or '–'))}</td></tr>"
                f"</table>")
        rows.append(f"<tr><td><b>hole {h}</b>{figs}</td>{''.join(cells)}</tr>")
    head = "".join(f"<th>{html.escape(t)}</th>" for _, t in COLUMNS)
    sw = "#%02x%02x%02x" % color
    crossed = row.get("crossed", {}).get("faces", 0)
    body = (f"<h1>{html.escape(Path(row['file']).name)}</h1>"
            f"<p>{html.escape(row['file'])} &rarr; {html.escape(row['output'])}<br>"
            f"image source: {html.escape(str(row.get('source', '')))}<br>"
            f"{row['holes_found']} holes: {row['holes_deformed']} deformed, "
            f"{row['holes_filled'] - row['holes_deformed']} with the coarse fill kept, "
            f"{row['holes_skipped']} left open; {row['new_vertices']} new vertices; "
            + (f"{crossed} input faces crossed by fills removed"
               + (f" ({row['crossed']['joined_faces']} cut by joining "
                  f"{row['crossed']['joined_parts']} parts)"
                  if row["crossed"].get("joined_faces") else "") + "; " if crossed else "")
            + f"output {'checked' if row['checked'] == 'ok' else 'NOT ' + row['checked']}; "
            f"{row['seconds']:.2f} s.<br>The fill is "
            f"<span style='background:{sw};padding:0 8px'>&nbsp;</span> {sw}; the input's "
            f"faces are grey, and faces seen from behind red.</p>"
            + "".join(f"<p>note: {html.escape(n)}</p>" for n in row.get("notes", []))
            + f"<table><tr><th>hole</th>{head}</tr>\n" + "\n".join(rows) + "</table>")
    page = folder / "report.html"
    write_bytes(page, _page(Path(row["file"]).name, body))
    return page


def write_index(folder, rows, pages) -> Path:
    """Write ``folder/report.html``: a row per mesh (``rows``: summary rows, ``pages``: each
    mesh's page or None), linking to each page, with the first hole's picture after."""
    folder = Path(folder)
    lines = []
    for row, page in zip(rows, pages):
        ok = row["status"] == "ok"
        link = html.escape(row["file"])
        thumb = "–"
        if page is not None:
            rel = Path(page).relative_to(folder).as_posix()
            link = f"<a href='{html.escape(rel)}'>{link}</a>"
            first = Path(page).parent / "hole0000_after.png"
            if first.is_file():
                thumb = (f"<img src='{html.escape(first.relative_to(folder).as_posix())}' "
                         f"width='128' alt='first hole'>")
        cells = ([row["holes_found"], row["holes_filled"], row["holes_skipped"],
                  row["new_vertices"], row["checked"], f"{row['seconds']:.2f}"]
                 if ok else ["–"] * 6)
        lines.append(f"<tr><td>{link}</td><td class='{'' if ok else 'open'}'>{row['status']}"
                     f"</td>" + "".join(f"<td>{c}</td>" for c in cells)
                     + f"<td>{thumb}</td><td>{html.escape(str(row.get('reason') or ''))}"
                     f"</td></tr>")
    head = "".join(f"<th>{t}</th>" for t in ("mesh", "status", "holes", "closed", "left open",
                                              "new vertices", "output check", "seconds",
                                              "first hole", "reason"))
    body = (f"<h1>srcurvann repair: {len(rows)} meshes</h1><table><tr>{head}</tr>\n"
            + "\n".join(lines) + "</table>")
    page = folder / "report.html"
    write_bytes(page, _page("srcurvann repair", body))
    return page
