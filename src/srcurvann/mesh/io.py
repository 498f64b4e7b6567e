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
                return V.astype(np.float64), rec[:, 1:4].astype(np.int64)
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
    try:
        nv, nf = (int(x) for x in rest[0].split()[:2])
        V = np.array([ln.split()[:3] for ln in rest[1:1 + nv]], dtype=np.float64).reshape(-1, 3)
        polys = [[int(x) for x in ln.split()[1:1 + int(ln.split()[0])]]
                 for ln in rest[1 + nv:1 + nv + nf]]
    except (ValueError, IndexError) as exc:
        raise MeshError(path, f"malformed OFF: {exc}") from exc
    if len(V) != nv or len(polys) != nf:
        raise MeshError(path, f"OFF declares {nv} vertices and {nf} faces but holds "
                              f"{len(V)} and {len(polys)} (truncated?)")
    return V, _triangulate(polys)


def _read_trimesh(path: Path):
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh", process=False, skip_materials=True)
    except IndexError as exc:   # trimesh indexes vertices with the file's face indices
        raise MeshError(path, "face indices outside the vertex list") from exc
    except Exception as exc:  # trimesh raises many types on bad files
        msg = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else ""
        raise MeshError(path, f"unreadable: {type(exc).__name__}: {msg}") from exc
    if not isinstance(mesh, trimesh.Trimesh):
        raise MeshError(path, "no triangle geometry in file (point cloud or empty scene)")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def load_mesh(path):
    """Read a mesh file into arrays.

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
        V, F = _read_off(path) if ext == "off" else _read_trimesh(path)
    except OSError as exc:
        raise MeshError(path, f"cannot read: {exc.strerror or exc}") from exc
    V = np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0 or len(V) == 0:
        raise MeshError(path, "no faces")
    if F.min() < 0 or F.max() >= len(V):
        raise MeshError(path, "face indices outside the vertex list")
    return V, F


def ply_bytes(V, F) -> bytes:
    """Binary little-endian PLY with float64 vertices and int32 triangle lists."""
    V = np.ascontiguousarray(V, dtype="<f8").reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(V)}\nproperty double x\nproperty double y\nproperty double z\n"
        f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode("ascii")
    faces = np.zeros(len(F), dtype=[("n", "u1"), ("idx", "<i4", (3,))])
    faces["n"] = 3
    faces["idx"] = F
    return header + V.tobytes() + faces.tobytes()


def save_ply(path, V, F) -> None:
    """Write ``(V, F)`` to ``path`` as binary PLY, atomically."""
    write_bytes(path, ply_bytes(V, F))


def text_bytes(V, F, fmt: str) -> bytes:
    """OBJ or OFF text with round-trip (17 significant digit) coordinates."""
    import io

    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    buf = io.StringIO()
    if fmt == "obj":
        buf.write("# srcurvann\n")
        np.savetxt(buf, V, fmt="v %.17g %.17g %.17g")
        np.savetxt(buf, F + 1, fmt="f %d %d %d")
    else:
        buf.write(f"OFF\n{len(V)} {len(F)} 0\n")
        np.savetxt(buf, V, fmt="%.17g %.17g %.17g")
        np.savetxt(buf, np.c_[np.full(len(F), 3), F], fmt="%d %d %d %d")
    return buf.getvalue().encode("ascii")


def save_mesh(path, V, F) -> None:
    """Write ``(V, F)`` in the format of ``path``'s extension, atomically.

    PLY uses :func:`ply_bytes`, OBJ and OFF :func:`text_bytes` (all exact); other formats go
    through trimesh (STL, GLB: float32).
    """
    path = Path(path)
    if path.suffix.lower() == ".ply":
        save_ply(path, V, F)
        return
    if path.suffix.lower() in (".obj", ".off"):
        write_bytes(path, text_bytes(V, F, path.suffix.lower()[1:]))
        return
    import trimesh

    data = trimesh.Trimesh(V, F, process=False).export(file_type=path.suffix.lower().lstrip("."))
    write_bytes(path, data if isinstance(data, bytes) else data.encode("utf-8"))
