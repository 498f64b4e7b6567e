"""The prior's recipe as stages (prior/dvc.yaml): a preset layers one params section onto
params.yaml; the rois stage records each hole's ROI as the repair's fine pass shows it; the
fitted fairing loss trains through the train loop (resume reproduces an uninterrupted run, the
model file records every run's true steps); pack records the members' histories and the
pipeline's provenance."""
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from srcurvann.core.config import ConfigError, load_params, to_kwargs
from srcurvann.dataset.select import manifest_text
from srcurvann.inpaint.modelfile import pack, read, save, unpack
from srcurvann.inpaint.nets import build
from srcurvann.inpaint.train import train
from srcurvann.mesh.io import save_ply
from srcurvann.prior.fairing import (FairingObjective, collect_rois, exact_error, liepa_error,
                                     per_mesh)
from conftest import REPO
from test_repair import bumpy_sphere

GEN = {"ch": 4, "max_ch": 8, "levels": 2}
TINY = ["patches.image_size=32", "perforate.n_holes=2", "perforate.min_fraction=0.03",
        "perforate.max_fraction=0.06", "rois.train_seeds=[7]", "rois.val_seeds=[0]",
        "train.fairing.min_edges=0", "train.batch_size=2", "train.eval_every=3",
        "train.ckpt_every=1", "train.log_every=1", "train.lr=1.0e-4", "train.init_from=null",
        "train.curvunet.init_from=null", "repair.probe=0"]


def cfg_with(*more):
    return load_params(REPO / "params.yaml", [*TINY, *more])


@pytest.fixture(scope="module")
def selected(tmp_path_factory):
    root = tmp_path_factory.mktemp("selected")
    (root / "meshes").mkdir()
    rows = []
    for i, split in enumerate(["train", "train", "val"]):
        V, F = bumpy_sphere(subdiv=3, seed=20 + i)
        save_ply(root / "meshes" / f"b{i}.ply", V / np.ptp(V, 0).max(), F)
        rows.append({"name": f"b{i}", "source": f"b{i}.ply", "V": len(V), "F": len(F),
                     "genus": 0, "scale": 1.0, "center_x": 0, "center_y": 0, "center_z": 0,
                     "accepted": True, "split": split, "reason": "", "notes": ""})
    (root / "manifest.csv").write_text(manifest_text(rows))
    return root


@pytest.fixture(scope="module")
def start_model(tmp_path_factory):
    """A CurvUNet model file of random weights with the tiny render contract."""
    torch.manual_seed(0)
    G = build("curvunet", GEN)[0]
    path = tmp_path_factory.mktemp("model") / "start.pt"
    cfg = cfg_with()
    save(path, {"arch": "curvunet", "generator": GEN, "state_dict": G.state_dict(), "step": 40,
                "render": {"image_size": 32, "margin": cfg.patches.margin,
                           "param": cfg.patches.param, "transform": cfg.curvature.transform,
                           "scale": float(cfg.curvature.scale)}})
    return path


@pytest.fixture(scope="module")
def rois(selected, start_model, tmp_path_factory):
    import os

    out = tmp_path_factory.mktemp("rois") / "rois"
    here = os.getcwd()
    os.chdir(selected.parent)                    # relative paths, as the stage gets them
    try:
        stats = collect_rois(selected.name, out, cfg=cfg_with(), coarse_model=start_model)
    finally:
        os.chdir(here)
    return out, stats


def test_a_preset_merges_one_section_and_a_bad_one_is_named(tmp_path):
    f = tmp_path / "recipe.yaml"
    f.write_text(yaml.safe_dump({"pairs": {"roi_pairs": {"perforations": 12}},
                                 "flat": 3, "typo": {"roi_pairs": {"perforatons": 1}}}))
    cfg = load_params(REPO / "params.yaml", ["seed=4"], [f"{f}:pairs"])
    assert cfg.roi_pairs.perforations == 12 and cfg.seed == 4
    # overrides win over presets
    assert load_params(REPO / "params.yaml", ["roi_pairs.perforations=2"],
                       [f"{f}:pairs"]).roi_pairs.perforations == 2
    for spec, why in ((f"{f}:flat", "no mapping"), (f"{f}:missing", "no mapping"),
                      (f"{tmp_path}/no.yaml:pairs", "not found"), ("pairs", "FILE:SECTION"),
                      (f"{f}:typo", "perforatons")):
        with pytest.raises(ConfigError, match=why):
            load_params(REPO / "params.yaml", [], [spec])


