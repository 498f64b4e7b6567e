"""Self-adaptation at repair time: pairs cut from the mesh's own surface, a fine-tuned copy."""
import numpy as np
import torch

from srcurvann.inpaint.ensemble import Ensemble
from srcurvann.inpaint.learned import LearnedInpainter
from srcurvann.inpaint.nets import build
from srcurvann.mesh import topology as topo
from srcurvann.repair.adapt import adapt_inpainter, adapt_source, probe_pairs
from srcurvann.repair.core import repair_mesh
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.source import ImageInpainting
from conftest import settings
from test_repair import KW, bumpy_sphere, perforated

SIZES = {"generator": {"ch": 8, "max_ch": 16, "levels": 3}, "discriminator": {}}


def tiny_net(seed=0):
    torch.manual_seed(seed)
    G = build("curvunet", SIZES["generator"], SIZES["discriminator"])[0]
    return LearnedInpainter("curvunet", G, torch.device("cpu"))


def _case():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=2)
    return V, F, p


def test_probe_pairs_show_the_truth_in_the_hole_and_the_rendering_elsewhere():
    V, F, p = _case()
    s = settings(**KW, probe_holes=2, adapt_probes=2, adapt=3)
    fill = liepa_fill(p.V, p.F)
    pairs = probe_pairs(fill, topo.vertex_faces(fill.F, len(fill.V)), fill.holes, s)
    assert 4 <= len(pairs) <= 8                          # 2 holes x 2 probes x (coarse, fine)
    for q in pairs:
        size = KW["image_size"]
        assert q["t"].shape == q["target"].shape == q["mask"].shape == (size, size)
        out = ~q["mask"]
        assert np.array_equal(q["t"][out], q["target"][out])          # known: the rendering
        assert np.abs(q["t"][q["mask"]] - q["target"][q["mask"]]).max() > 0   # hole: the truth
        assert (q["mask"] <= q["valid"]).all() and q["edges"] > 0 and q["diameter"] > 0


def test_adaptation_tunes_a_copy_routes_an_ensembles_pairs_and_keeps_originals_fixed():
    V, F, p = _case()
    s = settings(**KW, probe_holes=2, adapt_probes=1, adapt=3, adapt_batch=4, probe=0)
    fill = liepa_fill(p.V, p.F)
    vf = topo.vertex_faces(fill.F, len(fill.V))
    pairs = probe_pairs(fill, vf, fill.holes, s)
    large, small = tiny_net(0), tiny_net(1)
    before = {k: v.clone() for k, v in large.G.state_dict().items()}
    ens = Ensemble([large], small=Ensemble([small]), small_edges=10 ** 6)   # every pair: small
    tuned = adapt_inpainter(ens, pairs, s)
    assert tuned is not ens and tuned.members[0] is large                 # no pair reached it
    assert tuned.small.members[0] is not small
    changed = any(not torch.equal(a, tuned.small.members[0].G.state_dict()[k])
                  for k, a in small.G.state_dict().items())
    assert changed and all(torch.equal(v, large.G.state_dict()[k]) for k, v in before.items())
    # the same pairs give the same weights (the draws are seeded)
    again = adapt_inpainter(ens, pairs, s).small.members[0].G.state_dict()
    assert all(torch.equal(v, again[k]) for k, v in tuned.small.members[0].G.state_dict().items())
    src, rec = adapt_source(fill, vf, fill.holes, ImageInpainting(large), s)
    assert rec["pairs"] == len(pairs) and rec["steps"] == 3 and src.inpainter is not large
    # a repair with adaptation: originals exactly in place, closed, manifold, oriented
    r = repair_mesh(p.V, p.F, ImageInpainting(large), s)
    assert np.array_equal(r.V[:len(p.V)], p.V)
    rep = topo.topology_report(r.F, len(r.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0 and rep.components == 1
    assert topo.signed_volume(r.V, r.F) > 0
    assert any(w.startswith("adapt: 3 steps") for w in r.warnings)
    assert all(torch.equal(v, large.G.state_dict()[k]) for k, v in before.items())
