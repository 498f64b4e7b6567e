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


def read_obj(path: Path, data: bytes):
    """A textured OBJ (faces referencing ``vt``): ``(V (n,3), F (m,3), colors (n,3) uint8 or
    None, Texture)``, polygons fan-triangulated (``(0, i, i + 1)``) with their corners, negative
    (relative) indices resolved. Raises ``ValueError`` naming what is wrong."""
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
    V = np.asarray(V, np.float64).reshape(-1, 3)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    uv = np.asarray(uv, np.float64).reshape(-1, 2)
    fuv = np.asarray(fuv, np.int64).reshape(-1, 3)
    if (fuv >= len(uv)).any() or (fuv < -1).any():
        raise ValueError("texture coordinate indices outside the vt list")
    color = None
    if cols and len(cols) == len(V):
        color = np.clip(np.rint(np.asarray(cols) * 255.0), 0, 255).astype(np.uint8)
    return V, F, color, Texture(uv, fuv, np.asarray(fmat, np.int64), materials, notes)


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


def obj_text(V, F, tex: Texture, *, mtllib: str, groups=None, color=None) -> str:
    """OBJ text of ``(V, F)`` with the texture's ``vt`` (round-trip digits) and corners, a
    ``usemtl`` wherever the material changes, and ``groups`` ``(m,)`` of group names (a ``g``
    wherever it changes), face order kept."""
    import io

    V = np.asarray(V, np.float64).reshape(-1, 3)
    F = np.asarray(F, np.int64).reshape(-1, 3)
    buf = io.StringIO()
    buf.write(f"# srcurvann\nmtllib {mtllib}\n")
    if color is not None:
        np.savetxt(buf, np.c_[V, np.asarray(color, np.float64)[:, :3] / 255.0],
                   fmt="v %.17g %.17g %.17g %.17g %.17g %.17g")
    else:
        np.savetxt(buf, V, fmt="v %.17g %.17g %.17g")
    np.savetxt(buf, tex.uv, fmt="vt %.17g %.17g")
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
            np.savetxt(buf, rows, fmt="f %d/%d %d/%d %d/%d")
        else:
            np.savetxt(buf, F[a:b] + 1, fmt="f %d %d %d")
    return buf.getvalue()