def test_the_recipe_presets_are_valid_params():
    recipe = yaml.safe_load((REPO / "prior" / "params.yaml").read_text())
    sections = [s for s, node in recipe.items() if isinstance(node, dict) and s != "recipe"]
    sections += [f"recipe.{name}" for name in recipe["recipe"]]    # cv_recipe_train's variants
    assert sorted(recipe["recipe"]) == sorted(recipe["cv_recipes"])
    assert set(recipe["cv_recipe"]["cv"]["models"]) == set(recipe["cv_recipes"])
    for section in sections:
        load_params(REPO / "params.yaml", [], [f"{REPO}/prior/params.yaml:{section}"])


def crossval_stage_instances():
    """Each instance of ``prior/crossval/dvc.yaml``'s stages as ``(name, cmd, deps, outs)``, its
    ``foreach`` and ``matrix`` expanded over ``prior/params.yaml``'s lists."""
    import itertools

    recipe = yaml.safe_load((REPO / "prior" / "params.yaml").read_text())
    stages = yaml.safe_load((REPO / "prior" / "crossval" / "dvc.yaml").read_text())["stages"]
    lists = lambda v: recipe[v.strip("${}")] if isinstance(v, str) else v  # noqa: E731
    out = []
    for name, st in stages.items():
        if "foreach" in st:
            subs = [{"${item}": str(i)} for i in lists(st["foreach"])]
            st = st["do"]
        elif "matrix" in st:
            keys = list(st["matrix"])
            subs = [{f"${{item.{k}}}": str(v) for k, v in zip(keys, vals)}
                    for vals in itertools.product(*(lists(st["matrix"][k]) for k in keys))]
        else:
            subs = [{}]
        for sub in subs:
            sub = {**sub, **{f"${{{k}}}": str(v) for k, v in recipe.items()
                             if isinstance(v, (int, str))}}

            def fill(x):
                for a, b in sub.items():
                    x = x.replace(a, b)
                return x
            outs = [fill(o if isinstance(o, str) else next(iter(o))) for o in st.get("outs", [])]
            out.append((name, fill(st["cmd"]), [fill(d) for d in st["deps"]], outs))
    return recipe, out


def test_every_cv_models_file_is_a_crossval_output_and_a_dep_of_the_repair_that_reads_it():
    """A ``cv.models`` file a fold's repair scores is made by a stage of the CV pipeline and is
    a dep of that repair, so ``dvc repro`` of a table re-runs what a changed member moves."""
    recipe, inst = crossval_stage_instances()
    outs = [o for *_, os_ in inst for o in os_]
    under = lambda f, paths: any(f == o or f.startswith(o + "/") for o in paths)  # noqa: E731
    checked = 0
    for section, node in recipe.items():
        models = (node.get("cv") or {}).get("models") if isinstance(node, dict) else None
        if not models:
            continue
        repairs = [(c, d) for n, c, d, _ in inst
                   if "stages.cv_repair" in c and f"prior/params.yaml:{section} " in c]
        assert repairs, f"no cv_repair stage runs the preset {section}"
        for cmd, deps in repairs:
            fold = cmd.split("folds.hold_out=")[1].split()[0]
            for label, path in models.items():
                f = path.format(fold=fold)
                assert under(f, outs), f"{section}.cv.models.{label}: {f} is no stage's output"
                assert under(f, deps), f"{section}.cv.models.{label}: {f} is not a dep of: {cmd}"
                checked += 1
    assert checked >= 12


