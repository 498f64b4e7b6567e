"""Texture coordinates and materials of a mesh file, read and written per face corner.

A :class:`Texture` holds what a textured scan carries beside its geometry: texture coordinates
``uv`` ``(k,2)``, each face corner's index into them ``fuv`` ``(m,3)`` (a vertex on a seam has
several), each face's material ``material`` ``(m,)`` (an index into ``materials``, -1 none), and
the materials themselves (:class:`Material`: the MTL statements verbatim and the image files
they name, as bytes). The geometry is untouched: vertices stay the file's ``v`` list, so a
repair's vertex identity is the file's.

Readers: OBJ (``vt``, ``f v/vt/vn``, ``mtllib``, ``usemtl``; polygons fan-triangulated as the
geometry is) by :func:`read_obj_texture`; PLY face lists ``texcoord`` (and vertex ``s``/``t``
or ``texture_u``/``texture_v``) by :func:`ply_texture` from what trimesh parsed. Writers:
:func:`obj_text` (``vt`` with every coordinate's bits, ``usemtl`` runs, groups) with
:func:`mtl_text`, and PLY's ``texcoord`` lists through :func:`srcurvann.mesh.io.ply_bytes`.
Images are copied beside the output, named after it, so that meshes repaired into one folder
keep their textures apart.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAP_KEYS = ("map_Kd", "map_Ka", "map_Ks", "map_Bump", "map_bump", "bump", "map_d", "norm",
            "map_Ns", "disp", "map_Pr", "map_Pm")


@dataclass
class Material:
    """One material: its name, its MTL statements other than ``newmtl`` (in order), and the
    image files those statements name (statement key -> ``(path as written, bytes or None)``)."""
    name: str
    statements: list = field(default_factory=list)
    images: dict = field(default_factory=dict)

    @property
    def diffuse(self):
        """The diffuse image's bytes (``map_Kd``), or None."""
        return self.images.get("map_Kd", (None, None))[1]


@dataclass
class Texture:
    """Per-corner texture coordinates and per-face materials (module notes)."""
    uv: np.ndarray                 # (k,2) float64
    fuv: np.ndarray                # (m,3) int64, -1 where a corner has none
    material: np.ndarray           # (m,) int64, -1 for none
    materials: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def parse_mtl(path: Path) -> list:
    """The materials of an MTL file, each image read (None with a note where it is missing)."""
    mats, cur = [], None
    text = path.read_text(errors="replace")
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        key = line.split(None, 1)[0]
        if key == "newmtl":
            cur = Material(line.split(None, 1)[1].strip() if " " in line else "")
            mats.append(cur)
            continue
        if cur is None:
            continue
        cur.statements.append(line)
        if key in MAP_KEYS:
            name = line.split()[-1]                       # options (-s, -o, ...) come first
            img = (path.parent / name)
            cur.images[key] = (name, img.read_bytes() if img.is_file() else None)
    return mats


_FACE = re.compile(rb"^[ \t]*f[ \t]", re.M)


def has_obj_texture(data: bytes) -> bool:
    """Whether an OBJ's faces reference texture coordinates (``f a/b ...``)."""
    m = _FACE.search(data)
    if m is None:
        return False
    line = data[m.start():data.find(b"\n", m.start())]
    return b"/" in line and not re.search(rb"\s\d+//", line)


_V = re.compile(rb"(?m)^[ \t]*v[ \t]+([^\n]*)")
_VT = re.compile(rb"(?m)^[ \t]*vt[ \t]+([^\n]*)")
_F_OR_MTL = re.compile(rb"(?m)^[ \t]*(f|usemtl|mtllib)[ \t]+([^\n]*)")


