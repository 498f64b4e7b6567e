"""Shared fixtures: small meshes made in code, a tiny params file, the optional shared meshes."""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "meshes"

if os.environ.get("PYTEST_XDIST_WORKER"):
    # each pytest-xdist worker takes its share of the cores: two workers each running torch and
    # BLAS with a thread per core oversubscribe the machine (a test that sets its own count,
    # or whose subprocesses do, still wins: setdefault)
    _share = max(1, (os.cpu_count() or 1) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(_var, str(_share))
    import torch

    torch.set_num_threads(_share)


# The settings tests start from: the package's params with the probe gate off, fine only, the
# old library damping and no minimum fill size (each test turns on what it exercises).
TEST_REPAIR = dict(damping=0.1, probe=0, min_new_vertices=0, coarse_density=None)
RENDER_KEYS = ("image_size", "margin", "param", "transform", "scale")


class FnSource:
    """An image source from a function of the :class:`~srcurvann.roi.image.RoiImage`."""

    probe_ok, last, render = True, None, None

    def __init__(self, fn, name="fn"):
        self.fn, self.name = fn, name

    def set_frame(self, center, s):
        pass

    def __call__(self, img):
        return self.fn(img)


def settings(**changes):
    """A :class:`~srcurvann.repair.settings.RepairSettings` for tests: :data:`TEST_REPAIR` over
    the package's defaults, then ``changes`` (render keys such as ``image_size`` go to
    ``render``)."""
    import dataclasses

    from srcurvann.repair.settings import RepairSettings

    from srcurvann.repair.settings import CLEAN_KEYS

    base = RepairSettings.defaults()
    kw = {**TEST_REPAIR, **changes}
    render = {k: kw.pop(k) for k in RENDER_KEYS if k in kw}
    clean = {k: kw.pop(k) for k in CLEAN_KEYS if k in kw}
    if "probe_gains" in kw:
        kw["probe_gains"] = tuple(kw["probe_gains"])
    return dataclasses.replace(base, render=dataclasses.replace(base.render, **render),
                               clean=dataclasses.replace(base.clean, **clean), **kw)

TINY = {
    "data.synthetic.n": 3,
    "data.synthetic.faces": 1500,
    "data.synthetic.grid": 40,
    "select.min_faces": 100,
    "split.test_fraction": 0.4,
    "patches.image_size": 48,
    "patches.fps_seeds": [2, 5],
    "patches.contact_sheet": 4,
    "augment.mask_variants": 1,
    "augment.shard_size": 100,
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


@pytest.fixture(scope="session", autouse=True)
def _scratch_timings(tmp_path_factory):
    """Stages the tests run write their timings to a scratch folder: the repository's
    ``timings/`` keeps the last real run's figures (the README's timing columns)."""
    old = os.environ.get("SRCURVANN_TIMINGS")
    os.environ["SRCURVANN_TIMINGS"] = str(tmp_path_factory.mktemp("timings"))
    yield
    if old is None:
        os.environ.pop("SRCURVANN_TIMINGS", None)
    else:
        os.environ["SRCURVANN_TIMINGS"] = old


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


AUG = dict(variants=["id", "r90", "r180", "r270", "fliph", "flipv"], mask_variants=2,
           min_coverage=0.05, max_tries=20, augment_splits=["train", "val"], shard_size=50)


@pytest.fixture(scope="session")
def patch_dir(tmp_path_factory):
    """A patches-stage folder with 5 models in three splits (32 px images, FPS k=2 and 5)."""
    from srcurvann.core.atomic import write_bytes
    from srcurvann.dataset.patches import index_bytes, mesh_patches
    from srcurvann.images.render import png_bytes

    root = tmp_path_factory.mktemp("patches")
    for sub in ("curv", "mask", "valid"):
        (root / sub).mkdir()
    rows = []
    shapes = [icosphere(3), torus(n_major=32, n_minor=12)]
    for i, split in enumerate(["train", "train", "train", "val", "test"]):
        V, F = shapes[(i + 1) % 2]              # the test model is the torus: curvature varies
        images, _ = mesh_patches(V / np.ptp(V, 0).max(), F, name=f"m{i}", seed=i, image_size=32,
                                 margin=2, param="harmonic", fps_seeds=[2, 5],
                                 sdf=dict(enabled=False, rays=0, cone_angle=0.0, max_clusters=1,
                                          smoothing=0.0),
                                 min_faces=20, min_faces_fraction=0.0, max_split_depth=8,
                                 curvature=dict(transform="arctan", scale=8.0),
                                 masks=dict(center_sigma=0.25, min_fraction=0.1, max_fraction=0.3))
        for row, rgb, mask, valid in images:
            for sub, arr in (("curv", rgb), ("mask", mask), ("valid", valid)):
                write_bytes(root / sub / f"{row['key']}.png", png_bytes(arr))
            rows.append(row | {"split": split})
    write_bytes(root / "index.parquet", index_bytes(rows))
    return root


@pytest.fixture(scope="session")
def shard_dir(patch_dir, tmp_path_factory):
    from srcurvann.dataset.augment import augment_dataset

    out = tmp_path_factory.mktemp("shards") / "shards"
    augment_dataset(patch_dir, out, seed=0, augment=AUG, workers=1)
    return out