def test_rois_hold_what_the_fairing_needs_and_the_truth_beats_liepa(rois):
    out, stats = rois
    assert {"train/seed-7", "train/seed-7-onpolicy", "val/seed-0", "val/seed-0-onpolicy"} == set(stats)
    assert stats["train/seed-7"]["meshes"] == 2 and stats["val/seed-0"]["meshes"] == 1
    recs = torch.load(out / "train" / "seed-7.pt", weights_only=True)
    onp = torch.load(out / "train" / "seed-7-onpolicy.pt", weights_only=True)
    assert len(recs) == stats["train/seed-7"]["rois"] >= 2
    assert not any(r["on_policy"] for r in recs) and all(r["on_policy"] for r in onp)
    cfg = cfg_with()
    for r in recs:
        k = len(r["free"])
        assert r["d"].shape == (k,) and r["M"].shape[0] == k and r["w"].min() > 0
        assert r["t"].shape == r["oracle"].shape == (32, 32) and r["hole"].any()
        assert torch.isfinite(r["d"]).all() and r["edges"] >= 3
    # the oracle's image is a better fairing target than Liepa's fill (the objective's premise)
    errs = [exact_error(r, r["oracle"].numpy(), scale=float(cfg.curvature.scale), cfg=cfg)
            for r in recs]
    ratio = [e / l for e, l in per_mesh(recs, errs).values()]
    assert np.median(ratio) < 1.0, ratio
    assert all(liepa_error(r) > 0 for r in recs)


def test_rois_of_a_cross_validation_fold_leave_its_models_out_and_the_others_holes_alone(
        selected, rois, tmp_path, monkeypatch):
    """The fold's models are perforated with the rest but none of their ROIs is kept, so each
    other model's records are those of the full run; the stage wants both --folds and
    folds.hold_out."""
    from srcurvann.pipeline import stage_main

    monkeypatch.chdir(selected.parent)            # relative paths, as the rois fixture's run
    stats = collect_rois(selected.name, tmp_path / "fold", cfg=cfg_with(),
                         exclude=frozenset({"b0"}))
    assert set(stats) == {"train/seed-7", "val/seed-0"}
    assert stats["train/seed-7"]["meshes"] == 1 and stats["val/seed-0"]["meshes"] == 1
    got = torch.load(tmp_path / "fold" / "train" / "seed-7.pt", weights_only=True)
    full = [r for r in torch.load(rois[0] / "train" / "seed-7.pt", weights_only=True)
            if r["mesh"].endswith("/b1")]
    assert got and {r["mesh"] for r in got} == {"train-7/b1"} and len(got) == len(full)
    for a, b in zip(got, full):
        assert torch.equal(a["d"], b["d"]) and torch.equal(a["free"], b["free"])
    folds = tmp_path / "folds.csv"
    folds.write_text("name,group,fold,split\nb0,b0,0,train\nb1,b1,1,train\nb2,b2,1,val\n")
    assert stage_main("rois", ["--src", str(selected), "--out", str(tmp_path / "x"),
                               "--folds", str(folds)]) == 2
    assert not (tmp_path / "x").exists()


