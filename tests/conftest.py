"""Shared fixtures: small meshes made in code, a tiny params file, the optional shared meshes."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "meshes"

TINY = {
    "data.synthetic.n": 3,
    "data.synthetic.faces": 1500,
    "data.synthetic.grid": 40,
    "select.min_faces": 100,
    "split.test_fraction": 0.4,
    "patches.image_size": 48,
    "patches.fps_seeds": [2, 5],
    "patches.contact_sheet": 4,
    "run.workers": 1,
}


def icosphere(subdivisions=3, radius=1.0):
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def torus(major=1.0, minor=0.35, n_major=40, n_minor=20):
    """A genus-1 torus with outward normals, built from a periodic grid."""
    u = np.linspace(0, 2 * np.pi, n_major, endpoint=False)
    v = np.linspace(0, 2 * np.pi, n_minor, endpoint=False)
    U, W = np.meshgrid(u, v, indexing="ij")
    V = np.stack([(major + minor * np.cos(W)) * np.cos(U), (major + minor * np.cos(W)) * np.sin(U),
                  minor * np.sin(W)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    F = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return V, F.astype(np.int64)


def grid_mesh(n=5):
    """An open ``n x n`` vertex grid in the plane z = 0 (boundary: 4(n-1) vertices)."""
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float), indexing="ij")
    V = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], 1)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    F = np.concatenate([np.stack([a, a + n, a + n + 1], 1), np.stack([a, a + n + 1, a + 1], 1)])
    return V, F.astype(np.int64)


def tree_digest(root: Path) -> dict:
    """sha256 of every file under ``root`` by relative path."""
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture
def tiny_params(tmp_path):
    """A params.yaml equal to the repository's with the tiny overrides applied."""
    data = yaml.safe_load((REPO / "params.yaml").read_text())
    for key, val in TINY.items():
        node = data
        *head, last = key.split(".")
        for h in head:
            node = node[h]
        node[last] = val
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def shared_meshes():
    if not SHARED.is_dir():
        pytest.skip("../shared/meshes is absent")
    return SHARED