def _numbers(lines, dtype=np.float64):
    """The rows of whitespace-separated numbers in ``lines`` as ``(n, k)`` when every line has
    ``k`` of them, else None."""
    if not lines:
        return np.zeros((0, 0), dtype)
    k = len(lines[0].split())
    vals = np.array(b" ".join(lines).split(), dtype=dtype)
    if len(vals) != k * len(lines) or any(len(ln.split()) != k for ln in lines[:: max(1, len(lines) // 64)]):
        return None
    return vals.reshape(len(lines), k)


def read_obj(path: Path, data: bytes):
    """A textured OBJ (faces referencing ``vt``): ``(V (n,3), F (m,3), colors (n,3) uint8 or
    None, Texture)``, polygons fan-triangulated (``(0, i, i + 1)``) with their corners, negative
    (relative) indices resolved. Raises ``ValueError`` naming what is wrong.

    The common file (triangles written ``a/b`` or ``a/b/c`` throughout, positive indices) is
    parsed in numpy at a few seconds per million faces; any other takes the line-by-line
    reader, :func:`_read_obj_lines`."""
    fast = _read_obj_fast(data)
    if fast is None:
        return _read_obj_lines(path, data)
    V, color, uv, F, fuv, fmat, names, libs = fast
    return V, F, color, _texture(path, uv, fuv, fmat, names, libs)


def _read_obj_fast(data: bytes):
    vrows = _numbers(_V.findall(data))
    uvrows = _numbers(_VT.findall(data))
    if vrows is None or uvrows is None or vrows.shape[1] not in (3, 4, 6, 7) \
            or uvrows.shape[1] not in (2, 3):
        return None
    items = _F_OR_MTL.findall(data)
    kinds = np.array([k == b"f" for k, _ in items], bool)
    flines = [r for k, r in items if k == b"f"]
    if not flines:
        return None
    first = flines[0].split()
    per = first[0].count(b"/") + 1
    if len(first) != 3 or per not in (2, 3) or b"//" in flines[0] or b"-" in b"".join(flines[:64]):
        return None
    ints = np.array(b" ".join(flines).replace(b"/", b" ").split(), np.int64)
    if len(ints) != 3 * per * len(flines) or (ints <= 0).any():
        return None
    ints = ints.reshape(len(flines), 3, per) - 1
    names, libs, fmat, cur = {}, [], np.full(len(flines), -1, np.int64), -1
    mtl_at = np.flatnonzero(~kinds)
    f_index = np.cumsum(kinds) - 1                       # each item's face count so far - 1
    for i in mtl_at:
        k, rest = items[i]
        if k == b"usemtl":
            cur = names.setdefault(rest.decode("utf-8", "replace").strip(), len(names))
            fmat[f_index[i] + 1:] = cur
        else:
            libs += rest.decode("utf-8", "replace").split()
    V = vrows[:, :3].copy()
    color = None
    if vrows.shape[1] >= 6:
        color = np.clip(np.rint(vrows[:, 3:6] * 255.0), 0, 255).astype(np.uint8)
    return (V, color, uvrows[:, :2].copy(), ints[:, :, 0], ints[:, :, 1], fmat, names, libs)


def _texture(path, uv, fuv, fmat, names, libs):
    """The :class:`Texture` of parsed OBJ arrays, its material libraries read."""
    notes = []
    mats_by_name = {}
    for lib in libs:
        p = path.parent / lib
        if p.is_file():
            for m in parse_mtl(p):
                mats_by_name.setdefault(m.name, m)
        else:
            notes.append(f"material library {lib} not found beside {path.name}")
    materials = [mats_by_name.get(name, Material(name))
                 for name, _ in sorted(names.items(), key=lambda kv: kv[1])]
    for m in materials:
        for key, (img, content) in m.images.items():
            if content is None:
                notes.append(f"material {m.name}: {key} image {img} not found")
    uv = np.asarray(uv, np.float64).reshape(-1, 2)
    fuv = np.asarray(fuv, np.int64).reshape(-1, 3)
    if (fuv >= len(uv)).any() or (fuv < -1).any():
        raise ValueError("texture coordinate indices outside the vt list")
    return Texture(uv, fuv, np.asarray(fmat, np.int64), materials, notes)


def _read_obj_lines(path: Path, data: bytes):
    """:func:`read_obj` line by line: polygons, relative indices, mixed corner forms."""
    V, cols, uv, F, fuv, fmat, names, libs = [], [], [], [], [], [], {}, []
    cur = -1
    for raw in data.decode("utf-8", "replace").splitlines():
        s = raw.strip()
        if not s or s[0] == "#":
            continue
        head, _, rest = s.partition(" ")
        if head == "v":
            w = rest.split()
            V.append((float(w[0]), float(w[1]), float(w[2])))
            if len(w) >= 6:
                cols.append((float(w[3]), float(w[4]), float(w[5])))
        elif head == "vt":
            w = rest.split()
            uv.append((float(w[0]), float(w[1]) if len(w) > 1 else 0.0))
        elif head == "f":
            vs, ts = [], []
            for tok in rest.split():
                parts = tok.split("/")
                k = int(parts[0])
                vs.append(k - 1 if k > 0 else len(V) + k)
                if len(parts) > 1 and parts[1]:
                    k = int(parts[1])
                    ts.append(k - 1 if k > 0 else len(uv) + k)
                else:
                    ts.append(-1)
            for i in range(1, len(vs) - 1):
                F.append((vs[0], vs[i], vs[i + 1]))
                fuv.append((ts[0], ts[i], ts[i + 1]))
                fmat.append(cur)
        elif head == "usemtl":
            cur = names.setdefault(rest.strip(), len(names))
        elif head == "mtllib":
            libs += rest.split()
    V = np.asarray(V, np.float64).reshape(-1, 3)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    color = None
    if cols and len(cols) == len(V):
        color = np.clip(np.rint(np.asarray(cols) * 255.0), 0, 255).astype(np.uint8)
    return V, F, color, _texture(path, uv, fuv, fmat, names, libs)


def ply_texture(mesh, n_faces: int):
    """The :class:`Texture` of a PLY trimesh parsed: face ``texcoord`` lists (6 values per
    triangle), else vertex ``s``/``t`` (or ``texture_u``/``texture_v``, ``u``/``v``); its image
    from a ``comment TextureFile NAME`` header line (read by :func:`attach_ply_images`)."""
    raw = (mesh.metadata or {}).get("_ply_raw", {})
    face = raw.get("face", {}).get("data")
    if face is not None and getattr(face, "dtype", None) is not None and face.dtype.names \
            and "texcoord" in face.dtype.names and len(face) == n_faces:
        tc = face["texcoord"]
        tc = np.asarray(tc["f1"] if tc.dtype.names else tc, np.float64).reshape(n_faces, -1)
        if tc.shape[1] != 6:
            raise ValueError(f"texcoord lists of {tc.shape[1]} values (triangles need 6)")
        uv = tc.reshape(-1, 2)
        fuv = np.arange(len(uv), dtype=np.int64).reshape(-1, 3)
        return Texture(uv, fuv, np.zeros(n_faces, np.int64), [Material("material_0")])
    vert = raw.get("vertex", {}).get("data")
    if vert is not None and getattr(vert, "dtype", None) is not None and vert.dtype.names:
        for a, b in (("s", "t"), ("texture_u", "texture_v"), ("u", "v")):
            if a in vert.dtype.names and b in vert.dtype.names:
                uv = np.stack([vert[a], vert[b]], 1).astype(np.float64)
                fuv = np.asarray(mesh.faces, np.int64)
                return Texture(uv, fuv, np.zeros(n_faces, np.int64), [Material("material_0")])
    return None


def attach_ply_images(path: Path, tex: Texture, header: bytes) -> None:
    """Read the image a PLY header names (``comment TextureFile NAME``) into the texture's
    material."""
    m = re.search(rb"comment\s+TextureFile\s+(\S+)", header)
    if m is None:
        return
    name = m.group(1).decode("utf-8", "replace")
    img = path.parent / name
    mat = tex.materials[0]
    mat.statements = [f"map_Kd {name}"]
    mat.images["map_Kd"] = (name, img.read_bytes() if img.is_file() else None)
    if not img.is_file():
        tex.notes.append(f"texture image {name} not found beside {path.name}")


def image_names(stem: str, materials) -> dict:
    """``{(material index, key): file name}`` for the images copied beside an output called
    ``stem``: ``STEM_NAME`` (``STEM_NAME-2`` where two differ by folder only)."""
    out, used = {}, {}
    for i, m in enumerate(materials):
        for key, (img, content) in m.images.items():
            if content is None:
                continue
            base = f"{stem}_{os.path.basename(img)}"
            if used.get(base, content) != content:
                root, ext = os.path.splitext(base)
                k = 2
                while f"{root}-{k}{ext}" in used:
                    k += 1
                base = f"{root}-{k}{ext}"
            used[base] = content
            out[(i, key)] = base
    return out


def mtl_text(materials, names: dict) -> str:
    """An MTL file of ``materials`` with the image paths replaced by ``names``
    (:func:`image_names`)."""
    lines = ["# srcurvann"]
    for i, m in enumerate(materials):
        lines.append(f"newmtl {m.name}")
        for st in m.statements:
            key = st.split(None, 1)[0]
            if (i, key) in names:
                toks = st.split()
                st = " ".join(toks[:-1] + [names[(i, key)]])
            lines.append(st)
        lines.append("")
    return "\n".join(lines) + "\n"


def write_rows(buf, fmt: str, rows, chunk: int = 65536) -> None:
    """``rows`` ``(n, k)`` written with the one-row format ``fmt`` (with its newline), a
    chunk of rows per formatting call: numpy's savetxt formats row by row, several times
    slower on scan-sized files."""
    rows = np.asarray(rows)
    for a in range(0, len(rows), chunk):
        part = rows[a:a + chunk]
        buf.write((fmt * len(part)) % tuple(part.ravel().tolist()))


def write_obj_vertices(buf, V, color=None) -> None:
    """OBJ ``v`` lines with round-trip (17 significant digit) coordinates; ``color`` ((n,3|4)
    uint8) as ``v x y z r g b`` in [0, 1], which reads back to the same bytes."""
    if color is not None:
        write_rows(buf, "v %.17g %.17g %.17g %.17g %.17g %.17g\n",
                   np.c_[V, np.asarray(color, np.float64)[:, :3] / 255.0])
    else:
        write_rows(buf, "v %.17g %.17g %.17g\n", V)


def obj_text(V, F, tex: Texture, *, mtllib: str, groups=None, color=None) -> str:
    """OBJ text of ``(V, F)`` with the texture's ``vt`` (round-trip digits) and corners, a
    ``usemtl`` wherever the material changes, and ``groups`` ``(m,)`` of group names (a ``g``
    wherever it changes), face order kept."""
    import io

    V = np.asarray(V, np.float64).reshape(-1, 3)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    buf = io.StringIO()
    buf.write(f"# srcurvann\nmtllib {mtllib}\n")
    write_obj_vertices(buf, V, color)
    write_rows(buf, "vt %.17g %.17g\n", tex.uv)
    mat = np.asarray(tex.material, np.int64)
    grp = np.asarray(groups, str) if groups is not None else np.full(len(F), "")
    has = (tex.fuv >= 0).all(1)
    key = np.char.add(np.char.add(mat.astype(str), has.astype(str)), grp)
    cuts = np.flatnonzero(key[1:] != key[:-1]) + 1
    last_g, last_m = None, None
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(F)]):
        if groups is not None and grp[a] != last_g:
            buf.write(f"g {grp[a]}\n")
            last_g = grp[a]
        if mat[a] != last_m and mat[a] >= 0:
            buf.write(f"usemtl {tex.materials[mat[a]].name}\n")
            last_m = mat[a]
        if has[a]:
            rows = np.c_[F[a:b] + 1, tex.fuv[a:b] + 1][:, [0, 3, 1, 4, 2, 5]]
            write_rows(buf, "f %d/%d %d/%d %d/%d\n", rows)
        else:
            write_rows(buf, "f %d %d %d\n", F[a:b] + 1)
    return buf.getvalue()


def glb_texture(mesh, F):
    """The :class:`Texture` of a GLB trimesh loaded: its per-vertex ``TEXCOORD_0`` as corners
    (``fuv = F``: glTF splits vertices at seams, which the cleaning welds) and its base colour
    image (PNG bytes; trimesh decodes it with Pillow, so without Pillow there is none)."""
    visual = getattr(mesh, "visual", None)
    uv = getattr(visual, "uv", None)
    if getattr(visual, "kind", None) != "texture" or uv is None or len(uv) != len(mesh.vertices):
        return None
    mat = getattr(visual, "material", None)
    img = getattr(mat, "baseColorTexture", None) or getattr(mat, "image", None)
    images = {}
    if img is not None:
        import io

        buf = io.BytesIO()
        img.save(buf, format="PNG")
        images["map_Kd"] = ("texture.png", buf.getvalue())
    name = getattr(mat, "name", None) or "material_0"
    return Texture(np.asarray(uv, np.float64), np.asarray(F, np.int64).copy(),
                   np.zeros(len(F), np.int64),
                   [Material(name, ["Kd 1 1 1"] + (["map_Kd texture.png"] if images else []),
                             images)])


def glb_bytes(V, F, tex=None, *, filled=None) -> bytes:
    """A GLB of ``(V, F)``: float32 positions (exact for a GLB input's originals), with the
    texture's corners split into per-vertex UVs (a vertex per distinct (vertex, UV) pair) and
    each material's image embedded, one primitive per material and per mark (the fill's named
    ``srcurvann_fill``, the input's ``srcurvann_input``)."""
    import trimesh

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    mark = np.zeros(len(F), bool) if filled is None else np.asarray(filled, bool)
    scene = trimesh.Scene()
    mats = np.zeros(len(F), np.int64) if tex is None else np.asarray(tex.material, np.int64)
    for m in np.unique(mats):
        for is_fill in (False, True):
            sel = np.flatnonzero((mats == m) & (mark == is_fill))
            if not len(sel):
                continue
            name = f"{'srcurvann_fill' if is_fill else 'srcurvann_input'}_{max(int(m), 0)}"
            if tex is None:
                used, Fl = np.unique(F[sel], return_inverse=True)
                g = trimesh.Trimesh(V[used], Fl.reshape(-1, 3), process=False)
            else:
                corner = np.stack([F[sel], np.maximum(tex.fuv[sel], 0)], -1).reshape(-1, 2)
                pairs, inv = np.unique(corner, axis=0, return_inverse=True)
                g = trimesh.Trimesh(V[pairs[:, 0]], inv.reshape(-1, 3), process=False)
                material = tex.materials[m] if 0 <= m < len(tex.materials) else None
                image = None
                if material is not None and material.diffuse:
                    import io

                    from PIL import Image

                    image = Image.open(io.BytesIO(material.diffuse))
                g.visual = trimesh.visual.TextureVisuals(
                    uv=tex.uv[pairs[:, 1]],
                    material=trimesh.visual.material.PBRMaterial(baseColorTexture=image))
            scene.add_geometry(g, geom_name=name, node_name=name)
    out = scene.export(file_type="glb")
    return out if isinstance(out, bytes) else out.encode()