def test_an_interrupted_rois_run_resumes_its_finished_files_with_the_same_bytes(
        tmp_path, monkeypatch):
    """Each (split, seed, pass) file of the rois stage is kept until the stage is in place; a
    re-run under the same digest collects only the rest, and its output equals an uninterrupted
    run's byte for byte. A changed param clears what was kept."""
    import srcurvann.dataset.perforate as perforate
    import srcurvann.prior.fairing as fairing

    sel = tmp_path / "selected"
    (sel / "meshes").mkdir(parents=True)
    (sel / "manifest.csv").write_text("name,split\na,train\n")
    model = tmp_path / "coarse.pt"
    model.write_bytes(b"weights")
    calls, fail_at = [], []

    def fake_collect(pdir, selected, *, cfg, coarse_model, workers, scheduler, label, exclude):
        calls.append((label, coarse_model is not None))
        if len(calls) in fail_at:
            raise KeyboardInterrupt
        recs = [{"t": torch.full((2,), float(len(label))), "on_policy": coarse_model is not None}]
        return recs, {"rois": 1, "meshes": 1, "failed": []}

    monkeypatch.setattr(fairing, "collect_cases", fake_collect)
    monkeypatch.setattr(perforate, "perforate_dataset",
                        lambda src, out, **kw: Path(out).mkdir(parents=True))
    cfg = cfg_with("rois.train_seeds=[7,8]", "rois.val_seeds=[0]")

    def run(out, c=cfg):
        calls.clear()
        return collect_rois(sel, tmp_path / out, cfg=c, coarse_model=model)

    def files(out):
        return {f.relative_to(tmp_path / out).as_posix(): f.read_bytes()
                for f in sorted((tmp_path / out).rglob("*")) if f.is_file()}

    whole = run("whole")
    assert len(calls) == 6 and not (tmp_path / ".whole.resume").exists()
    fail_at[:] = [4]
    with pytest.raises(KeyboardInterrupt):
        run("cut")
    assert not (tmp_path / "cut").exists()
    assert len(list((tmp_path / ".cut.resume").rglob("*.pt"))) == 3
    fail_at[:] = []
    assert run("cut") == whole and len(calls) == 3   # the three files not yet collected
    assert files("cut") == files("whole") and not (tmp_path / ".cut.resume").exists()
    # a kept file of another digest is not reused
    fail_at[:] = [2]
    with pytest.raises(KeyboardInterrupt):
        run("other")
    fail_at[:] = []
    run("other", cfg_with("rois.train_seeds=[7,8]", "rois.val_seeds=[0]", "repair.damping=0.01"))
    assert len(calls) == 6


def test_fairing_objective_trains_through_the_loop_resumes_and_records_its_history(
        rois, start_model, tmp_path):
    out, _ = rois
    cfg = cfg_with("train.steps=3", f"train.curvunet.init_from={start_model}",
                   "train.curvunet.generator={ch: 4, max_ch: 8, levels: 2}")
    obj = FairingObjective(out, cfg, seed=0)
    assert obj.batch(2, 2) is not obj.batch(2, 2)
    assert [id(r) for r in obj.batch(2, 2)] == [id(r) for r in obj.batch(2, 2)]
    kw = dict(cfg=to_kwargs(cfg.train), seed=0)
    whole, part = {}, {}
    s = train("curvunet", out, tmp_path / "a", objective=obj, keep=whole, **kw)
    assert s["step"] == 3 and np.isfinite(s["val_fairing_median"]) and "val_l1_hole" in s
    train("curvunet", out, tmp_path / "b", objective=obj, stop_after=1, **kw)
    train("curvunet", out, tmp_path / "b", objective=FairingObjective(out, cfg, seed=0),
          keep=part, **kw)
    for k in whole["G"]:
        assert torch.equal(whole["G"][k], part["G"][k]), k
    ck = read(tmp_path / "a" / "model.pt")
    h = ck["history"]
    assert [x["steps"] for x in h] == [40, 3] and h[0]["objective"] == "unrecorded"
    assert h[1]["objective"] == "fairing" and ck["step"] == 3
    # the weights moved: the loss has a gradient through the fairing
    start = read(start_model)["state_dict"]
    assert any(not torch.equal(start[k], ck["state_dict"][k]) for k in start)


def test_pack_records_histories_and_provenance_and_unpack_gives_them_back(start_model, tmp_path):
    a = read(start_model)
    save(tmp_path / "a.pt", {**a, "history": [{"steps": 40, "objective": "pixels"},
                                              {"steps": 6, "objective": "fairing"}]})
    save(tmp_path / "s.pt", {**a, "history": [{"steps": 9, "objective": "pixels"}]})
    pack([tmp_path / "a.pt"], tmp_path / "p.pt", small=[tmp_path / "s.pt"], small_edges=30,
         small_diameter=0.05, provenance={"commit": "abc", "params": "123"})
    ck = read(tmp_path / "p.pt")
    assert ck["provenance"] == {"commit": "abc", "params": "123"}
    assert [x["steps"] for x in ck["history"]["members"][0]] == [40, 6]
    assert ck["history"]["small"][0][0]["steps"] == 9
    got = unpack(tmp_path / "p.pt", tmp_path / "u")
    assert read(got["members"][0])["history"][1]["objective"] == "fairing"
    assert read(got["small"][0])["history"][0]["steps"] == 9


