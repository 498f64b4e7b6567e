"""Cross-validation of the prior's recipe over source folds (issue 37): each fold's meshes are
repaired by a model that never saw the fold, and a knob is judged across meshes, not on a median.

The folds stage deals the selected models to ``k`` folds by source group
(:func:`srcurvann.dataset.split.source_folds`), so a fold's shapes are unlike the others'. For
fold ``f`` the recipe trains with ``folds.hold_out = f`` (its models' shards left out), and
:func:`fold_errors` repairs the fold's perforated meshes with every *variant* of ``cv.variants``:
a set of repair overrides and the rows it scores (``methods`` x ``modes`` as in
:mod:`srcurvann.repair.ratios`; the method ``model`` stands for the fold's model file, and each
name of ``cv.models`` for another file per fold: a learning curve's share, another seed). Every
variant scores Liepa alone with its own settings, so a ratio is always against the Liepa of the
same repair settings.

:func:`cv_summary` pools the folds: per row, the median ratio to Liepa per fold and over all
meshes, the meshes better and worse than Liepa, the worst fold (its median) and the worst mesh,
and the seconds per repair; and per row its comparison with ``cv.reference`` on the same meshes:
meshes where it wins, loses, and the one-sided sign test's p-value (:func:`sign_test`).
:func:`adopted` is the adoption rule: a row beats the reference on clearly more meshes than it
loses (p < 0.1 over at least 100 meshes) and its worst fold is no worse.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

MODEL = "model"          # the method name that stands for the fold's model file
BOUNDS = ("identity", "oracle", "offset_oracle")     # the floor and the ceilings: rows, never knobs


def fold_model_files(model, cfg) -> dict:
    """The model methods of one fold: ``model`` (the fold's model file) and each of
    ``cv.models`` (NAME -> path, ``{fold}`` replaced by ``folds.hold_out``), name -> path.

    Raises
    ------
    FileNotFoundError
        Naming the method and the path of a model file that does not exist.
    """
    from srcurvann.core.config import to_kwargs

    files = {MODEL: Path(model)}
    for name, path in to_kwargs(cfg.cv.models).items():
        files[name] = Path(str(path).format(fold=cfg.folds.hold_out))
    for name, path in files.items():
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no model file for the method '{name}'")
    return files


def variant_methods(variant: dict, arch: str, models: dict) -> list:
    """The ``ratio_table`` method specs of one variant, each model method (``models``: name ->
    path) replaced by ``ARCH@PATH``."""
    out = []
    for m in variant["methods"]:
        spec, sep, deform = str(m).partition(":")
        if spec in models:
            spec = f"{arch}@{models[spec]}"
        out.append(spec + sep + deform)
    return out


def _row_label(row: str, arch: str, models: dict) -> str:
    """A ``ratio_table`` row with the model files' paths put back as their method names."""
    for name, path in models.items():
        row = row.replace(f"{arch}@{path}", name)
    return row


def is_knob(key: str) -> bool:
    """Whether the rule judges row ``VARIANT:ROW``: every row but the floor and the ceiling."""
    return row_method(key) not in BOUNDS


def row_method(key: str) -> str:
    """The method of row ``VARIANT:METHOD[:DEFORM]/MODE``: ``model`` for ``v:model:paper/c2f``."""
    return key.partition(":")[2].rpartition("/")[0].partition(":")[0]


def fold_errors(data, names, model, *, cfg, params, presets=(), overrides=(), workers=None) -> dict:
    """Every variant's per-mesh errors on the meshes ``names`` of ``data``, repaired with the
    fold's ``model`` (and the files of ``cv.models``: :func:`fold_model_files`).

    Parameters
    ----------
    data : path-like
        A folder holding ``selected/`` and ``perforated/``.
    names : collection of str
        The fold's models (:func:`srcurvann.data.fold_models`).
    cfg : DictConfig
        The params (``cv.*``).
    params, presets, overrides
        How ``cfg`` was loaded; the repair settings of each variant are those plus
        ``repair.KEY=VALUE`` for each of its ``set``.

    Returns
    -------
    dict with ``names`` (the fold's meshes that ``data`` has), and per variant ``rows``,
    ``per_mesh`` (name -> ``{"err", "secs", "spike", "faces"}``, rows named with ``model``) and
    ``failed`` (name -> reason).
    """
    from srcurvann.core.config import to_kwargs
    from srcurvann.repair.ratios import ratio_table

    arch = cfg.cv.arch
    models = fold_model_files(model, cfg)
    out = {"names": sorted(names), "variants": {}}
    for vname, v in to_kwargs(cfg.cv.variants).items():
        unknown = set(v) - {"set", "methods", "modes"}
        if unknown or "methods" not in v:
            raise ValueError(f"cv.variants.{vname}: expected keys set, methods, modes (got "
                             f"{sorted(v)})")
        t = ratio_table(data, variant_methods(v, arch, models), modes=v.get("modes", ["c2f"]),
                        params=params, presets=presets,
                        overrides=[*overrides, *(f"repair.{s}" for s in v.get("set", []))],
                        workers=workers or cfg.cv.workers, scheduler=cfg.run.scheduler,
                        names=names)
        lab = {r: _row_label(r, arch, models) for r in t["rows"]}
        out["variants"][vname] = {
            "set": list(v.get("set", [])), "rows": [lab[r] for r in t["rows"]],
            "per_mesh": {n: {k: ({lab[r]: x for r, x in e.items()} if isinstance(e, dict) else e)
                             for k, e in t["per_mesh"][n].items()} for n in t["names"]},
            "failed": t["failed"]}
    return out


def sign_test(wins: int, losses: int) -> float:
    """One-sided sign test: the probability of at least ``wins`` wins in ``wins + losses`` fair
    coin flips (ties dropped). 1.0 when there is nothing to compare."""
    from scipy.stats import binomtest

    n = int(wins) + int(losses)
    return 1.0 if n == 0 else float(binomtest(int(wins), n, 0.5, alternative="greater").pvalue)


def fold_ratios(folds: dict) -> tuple[dict, dict, dict, dict]:
    """The per-mesh figures of the folds' :func:`fold_errors` (``{fold: result}``), pooled:
    ``(ratio, secs, fold_of, failed)``, with ``ratio`` and ``secs`` ``{VARIANT:ROW: {mesh:
    value}}`` (the hole error over Liepa's, the repair's seconds), ``fold_of`` ``{mesh: fold}``
    and ``failed`` ``{mesh: reason}``."""
    ratio, secs, fold_of, failed = {}, {}, {}, {}
    for f, res in sorted(folds.items(), key=lambda kv: int(kv[0])):
        for vname, v in res["variants"].items():
            failed.update({n: f"{vname}: {why}" for n, why in v["failed"].items()})
            for n, e in v["per_mesh"].items():
                fold_of[n] = int(f)
                for row in v["rows"]:
                    if row == "liepa":
                        continue
                    key = f"{vname}:{row}"
                    ratio.setdefault(key, {})[n] = e["err"][row] / max(e["err"]["liepa"], 1e-300)
                    secs.setdefault(key, {})[n] = e["secs"][row]
    return ratio, secs, fold_of, failed


def cv_summary(folds: dict, reference: str, *, min_meshes: int = 100, p_max: float = 0.1) -> dict:
    """Pool the folds' :func:`fold_errors` (``{fold: result}``) into one table (module notes).

    Returns
    -------
    dict with ``rows`` (``VARIANT:ROW`` -> figures: ``median``, ``better``, ``worse``, ``meshes``,
    ``per_fold`` (fold -> median), ``worst_fold`` (fold, median), ``worst_mesh`` (name, ratio),
    ``secs_median``, ``secs_max``, and against the reference ``wins``, ``losses``, ``p``,
    ``fold_wins`` (fold -> [wins, losses]), ``other_model`` (its method is another model file
    than the reference's: a comparison of trainings), ``adopt``: the rule's verdict, for rows of the fold's model only: the identity and the
    oracle are the floor and the ceiling, not knobs), ``reference``, ``folds`` (fold -> meshes scored) and ``failed`` (name -> reason).
    """
    ratio, secs, fold_of, failed = fold_ratios(folds)
    if reference not in ratio:
        raise ValueError(f"cv.reference '{reference}' is no row of the variants (rows: "
                         f"{sorted(ratio)})")
    ref = ratio[reference]
    fold_ids = sorted(set(fold_of.values()))
    ref_folds = _fold_medians(ref, fold_of, fold_ids)
    rows = {}
    for key, r in ratio.items():
        names = sorted(r)
        x = np.array([r[n] for n in names])
        per_fold = _fold_medians(r, fold_of, fold_ids)
        wf = max(per_fold, key=lambda f: per_fold[f])
        worst = names[int(np.argmax(x))]
        common = [n for n in names if n in ref]
        fold_wins = {f: [sum(r[n] < ref[n] * (1 - 1e-9) for n in common if fold_of[n] == f),
                         sum(r[n] > ref[n] * (1 + 1e-9) for n in common if fold_of[n] == f)]
                     for f in per_fold}
        wins = sum(w for w, _ in fold_wins.values())
        losses = sum(l for _, l in fold_wins.values())
        p = sign_test(wins, losses)
        other = row_method(key) != row_method(reference)
        rows[key] = {"median": float(np.median(x)), "better": int((x < 1 - 1e-9).sum()),
                     "worse": int((x > 1 + 1e-9).sum()), "meshes": len(names),
                     "per_fold": per_fold, "worst_fold": [wf, per_fold[wf]],
                     "worst_mesh": [worst, float(r[worst])],
                     "secs_median": float(np.median([secs[key][n] for n in names])),
                     "secs_max": float(max(secs[key][n] for n in names)),
                     "wins": int(wins), "losses": int(losses), "p": p,
                     "fold_wins": {f: [int(w), int(l)] for f, (w, l) in fold_wins.items()},
                     "other_model": other,
                     "adopt": (key != reference and is_knob(key)
                               and adopted(wins, losses, p, per_fold, ref_folds, meshes=len(common),
                                           min_meshes=min_meshes, p_max=p_max,
                                           fold_wins=fold_wins if other else None))}
    return {"rows": rows, "reference": reference,
            "folds": {f: sum(1 for n in fold_of if fold_of[n] == f) for f in fold_ids},
            "failed": failed}


def _fold_medians(r: dict, fold_of: dict, fold_ids) -> dict:
    return {f: float(np.median([x for n, x in r.items() if fold_of[n] == f]))
            for f in fold_ids if any(fold_of[n] == f for n in r)}


def adopted(wins: int, losses: int, p: float, per_fold: dict, ref_folds: dict, *, meshes: int,
            min_meshes: int = 100, p_max: float = 0.1, fold_wins: dict | None = None) -> bool:
    """The adoption rule: over at least ``min_meshes`` meshes scored by both (``meshes``; a
    tie, a mesh the knob leaves as it was, is no evidence either way), more wins than losses at
    sign-test ``p < p_max``, and a worst fold no worse than the reference's.

    A row repaired by another model file (``fold_wins``: fold -> [wins, losses]) must also win
    more meshes than it loses in every fold: one training run serves all of a fold's meshes, so
    its luck moves them together, and the meshes of a fold are not independent evidence about
    the recipe that trained it (the sign test's p then overstates it)."""
    return (meshes >= min_meshes and wins > losses and p < p_max
            and max(per_fold.values()) <= max(ref_folds.values()) + 1e-12
            and (fold_wins is None or all(w > l for w, l in fold_wins.values())))


def format_markdown(summary: dict) -> str:
    """The CV table as Markdown: one line per row, the reference first."""
    folds = list(summary["folds"])
    ref = summary["reference"]
    head = ("| row | median | better / worse | " + " | ".join(f"fold {f}" for f in folds)
            + " | worst fold | worst mesh | s median (max) | vs reference: wins / losses, p | adopt |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    keys = [ref] + sorted(k for k in summary["rows"] if k != ref)
    for k in keys:
        r = summary["rows"][k]
        fold_cells = " | ".join(f"{r['per_fold'].get(f, float('nan')):.3f}" for f in folds)
        cmp = "reference" if k == ref else f"{r['wins']} / {r['losses']}, {r['p']:.3g}"
        if k != ref and r.get("other_model"):
            won = sum(w > l for w, l in r["fold_wins"].values())
            cmp += f"; folds won {won} of {len(r['fold_wins'])}"
        verdict = "–" if k == ref or not is_knob(k) else \
            ("yes" if r["adopt"] else "no")
        lines.append(
            f"| `{k}` | {r['median']:.3f} | {r['better']} / {r['worse']} of {r['meshes']} | "
            f"{fold_cells} | {r['worst_fold'][1]:.3f} (fold {r['worst_fold'][0]}) | "
            f"{r['worst_mesh'][1]:.3f} ({r['worst_mesh'][0]}) | {r['secs_median']:.2f} "
            f"({r['secs_max']:.1f}) | {cmp} | {verdict} |")
    sizes = ", ".join(f"fold {f}: {n}" for f, n in summary["folds"].items())
    lines.append(f"\nMeshes per fold: {sizes}. Ratios are hole-region errors against Liepa alone "
                 "under the same repair settings; `adopt`: wins on clearly more meshes than it "
                 "loses (one-sided sign test p < 0.1, over at least 100 meshes, ties counted as no "
                 "evidence) and no worse worst fold, and a row of another model file wins more "
                 "meshes than it loses in every fold (its training is one draw per fold); the "
                 "identity and oracle rows are the floor and the ceiling.")
    if summary["failed"]:
        lines.append("\nFailed: " + "; ".join(f"{n} ({why})" for n, why in
                                              sorted(summary["failed"].items())))
    return "\n".join(lines) + "\n"


def read_folds(paths) -> dict:
    """``{fold: fold_errors result}`` from the cv_repair stage's JSON files."""
    import json

    out = {}
    for p in paths:
        d = json.loads(Path(p).read_text())
        out[int(d["fold"])] = d
    return out
