"""Reading any common mesh file into arrays, and writing deterministic binary PLY.

Readers: OBJ, PLY, STL and GLB/GLTF through trimesh (polygons fan-triangulated, materials and
textures skipped, vertex order kept), OFF through our own reader, which also takes the binary OFF
variant that trimesh does not. The writer emits binary little-endian PLY with float64 coordinates,
so a normalized mesh round-trips bit for bit and equal arrays give equal bytes; OBJ and OFF are
written as text with 17 significant digits (``%.17g``), which also round-trips every float64
exactly. STL and GLB store float32 coordinates: :func:`save_mesh` writes them, but the repair
refuses them (they would move the original vertices).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import write_bytes

MESH_EXTENSIONS = ("obj", "off", "ply", "stl", "glb", "gltf")


class MeshError(ValueError):
    """A mesh file that cannot be used, with the file and the reason in the message."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")


def _triangulate(polys) -> np.ndarray:
    """Fan-triangulate a list of polygons (each a sequence of vertex ids)."""
    tris = []
    for poly in polys:
        p = np.asarray(poly, dtype=np.int64)
        if len(p) >= 3:
            tris.append(np.stack([np.repeat(p[0], len(p) - 2), p[1:-1], p[2:]], axis=1))
    return np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)


def _read_off_binary(path: Path, data: bytes):
    head = len(b"OFF BINARY\n") if data.startswith(b"OFF BINARY\n") else data.index(b"\n") + 1
    if len(data) < head + 12:
        raise MeshError(path, "binary OFF shorter than its header (truncated?)")
    for endian in ("<", ">"):
        nv, nf, _ = np.frombuffer(data, dtype=endian + "i4", count=3, offset=head)
        if not (0 <= nv < 1 << 28 and 0 <= nf < 1 << 28):
            continue
        vstart = head + 12
        fstart = vstart + 12 * int(nv)
        rest = len(data) - fstart
        if rest < 0 or nf == 0:
            continue
        for stride in (16, 20):  # (count, i, j, k) or with a trailing colour count of 0
            if rest == stride * nf:
                V = np.frombuffer(data, endian + "f4", 3 * int(nv), vstart).reshape(-1, 3)
                rec = np.frombuffer(data, endian + "i4", (stride // 4) * int(nf), fstart)
                rec = rec.reshape(int(nf), stride // 4)
                if not np.all(rec[:, 0] == 3):
                    raise MeshError(path, "binary OFF with non-triangle faces is not supported")
                return V.astype(np.float64), rec[:, 1:4].astype(np.int64), {}, []
    raise MeshError(path, "binary OFF whose sizes do not match the file length (truncated?)")


def _read_off(path: Path):
    data = path.read_bytes()
    first = data.split(b"\n", 1)[0].strip()
    if b"BINARY" in first.upper():
        return _read_off_binary(path, data)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeshError(path, "OFF file is neither ASCII nor a recognised binary OFF") from exc
    lines = [ln.split("#", 1)[0].strip() for ln in text.splitlines()]
    lines = [ln for ln in lines if ln]
    if not lines or not lines[0].upper().endswith("OFF"):
        raise MeshError(path, "missing OFF header")
    head = lines[0][:-3].strip()  # 'COFF', 'NOFF' or counts on the header line
    rest = lines[1:]
    if head and head.upper() not in ("C", "N", "CN", "NC", "ST"):
        rest = [head] + rest
    if not rest:
        raise MeshError(path, "OFF file without counts")
    attrs = {}
    try:
        nv, nf = (int(x) for x in rest[0].split()[:2])
        rows = [ln.split() for ln in rest[1:1 + nv]]
        V = np.array([r[:3] for r in rows], dtype=np.float64).reshape(-1, 3)
        polys = [[int(x) for x in ln.split()[1:1 + int(ln.split()[0])]]
                 for ln in rest[1 + nv:1 + nv + nf]]
        kind = head.upper()
        col = 3
        if "N" in kind and rows and all(len(r) >= 6 for r in rows):
            attrs["normal"] = np.array([r[3:6] for r in rows], dtype=np.float64)
            col = 6
        if "C" in kind and rows and all(len(r) >= col + 3 for r in rows):
            width = min(len(r) for r in rows) - col
            c = np.array([r[col:col + min(width, 4)] for r in rows], dtype=np.float64)
            if c.size and c.max() <= 1.0 and any("." in x for x in rows[0][col:]):
                c = c * 255.0                          # float colors in [0, 1]
            attrs["color"] = np.clip(np.rint(c), 0, 255).astype(np.uint8)
    except (ValueError, IndexError) as exc:
        raise MeshError(path, f"malformed OFF: {exc}") from exc
    if len(V) != nv or len(polys) != nf:
        raise MeshError(path, f"OFF declares {nv} vertices and {nf} faces but holds "
                              f"{len(V)} and {len(polys)} (truncated?)")
    return V, _triangulate(polys), attrs, []


def point_set_reason(n: int) -> str:
    """Why a file of ``n`` points and no faces cannot be repaired, and what to do."""
    return (f"no faces: a point set of {n} points (a point cloud or a scan's range grid); make "
            f"a surface first, e.g. screened Poisson reconstruction (pymeshlab: "
            f"compute_normal_for_point_clouds, then "
            f"generate_surface_reconstruction_screened_poisson)")


def _points_in(path: Path) -> int:
    """How many points a file without faces holds (0 when it is no point set)."""
    import trimesh

    try:
        geom = trimesh.load(str(path), process=False)
    except Exception:  # noqa: BLE001 - only asked to tell a point set from the rest
        return 0
    return len(geom.vertices) if isinstance(geom, trimesh.PointCloud) else 0


_USEMTL = re.compile(rb"(?m)^[ \t]*usemtl\b[^\n]*\n?")


def _obj_without_materials(data: bytes):
    """An OBJ file's bytes without its ``usemtl`` lines, as a file object: trimesh splits a mesh
    by material and concatenates the parts, which reorders and duplicates vertices (materials
    are not read anyway); its groups and everything else stay."""
    import io

    return io.BytesIO(_USEMTL.sub(b"", data))


def _read_obj(path: Path):
    """``(V, F, attrs, notes, texture)`` of an OBJ, its bytes read once: one whose faces
    reference ``vt`` by :func:`srcurvann.mesh.texture.read_obj` (trimesh would split its
    vertices at every seam), any other through trimesh without its materials."""
    from srcurvann.mesh.texture import has_obj_texture, read_obj

    data = path.read_bytes()
    if not has_obj_texture(data):
        return _read_trimesh(path, data)
    try:
        V, F, color, tex = read_obj(path, data)
    except (ValueError, IndexError) as exc:
        raise MeshError(path, f"unreadable: {exc}") from exc
    attrs = {} if color is None else {"color": color}
    return V, F, attrs, list(tex.notes), tex


def _read_trimesh(path: Path, data: bytes | None = None):
    """``(V, F, attrs, notes, texture)`` through trimesh; ``data``: an OBJ's bytes, read."""
    import trimesh

    try:
        if data is not None:
            mesh = trimesh.load(_obj_without_materials(data), file_type="obj", force="mesh",
                                process=False, skip_materials=True)
        elif path.suffix.lower() in (".glb", ".gltf"):   # its texture too (glb_texture)
            mesh = trimesh.load(str(path), force="mesh", process=False)
        elif path.suffix.lower() == ".ply":     # texcoords read per corner: no seam splits
            mesh = trimesh.load(str(path), force="mesh", process=False, skip_materials=True,
                                fix_texture=False)
        else:
            mesh = trimesh.load(str(path), force="mesh", process=False, skip_materials=True)
    except IndexError as exc:   # trimesh indexes vertices with the file's face indices
        raise MeshError(path, "face indices outside the vertex list") from exc
    except Exception as exc:  # trimesh raises many types on bad files
        msg = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else ""
        raise MeshError(path, f"unreadable: {type(exc).__name__}: {msg}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        n = _points_in(path)
        if n:
            raise MeshError(path, point_set_reason(n))
        raise MeshError(path, "no triangle geometry in file (point cloud or empty scene)")
    V, F = np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
    attrs, notes = _trimesh_attributes(mesh, len(V))
    tex = None
    if path.suffix.lower() == ".ply":
        from srcurvann.mesh.texture import attach_ply_images, ply_texture

        try:
            tex = ply_texture(mesh, len(F))
        except ValueError as exc:
            notes.append(f"texture coordinates not read: {exc}")
        if tex is not None:
            with open(path, "rb") as fh:
                attach_ply_images(path, tex, fh.read(65536).split(b"end_header")[0])
            notes += tex.notes
            for k in ("s", "t", "texture_u", "texture_v"):
                attrs.pop(k, None)
    if path.suffix.lower() in (".glb", ".gltf"):
        from srcurvann.mesh.texture import glb_texture

        tex = glb_texture(mesh, F)
    if tex is not None:
        notes = [n for n in notes if not n.startswith("texture coordinates and materials")]
    return V, F, attrs, notes, tex


_PLY_COLOR = (("red", "green", "blue", "alpha"), ("r", "g", "b", "a"),
              ("diffuse_red", "diffuse_green", "diffuse_blue", "diffuse_alpha"))


def _trimesh_attributes(mesh, n: int):
    """Per-vertex attributes trimesh read (PLY properties, vertex colors) and notes on what is
    not carried (textures, face colors)."""
    attrs, notes = {}, []
    raw = (mesh.metadata or {}).get("_ply_raw", {}).get("vertex", {}).get("data")
    if raw is not None and getattr(raw, "dtype", None) is not None and raw.dtype.names \
            and len(raw) == n:
        names = list(raw.dtype.names)
        used = {"x", "y", "z"}
        if {"nx", "ny", "nz"} <= set(names):
            attrs["normal"] = np.stack([raw[k] for k in ("nx", "ny", "nz")], 1)
            used |= {"nx", "ny", "nz"}
        for group in _PLY_COLOR:
            have = [k for k in group if k in names]
            if len(have) >= 3 and have[:3] == list(group[:3]):
                attrs["color"] = np.stack([raw[k] for k in have], 1)
                used |= set(have)
                break
        for k in names:
            if k not in used and raw[k].ndim == 1:
                attrs[k] = np.asarray(raw[k])
    else:
        visual = getattr(mesh, "visual", None)
        kind = getattr(visual, "kind", None)
        if kind == "vertex":
            attrs["color"] = np.asarray(visual.vertex_colors, dtype=np.uint8)
        elif kind == "face":
            notes.append("face colors are not carried over (only per-vertex attributes are)")
    visual = getattr(mesh, "visual", None)
    if getattr(visual, "kind", None) == "texture":
        notes.append("texture coordinates and materials are not read: the repair writes the "
                     "geometry (and any per-vertex colors), not the texture")
    return attrs, notes


@dataclass
class MeshData:
    """A mesh file's geometry and its per-vertex attributes.

    ``attributes`` maps a name to an ``(n,)`` or ``(n,k)`` array with the file's dtype:
    ``color`` ((n,3) or (n,4), usually uint8: PLY red/green/blue/alpha, OBJ ``v x y z r g b``,
    COFF), ``normal`` ((n,3): PLY nx/ny/nz, NOFF) and any other PLY vertex property by its name
    (``quality``, ``confidence``, ...). ``notes`` says what the file holds that is not read
    (face colors, missing images). ``texture``: the per-corner texture coordinates and
    materials of a textured OBJ or PLY (:class:`srcurvann.mesh.texture.Texture`), or None."""

    V: np.ndarray
    F: np.ndarray
    attributes: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    texture: object = None


def load_mesh(path):
    """Read a mesh file into arrays (geometry only; :func:`load_mesh_data` also reads the
    per-vertex attributes).

    Parameters
    ----------
    path : path-like
        An OBJ, OFF, PLY, STL, GLB or GLTF file.

    Returns
    -------
    V : (n,3) float64 array
    F : (m,3) int64 array
        Polygons are fan-triangulated; the vertex order of the file is kept.

    Raises
    ------
    MeshError
        When the file is missing, empty, unreadable, or holds no faces, or face indices point
        outside the vertex list.
    """
    d = load_mesh_data(path)
    return d.V, d.F


def load_mesh_data(path) -> MeshData:
    """Read a mesh file with its per-vertex attributes (:class:`MeshData`); the same checks
    and errors as :func:`load_mesh`."""
    path = Path(path)
    if path.is_dir():
        raise MeshError(path, "is a directory, not a mesh file")
    if not path.is_file():
        raise MeshError(path, "no such file")
    if path.stat().st_size == 0:
        raise MeshError(path, "empty file")
    ext = path.suffix.lower().lstrip(".")
    if ext not in MESH_EXTENSIONS:
        raise MeshError(path, f"unsupported extension '.{ext}'")
    try:
        if ext == "obj":
            V, F, attrs, notes, tex = _read_obj(path)
        elif ext == "off":
            V, F, attrs, notes, tex = (*_read_off(path), None)
        else:
            V, F, attrs, notes, tex = _read_trimesh(path)
    except OSError as exc:
        raise MeshError(path, f"cannot read: {exc.strerror or exc}") from exc
    V = np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int64).reshape(-1, 3)
    if len(V) == 0:
        raise MeshError(path, "no faces")
    if len(F) == 0:
        raise MeshError(path, point_set_reason(len(V)))
    if F.min() < 0 or F.max() >= len(V):
        raise MeshError(path, "face indices outside the vertex list")
    attrs = {k: np.ascontiguousarray(a) for k, a in attrs.items() if len(a) == len(V)}
    return MeshData(V, F, attrs, list(notes), tex)


_PLY_TYPES = {"u1": "uchar", "i1": "char", "u2": "ushort", "i2": "short", "u4": "uint",
              "i4": "int", "f4": "float", "f8": "double"}


def _ply_columns(attributes: dict, n: int):
    """``[(property name, little-endian dtype, (n,) values)]`` of the attributes, in order:
    ``normal`` as nx/ny/nz, ``color`` as red/green/blue[/alpha], vectors as NAME_0.., others as
    stored (int64 and bool narrowed to int32 and uchar, other types to double)."""
    cols = []
    for name, a in (attributes or {}).items():
        a = np.asarray(a)
        if len(a) != n:
            raise ValueError(f"attribute '{name}' has {len(a)} rows for {n} vertices")
        a2 = a.reshape(n, -1)
        if name == "normal":
            names = ["nx", "ny", "nz"][: a2.shape[1]]
        elif name == "color":
            names = ["red", "green", "blue", "alpha"][: a2.shape[1]]
        elif a.ndim == 1:
            names = [name]
        else:
            names = [f"{name}_{j}" for j in range(a2.shape[1])]
        if a2.dtype == np.bool_:
            a2 = a2.astype(np.uint8)
        elif a2.dtype.kind in "iu" and a2.dtype.itemsize == 8:
            a2 = a2.astype(np.int32) if np.abs(a2).max(initial=0) < 2 ** 31 else \
                a2.astype(np.float64)
        key = a2.dtype.str.lstrip("<>|=")
        if key not in _PLY_TYPES:
            a2, key = a2.astype(np.float64), "f8"
        for j, nm in enumerate(names):
            cols.append((nm, "<" + key, a2[:, j]))
    return cols


def ply_bytes(V, F, attributes=None, face_attributes=None, *, texcoord=None,
              comments=()) -> bytes:
    """Binary little-endian PLY with float64 vertices, the per-vertex ``attributes``
    (:class:`MeshData`) as further vertex properties, int32 triangle lists, ``texcoord``
    ((m,6) per-face corner UVs, MeshLab's list: float where every value is a float32, else
    double), and the per-face ``face_attributes`` (name -> (m,) or (m, k) array, as
    :func:`_ply_columns` names them) after each face's list; ``comments`` as header comments
    (``TextureFile NAME``)."""
    V = np.ascontiguousarray(V, dtype="<f8").reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    cols = _ply_columns(attributes, len(V))
    fcols = _ply_columns(face_attributes, len(F))
    props = "".join(f"property {_PLY_TYPES[dt[1:]]} {nm}\n" for nm, dt, _ in cols)
    tc_type = None
    if texcoord is not None:
        texcoord = np.asarray(texcoord, np.float64).reshape(len(F), 6)
        tc_type = "<f4" if np.array_equal(texcoord.astype(np.float32), texcoord) else "<f8"
        props_tc = f"property list uchar {_PLY_TYPES[tc_type[1:]]} texcoord\n"
    else:
        props_tc = ""
    fprops = props_tc + "".join(f"property {_PLY_TYPES[dt[1:]]} {nm}\n" for nm, dt, _ in fcols)
    head_comments = "".join(f"comment {c}\n" for c in comments)
    header = (
        f"ply\nformat binary_little_endian 1.0\n{head_comments}"
        f"element vertex {len(V)}\nproperty double x\nproperty double y\nproperty double z\n"
        f"{props}element face {len(F)}\nproperty list uchar int vertex_indices\n{fprops}"
        "end_header\n"
    ).encode("ascii")
    if cols:
        verts = np.zeros(len(V), dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
                         + [(nm, dt) for nm, dt, _ in cols])
        verts["x"], verts["y"], verts["z"] = V[:, 0], V[:, 1], V[:, 2]
        for nm, _, col in cols:
            verts[nm] = col
        vbytes = verts.tobytes()
    else:
        vbytes = V.tobytes()
    tc = [("tn", "u1"), ("tc", tc_type, (6,))] if tc_type else []
    faces = np.zeros(len(F), dtype=[("n", "u1"), ("idx", "<i4", (3,))] + tc
                     + [(nm, dt) for nm, dt, _ in fcols])
    faces["n"] = 3
    faces["idx"] = F
    if tc_type:
        faces["tn"] = 6
        faces["tc"] = texcoord
    for nm, _, col in fcols:
        faces[nm] = col
    return header + vbytes + faces.tobytes()


def save_ply(path, V, F, attributes=None, face_attributes=None, **kw) -> None:
    """Write ``(V, F)`` (and per-vertex ``attributes``, per-face ``face_attributes``, the
    keywords of :func:`ply_bytes`) to ``path`` as binary PLY, atomically."""
    write_bytes(path, ply_bytes(V, F, attributes, face_attributes, **kw))


FILL_GROUP = "srcurvann_fill"          # the OBJ group and material of a repair's new faces
SCAN_GROUP = "srcurvann_input"         # ... and of the input's faces
FILL_COLOR = (255, 0, 255)             # the fill's marker color unless the user gives one


def mtl_bytes(fill_color=FILL_COLOR) -> bytes:
    """The MTL file of :func:`text_bytes`'s OBJ groups: a neutral grey for the input's faces
    and ``fill_color`` (RGB 0..255) for the fill's, so that any viewer shows what was made."""
    kd = " ".join(f"{c / 255.0:.6g}" for c in fill_color)
    return (f"# srcurvann: the repair's faces ({FILL_GROUP}) and the input's ({SCAN_GROUP})\n"
            f"newmtl {SCAN_GROUP}\nKd 0.8 0.8 0.8\nKa 0 0 0\nKs 0 0 0\nillum 1\n\n"
            f"newmtl {FILL_GROUP}\nKd {kd}\nKa 0 0 0\nKs 0 0 0\nillum 1\n").encode("ascii")


def text_bytes(V, F, fmt: str, color=None, filled=None, mtllib: str | None = None) -> bytes:
    """OBJ or OFF text with round-trip (17 significant digit) coordinates; ``color`` ((n,3|4)
    uint8) becomes OBJ's ``v x y z r g b`` (floats in [0, 1], which read back to the same
    bytes) or a COFF file (``x y z r g b a``, integers). ``filled`` ((m,) bool, OBJ only) puts
    the faces in the groups and materials :data:`SCAN_GROUP` and :data:`FILL_GROUP` (face order
    kept: a group line wherever the mark changes), with ``mtllib`` naming the MTL file."""
    import io

    from srcurvann.mesh.texture import write_obj_vertices, write_rows

    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    buf = io.StringIO()
    if fmt == "obj":
        buf.write("# srcurvann\n")
        if mtllib and filled is not None:
            buf.write(f"mtllib {mtllib}\n")
        write_obj_vertices(buf, V, color)
        if filled is None:
            write_rows(buf, "f %d %d %d\n", F + 1)
        else:
            mark = np.asarray(filled, bool)
            cuts = np.flatnonzero(np.diff(mark.astype(np.int8))) + 1
            for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(F)]):
                name = FILL_GROUP if mark[a] else SCAN_GROUP
                buf.write(f"g {name}\nusemtl {name}\n")
                write_rows(buf, "f %d %d %d\n", F[a:b] + 1)
    else:
        if color is not None:
            c = np.asarray(color, np.int64)
            c = np.c_[c[:, :3], c[:, 3] if c.shape[1] > 3 else np.full(len(c), 255)]
            buf.write(f"COFF\n{len(V)} {len(F)} 0\n")
            for row, ci in zip(V.tolist(), c.tolist()):
                buf.write("%.17g %.17g %.17g %d %d %d %d\n" % (*row, *ci))
        else:
            buf.write(f"OFF\n{len(V)} {len(F)} 0\n")
            write_rows(buf, "%.17g %.17g %.17g\n", V)
        write_rows(buf, "%d %d %d %d\n", np.c_[np.full(len(F), 3), F])
    return buf.getvalue().encode("ascii")


def save_mesh(path, V, F, attributes=None, *, filled=None, new=None, fill_color=None,
              texture=None) -> list:
    """Write ``(V, F)`` in the format of ``path``'s extension, atomically.

    PLY uses :func:`ply_bytes` (every attribute), OBJ and OFF :func:`text_bytes` (vertex
    colors only; all coordinates exact); other formats go through trimesh (STL, GLB: float32,
    no attributes). ``filled`` ((m,) bool) marks a repair's faces: PLY's per-face ``filled``
    property, OBJ's groups and materials in an MTL file beside it (``NAME.mtl``, the fill in
    ``fill_color`` or :data:`FILL_COLOR`); ``new`` ((n,) bool) its vertices, PLY's per-vertex
    ``new`` property (OBJ's groups already tell them). ``texture``
    (:class:`srcurvann.mesh.texture.Texture`) goes with it: OBJ ``vt`` corners, ``usemtl`` and
    the materials' MTL, PLY ``texcoord`` lists with ``texnumber``; its images are written
    beside, named ``STEM_IMAGE`` (:func:`srcurvann.mesh.texture.image_names`).

    Returns
    -------
    notes : list of str, the attributes the format could not hold.
    """
    path = Path(path)
    ext = path.suffix.lower()
    attributes = dict(attributes or {})
    if texture is not None and ext in (".ply", ".obj"):
        return _save_textured(path, V, F, attributes, texture, filled=filled, new=new)
    if ext == ".glb":
        from srcurvann.mesh.texture import glb_bytes

        write_bytes(path, glb_bytes(V, F, texture, filled=filled))
        return [f".glb keeps no per-vertex {', '.join(sorted(attributes))}"] if attributes else []
    if ext == ".ply":
        if new is not None:
            attributes["new"] = np.asarray(new, bool)
        save_ply(path, V, F, attributes,
                 None if filled is None else {"filled": np.asarray(filled, bool)})
        return []
    color = attributes.pop("color", None) if ext in (".obj", ".off") else None
    dropped = sorted(attributes) + (["alpha"] if ext == ".obj" and color is not None
                                    and np.asarray(color).shape[1] > 3 else [])
    notes = [f"{path.suffix} keeps no per-vertex {', '.join(dropped)}: write PLY to keep them"] \
        if dropped else []
    if texture is not None:
        notes.append(f"{path.suffix} keeps no texture: write OBJ or PLY to keep it")
    if filled is not None and ext not in (".obj",):
        notes.append(f"{path.suffix} keeps no mark of the filled faces: write PLY or OBJ to "
                     f"keep it")
    if ext == ".obj":
        mtl = path.with_suffix(".mtl") if filled is not None else None
        if mtl is not None:
            write_bytes(mtl, mtl_bytes(fill_color or FILL_COLOR))
        write_bytes(path, text_bytes(V, F, "obj", color=color, filled=filled,
                                     mtllib=mtl.name if mtl is not None else None))
        return notes
    if ext == ".off":
        write_bytes(path, text_bytes(V, F, "off", color=color))
        return notes
    import trimesh

    data = trimesh.Trimesh(V, F, process=False).export(file_type=ext.lstrip("."))
    write_bytes(path, data if isinstance(data, bytes) else data.encode("utf-8"))
    return notes


def _save_textured(path: Path, V, F, attributes: dict, tex, *, filled=None, new=None) -> list:
    """:func:`save_mesh` of a textured mesh as OBJ (with its MTL) or PLY, images beside."""
    from srcurvann.mesh.texture import image_names, mtl_text, obj_text

    names = image_names(path.stem, tex.materials)
    for (i, key), name in names.items():
        write_bytes(path.parent / name, tex.materials[i].images[key][1])
    notes = []
    if path.suffix.lower() == ".obj":
        color = attributes.pop("color", None)
        if attributes:
            notes.append(f".obj keeps no per-vertex {', '.join(sorted(attributes))}: write PLY "
                         f"to keep them")
        mtl = path.with_suffix(".mtl")
        write_bytes(mtl, mtl_text(tex.materials, names).encode("utf-8"))
        groups = None if filled is None else np.where(np.asarray(filled, bool), FILL_GROUP,
                                                      SCAN_GROUP)
        write_bytes(path, obj_text(V, F, tex, mtllib=mtl.name, groups=groups,
                                   color=color).encode("utf-8"))
        return notes
    if new is not None:
        attributes["new"] = np.asarray(new, bool)
    fuv = np.asarray(tex.fuv, np.int64)
    tc = np.where((fuv >= 0)[..., None], tex.uv[np.maximum(fuv, 0)], 0.0).reshape(len(F), 6)
    files = [names.get((i, "map_Kd")) for i in range(len(tex.materials))]
    fattr = {} if filled is None else {"filled": np.asarray(filled, bool)}
    comments = []
    if any(files):
        used = [f for f in files if f]
        comments = [f"TextureFile {f}" for f in used]
        number = {i: used.index(f) for i, f in enumerate(files) if f}
        if len(used) > 1:
            lut = np.array([number.get(i, 0) for i in range(len(files))], np.int32)
            fattr["texnumber"] = lut[np.maximum(np.asarray(tex.material, np.int64), 0)]
    save_ply(path, V, F, attributes, fattr or None, texcoord=tc, comments=comments)
    return notes