def test_the_cv_stages_score_a_held_out_fold_and_pool_it(selected, start_model, tmp_path):
    """cv_repair and cv_table as DVC runs them (the CI's tiny prior run stops at the pack)."""
    import json

    from srcurvann.dataset.perforate import perforate_dataset
    from srcurvann.pipeline import stage_main

    cfg = cfg_with()
    data = tmp_path / "data"
    data.mkdir()
    (data / "selected").symlink_to(selected, target_is_directory=True)
    perforate_dataset(data / "selected", data / "perforated", seed=0,
                      perforate={**to_kwargs(cfg.perforate), "splits": ["train", "val"]})
    folds = tmp_path / "folds.csv"
    folds.write_text("name,group,fold,split\nb0,b,0,train\nb1,b,1,train\nb2,b,1,val\n")
    params = tmp_path / "params.yaml"
    p = yaml.safe_load((REPO / "params.yaml").read_text())
    for key, val in (t.split("=", 1) for t in TINY):
        node = p
        *head, last = key.split(".")
        for h in head:
            node = node[h]
        node[last] = yaml.safe_load(val)
    p["cv"] |= {"workers": 1, "variants": {
        "floor": {"set": ["probe=0"], "methods": ["identity"], "modes": ["c2f"]},
        "model": {"set": ["probe=0"], "methods": ["model"], "modes": ["c2f"]}}}
    params.write_text(yaml.safe_dump(p))
    out = tmp_path / "cv"
    for fold in (0, 1):
        assert stage_main("cv_repair", ["--data", str(data), "--folds", str(folds), "--model",
                                        str(start_model), "--out", str(out / f"fold-{fold}.json"),
                                        "--params", str(params), f"folds.hold_out={fold}"]) == 0
    one = json.loads((out / "fold-1.json").read_text())
    assert one["fold"] == 1 and sorted(one["variants"]["model"]["per_mesh"]) == ["b1", "b2"]
    assert one["variants"]["model"]["rows"] == ["liepa", "model/c2f"]
    assert stage_main("cv_table", ["--src", str(out), "--out", str(tmp_path / "cv.json"),
                                   "--report", str(tmp_path / "cv.md"), "--params",
                                   str(params)]) == 0
    table = json.loads((tmp_path / "cv.json").read_text())
    assert table["folds"] == {"0": 1, "1": 2}
    assert sorted(table["rows"]) == ["floor:identity/c2f", "model:model/c2f"]
    assert table["rows"]["model:model/c2f"]["meshes"] == 3
    assert "`model:model/c2f`" in (tmp_path / "cv.md").read_text()
    # a fold not in the table, or no fold at all, is exit 2 with the reason
    assert stage_main("cv_repair", ["--data", str(data), "--folds", str(folds), "--model",
                                    str(start_model), "--out", str(out / "x.json"), "--params",
                                    str(params), "folds.hold_out=5"]) == 2


