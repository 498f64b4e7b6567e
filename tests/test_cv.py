"""The prior's cross-validation: folds held out of training, the pooled table, the adoption rule."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from srcurvann.core.config import load_params
from srcurvann.pipeline import _held_out
from srcurvann.data import training_exclusion
from srcurvann.prior.cv import (adopted, cv_summary, fold_model_files, format_markdown, is_knob,
                                sign_test, variant_methods)

from conftest import REPO


def fold_result(errors: dict, rows=("model/c2f", "model/fine")) -> dict:
    """A cv_repair result of one variant ``v`` from ``{mesh: {row: err}}`` (Liepa's error 1)."""
    per_mesh = {n: {"err": {"liepa": 1.0, **e}, "secs": {"liepa": 0.5, **{r: 2.0 for r in e}},
                    "spike": {}, "faces": 100} for n, e in errors.items()}
    return {"names": sorted(errors), "variants": {"v": {"set": [], "rows": ["liepa", *rows],
                                                        "per_mesh": per_mesh, "failed": {}}}}


def test_sign_test_is_the_binomial_tail_and_ties_do_not_count():
    assert sign_test(0, 0) == 1.0
    assert sign_test(8, 2) == pytest.approx(56 / 1024)        # P(X >= 8), X ~ B(10, 1/2)
    assert sign_test(5, 5) > 0.5 > sign_test(60, 40)
    assert sign_test(60, 40) == pytest.approx(0.0284, abs=1e-3)


def test_the_adoption_rule_needs_clear_wins_over_many_meshes_and_no_worse_fold():
    ref = {0: 0.8, 1: 0.9}
    assert adopted(60, 40, sign_test(60, 40), {0: 0.7, 1: 0.9}, ref, meshes=100)
    assert adopted(6, 0, sign_test(6, 0), {0: 0.7, 1: 0.8}, ref, meshes=120)  # 114 ties
    assert not adopted(6, 0, sign_test(6, 0), {0: 0.7, 1: 0.8}, ref, meshes=6)  # too few meshes
    assert not adopted(55, 45, sign_test(55, 45), {0: 0.7, 1: 0.8}, ref, meshes=100)  # p 0.18
    assert not adopted(70, 30, sign_test(70, 30), {0: 0.5, 1: 0.91}, ref, meshes=100)  # worst fold
    # another model file: one training per fold, so every fold must be won
    assert adopted(60, 40, sign_test(60, 40), {0: 0.7, 1: 0.9}, ref, meshes=100,
                   fold_wins={0: [35, 15], 1: [25, 25 - 1]})
    assert not adopted(60, 40, sign_test(60, 40), {0: 0.7, 1: 0.9}, ref, meshes=100,
                       fold_wins={0: [45, 5], 1: [15, 35]})


def test_cv_summary_pools_the_folds_per_mesh_and_names_the_worst():
    rng = np.random.default_rng(0)
    folds = {}
    for f in range(3):
        errs = {}
        for i in range(40):
            m = float(rng.uniform(0.5, 1.0)) + 0.1 * f
            errs[f"f{f}-{i}"] = {"model/c2f": m, "model/fine": m * 0.9 if i % 4 else m * 1.2}
        folds[f] = fold_result(errs)
    folds[2]["variants"]["v"]["per_mesh"]["f2-0"]["err"]["model/c2f"] = 3.0
    s = cv_summary(folds, "v:model/c2f")
    ref, other = s["rows"]["v:model/c2f"], s["rows"]["v:model/fine"]
    assert s["folds"] == {0: 40, 1: 40, 2: 40} and ref["meshes"] == 120
    all_ratios = [e["err"]["model/c2f"] for r in folds.values()
                  for e in r["variants"]["v"]["per_mesh"].values()]
    assert ref["median"] == pytest.approx(np.median(all_ratios))
    assert ref["worst_mesh"] == ["f2-0", 3.0] and ref["worst_fold"][0] == 2
    assert ref["better"] + ref["worse"] == 120 and not ref["adopt"]       # the reference itself
    assert (other["wins"], other["losses"]) == (91, 29)                    # 3 in 4 of the meshes
    assert other["p"] < 1e-6 and other["adopt"] and other["secs_median"] == 2.0
    assert not other["other_model"] and other["fold_wins"][0][0] > other["fold_wins"][0][1]
    text = format_markdown(s)
    assert "`v:model/c2f`" in text and "reference" in text and "fold 2" in text
    with pytest.raises(ValueError, match="no row"):
        cv_summary(folds, "v:nothing")


def test_a_model_that_wins_the_pool_but_loses_a_fold_is_not_adopted():
    """Two folds won on every mesh, the third lost on most: the pooled sign test is strong,
    but the fold lost says the trainings differ by luck as much as by recipe."""
    folds = {}
    for f in range(3):
        errs = {f"f{f}-{i}": ({"model/c2f": 0.9, "quarter/c2f": 0.7} if f < 2 else
                              {"model/c2f": 0.6, "quarter/c2f": 0.5 if i < 10 else 0.65})
                for i in range(40)}
        folds[f] = fold_result(errs, rows=("model/c2f", "quarter/c2f"))
    s = cv_summary(folds, "v:model/c2f")
    q = s["rows"]["v:quarter/c2f"]
    assert (q["wins"], q["losses"], q["other_model"]) == (90, 30, True) and q["p"] < 1e-6
    assert q["fold_wins"] == {0: [40, 0], 1: [40, 0], 2: [10, 30]} and not q["adopt"]
    assert q["worst_fold"][1] < s["rows"]["v:model/c2f"]["worst_fold"][1]   # only the fold lost
    assert "folds won 2 of 3" in format_markdown(s)


def test_a_variant_names_the_folds_model_and_a_cv_run_needs_fold_and_table(tmp_path):
    models = {"model": Path("m.pt"), "quarter": Path("q/m.pt")}
    assert variant_methods({"methods": ["identity", "model", "model:paper", "quarter"]}, "curvunet",
                           models) == ["identity", "curvunet@m.pt", "curvunet@m.pt:paper",
                                       "curvunet@q/m.pt"]
    assert is_knob("v:quarter/c2f") and is_knob("v:model/fine") and not is_knob("f:oracle/c2f")
    cfg = load_params(REPO / "params.yaml")
    assert _held_out(None, cfg) == frozenset()
    with pytest.raises(ValueError, match="needs both"):
        _held_out(tmp_path / "folds.csv", cfg)
    with pytest.raises(ValueError, match="needs both"):
        _held_out(None, load_params(REPO / "params.yaml", ["folds.hold_out=1"]))


def test_the_recipes_cv_variants_are_well_formed():
    cfg = load_params(REPO / "params.yaml", presets=["prior/params.yaml:cv"])
    variants = cfg.cv.variants
    assert variants and all(set(v) <= {"set", "methods", "modes"} for v in variants.values())
    vname, _, row = cfg.cv.reference.partition(":")
    method, _, mode = row.rpartition("/")
    assert method in variants[vname]["methods"] and mode in variants[vname]["modes"]
    folds = yaml.safe_load((REPO / "prior/params.yaml").read_text())
    assert folds["cv_folds"] == list(range(folds["folds"]["folds"]["k"]))


def write_folds(path, folds: dict, val=()) -> Path:
    """A folds table (the folds stage's CSV) of ``{name: fold}``, the names ``val`` in the val
    split."""
    lines = ["name,group,fold,split"] + [f"{n},{n},{f},{'val' if n in val else 'train'}"
                                         for n, f in folds.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_learning_curve_keeps_a_nested_seeded_share_of_the_other_folds(tmp_path):
    folds = write_folds(tmp_path / "folds.csv",
                        {f"m{i:02d}": (0 if i < 4 else 1 + i % 2) for i in range(24)},
                        val={"m22", "m23"})
    held = {f"m{i:02d}" for i in range(4)}
    assert training_exclusion(folds, 0) == held                   # all 20 others kept
    kept = {}
    for frac in (0.25, 0.5, 0.75):
        ex = training_exclusion(folds, 0, frac, seed=3)
        assert held <= ex and ex == training_exclusion(folds, 0, frac, seed=3)
        assert not ex & {"m22", "m23"}                             # validation untouched
        kept[frac] = {f"m{i:02d}" for i in range(22)} - ex          # of the 18 train models
        assert len(kept[frac]) == round(frac * 18)
    assert kept[0.25] < kept[0.5] < kept[0.75]                     # nested: only meshes added
    assert kept[0.5] != {f"m{i:02d}" for i in range(24)} - training_exclusion(folds, 0, 0.5, seed=4)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="train_fraction"):
            training_exclusion(folds, 0, bad)
    cfg = load_params(REPO / "params.yaml", ["folds.hold_out=0", "folds.train_fraction=0.25"])
    assert _held_out(folds, cfg, training=True) == training_exclusion(folds, 0, 0.25, cfg.seed)
    assert _held_out(folds, cfg) == held                          # the repair scores the fold
    with pytest.raises(ValueError, match="train_fraction"):
        _held_out(None, load_params(REPO / "params.yaml", ["folds.train_fraction=0.5"]),
                  training=True)


def test_cv_models_name_more_model_files_per_fold(tmp_path):
    (tmp_path / "f1").mkdir()
    (tmp_path / "f1" / "q.pt").write_bytes(b"x")
    (tmp_path / "m.pt").write_bytes(b"x")
    cfg = load_params(REPO / "params.yaml",
                      ["folds.hold_out=1", f"cv.models.quarter={tmp_path}/f{{fold}}/q.pt"])
    assert fold_model_files(tmp_path / "m.pt", cfg) == {"model": tmp_path / "m.pt",
                                                        "quarter": tmp_path / "f1" / "q.pt"}
    cfg = load_params(REPO / "params.yaml",
                      ["folds.hold_out=2", f"cv.models.quarter={tmp_path}/f{{fold}}/q.pt"])
    with pytest.raises(FileNotFoundError, match="quarter"):
        fold_model_files(tmp_path / "m.pt", cfg)