def test_ship_copies_only_the_file_the_lock_records_with_provenance_and_the_params_render(
        start_model, tmp_path):
    """The shipped model is the pack stage's output as ``prior/dvc.lock`` records it: a file of
    another md5, without provenance, or rendered otherwise than the params is refused, named."""
    from srcurvann.prior.ship import ShipError, file_md5, ship

    cfg = cfg_with()                                      # renders at 32, as start_model was
    packed, out, lock = tmp_path / "curvunet.pt", tmp_path / "models" / "curvunet.pt", tmp_path / "dvc.lock"

    def locked(path):
        lock.write_text(yaml.safe_dump({"schema": "2.0", "stages": {"pack": {"outs": [
            {"path": "prior/curvunet.pt", "md5": file_md5(path), "size": path.stat().st_size}]}}}))

    pack([start_model], packed, provenance={"commit": "abc123", "params": "p1"})
    locked(packed)
    assert ship(packed, lock, out, cfg)["commit"] == "abc123"
    assert out.read_bytes() == packed.read_bytes()
    pack([start_model], packed, provenance={"commit": "def456", "params": "p1"})   # re-packed, lock not
    with pytest.raises(ShipError, match="md5 .* records"):
        ship(packed, lock, out, cfg)
    assert read(out)["provenance"]["commit"] == "abc123"              # the shipped file untouched
    pack([start_model], packed)                                       # made by hand
    locked(packed)
    with pytest.raises(ShipError, match="provenance"):
        ship(packed, lock, out, cfg)
    pack([start_model], packed, provenance={"commit": "abc123", "params": "p1"})
    locked(packed)
    with pytest.raises(ShipError, match="image_size"):
        ship(packed, lock, out, cfg_with("patches.image_size=64"))


def test_provenance_counts_a_rewritten_dvc_lock_as_clean_and_other_changes_as_dirty(
        tmp_path, monkeypatch):
    """DVC rewrites the lock after every stage of the run that packs the file, so only other
    uncommitted changes mark its commit ``+dirty``."""
    import subprocess

    from srcurvann.pipeline import provenance

    def git(*a):
        subprocess.run(["git", *a], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "prior").mkdir()
    (tmp_path / "prior" / "dvc.lock").write_text("a\n")
    (tmp_path / "code.py").write_text("x = 1\n")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    monkeypatch.chdir(tmp_path)
    cfg = cfg_with()
    assert not provenance(cfg)["commit"].endswith("+dirty")
    (tmp_path / "prior" / "dvc.lock").write_text("b\n")
    assert not provenance(cfg)["commit"].endswith("+dirty")
    (tmp_path / "code.py").write_text("x = 2\n")
    assert provenance(cfg)["commit"].endswith("+dirty")


def test_the_shipped_prior_is_the_file_the_pipeline_lock_records_with_the_recipes_steps():
    """``src/srcurvann/models/curvunet.pt`` is the ``pack`` stage's output that ``prior/dvc.lock``
    records, byte for byte (``python -m srcurvann.prior.ship``), so the lock names the run that
    made the package's weights; its one member's history carries ``prior/params.yaml``'s steps
    (``base``, then the fairing loss), and it has no small-hole members, so that member serves
    every hole, as the cross-validation chose (``cv_small``)."""
    from srcurvann.inpaint.base import shipped_model
    from srcurvann.prior.ship import file_md5, locked_md5

    shipped = shipped_model("curvunet")
    want = locked_md5(REPO / "prior" / "dvc.lock", "pack", "prior/curvunet.pt")
    assert file_md5(shipped) == want, (
        f"{shipped} is not the pack output prior/dvc.lock records (md5 {want}): after "
        f"`dvc repro prior/dvc.yaml`, ship it with `python -m srcurvann.prior.ship`")
    recipe = yaml.safe_load((REPO / "prior" / "params.yaml").read_text())
    ck = read(shipped, expect_arch="curvunet")
    h = ck["history"]
    steps = {s: recipe[s]["train"]["steps"] for s in ("base", "fairing")}
    assert len(ck["members"]) == 1 and len(h["members"]) == 1
    assert [(r["steps"], r["objective"]) for r in h["members"][0]] == [
        (steps["base"], "pixels"), (steps["fairing"], "fairing")]
    assert "small" not in ck and h["small"] == []
    assert "+dirty" not in ck["provenance"]["commit"] and ck["provenance"]["params"]


class _Poisoned:
    """A fairing objective whose loss is NaN at the steps ``bad`` (a fit that broke)."""

    def __init__(self, inner, bad):
        self.inner, self.bad, self.name, self.clip = inner, set(bad), inner.name, inner.clip

    def fingerprint(self):
        return self.inner.fingerprint()

    def batch(self, step, size):
        return step, self.inner.batch(step, size)

    def loss(self, G, batch):
        step, b = batch
        loss, terms = self.inner.loss(G, b)
        return (loss * float("nan") if step in self.bad else loss), terms

    def validate(self, G):
        return self.inner.validate(G)


def test_a_step_whose_loss_is_not_finite_is_skipped_and_nan_weights_are_never_written(
        rois, start_model, tmp_path):
    from srcurvann.inpaint.train import finite_weights, objective_step

    out, _ = rois
    cfg = cfg_with("train.steps=3", f"train.curvunet.init_from={start_model}",
                   "train.curvunet.generator={ch: 4, max_ch: 8, levels: 2}")
    obj = _Poisoned(FairingObjective(out, cfg, seed=0), bad={1})
    G, _, _, _ = build("curvunet", GEN)
    G.load_state_dict(read(start_model)["state_dict"])
    opt = torch.optim.Adam(G.parameters(), lr=1e-3)
    before = {k: v.clone() for k, v in G.state_dict().items()}
    terms, _ = objective_step(G, obj, 1, 2, opt)
    assert terms["skipped"] == 1 and finite_weights(G)
    assert all(torch.equal(before[k], v) for k, v in G.state_dict().items())   # untouched
    terms, _ = objective_step(G, obj, 2, 2, opt)
    assert terms["skipped"] == 0 and finite_weights(G)
    assert any(not torch.equal(before[k], v) for k, v in G.state_dict().items())
    # the loop skips the poisoned steps and writes a finite model
    s = train("curvunet", out, tmp_path / "a", objective=_Poisoned(obj.inner, {0, 2}),
              cfg=to_kwargs(cfg.train), seed=0)
    assert s["step"] == 3 and finite_weights_of(read(tmp_path / "a" / "model.pt"))


def finite_weights_of(ck) -> bool:
    return all(bool(torch.isfinite(v).all()) for v in ck["state_dict"].values()
               if v.is_floating_point())


def test_the_train_loop_refuses_to_write_weights_that_are_not_finite(rois, start_model,
                                                                      tmp_path, monkeypatch):
    import srcurvann.inpaint.train as T

    out, _ = rois
    cfg = cfg_with("train.steps=2", f"train.curvunet.init_from={start_model}",
                   "train.curvunet.generator={ch: 4, max_ch: 8, levels: 2}")
    real = T.objective_step

    def poison(G, objective, step, size, optG):           # a NaN that got past the guard
        got = real(G, objective, step, size, optG)
        with torch.no_grad():
            next(G.parameters()).fill_(float("nan"))
        return got

    monkeypatch.setattr(T, "objective_step", poison)
    with pytest.raises(FloatingPointError, match="not finite"):
        T.train("curvunet", out, tmp_path / "b", objective=FairingObjective(out, cfg, seed=0),
                cfg=to_kwargs(cfg.train), seed=0)
    assert not (tmp_path / "b" / "model.pt").exists()


def test_the_fairing_operators_are_libigls_and_stay_finite_on_a_face_of_no_area():
    import igl

    from srcurvann.repair.deform import _operators

    V, F = bumpy_sphere(subdiv=2, seed=3)
    L, A, _ = _operators(V, F)
    assert abs(L - igl.cotmatrix(V, F)).max() < 1e-12
    assert np.allclose(A, igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal())
    Vd = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, 0], [0.5, 1, 0]], float)   # face 0 flat
    Fd = np.array([[0, 1, 2], [0, 3, 1]])
    L, A, N = _operators(Vd, Fd)
    assert np.isfinite(L.toarray()).all() and np.isfinite(A).all() and np.isfinite(N).all()
    assert not np.isfinite(igl.cotmatrix(Vd, Fd).toarray()).all()    # (libigl's is not)
