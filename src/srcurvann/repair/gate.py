"""The probe gate: whether a mesh's holes get the image source, a scaled source, or Liepa's fill.

The probes (:mod:`srcurvann.repair.probe`) give the source's pooled error ratio to Liepa at each
gain. :func:`decide` is the policy, a pure function of those ratios, so replay tools
(``benchmarks/gate_replay.py``) call it instead of copying it; :func:`probe_gain` runs the probes
and applies it. Why the threshold carries a margin in curvature units: ``docs/results.md``,
"The probe gate".
"""
from __future__ import annotations

from srcurvann.repair.probe import probe_mesh
from srcurvann.repair.settings import RepairSettings
from srcurvann.roi.source import Scaled


def gate_threshold(threshold: float, margin: float, radius2: float | None,
                   liepa: float | None) -> float:
    """The pooled probe ratio a source must reach to pass: ``threshold - margin * radius2 /
    liepa`` (``liepa``, ``radius2`` from :func:`srcurvann.repair.probe.pooled_scale`).

    In errors: the source's total probe error must be below ``threshold`` times Liepa's by
    ``margin`` R^2 per truth point, R the probed hole's radius in the repair's frame (bounding-box
    diagonal 1). A bias dH of the target curvature over a hole of radius R moves its fill by about
    dH R^2 / 2, so a gain below ``margin`` R^2 per point is what a curvature bias of about
    ``2 margin`` would give: no evidence that the source knows the surface better than Liepa."""
    if margin <= 0 or liepa is None or radius2 is None or not liepa > 0:
        return float(threshold)
    return float(threshold) - float(margin) * float(radius2) / float(liepa)


def decide(ratios: dict, threshold: float, fallback: str, gains) -> float | None:
    """The gain a mesh gets from its pooled probe ratios ``ratios`` (gain -> ratio or None).

    The gain of ``gains`` with the lowest ratio when that ratio is at most ``threshold`` (ties:
    the lower gain); else the ``fallback``'s: 0 (the identity source) for ``identity``, None
    (Liepa's fill) for ``liepa``, and for ``probed`` 0 when the identity's own ratio (``ratios[0]``)
    passes the threshold, else None. 1 when no gain has a ratio (no probe could be made)."""
    wanted = {float(x) for x in gains}
    known = {g: r for g, r in ratios.items() if r is not None and g in wanted}
    if not known:
        return 1.0
    g, r = min(known.items(), key=lambda kv: (kv[1], kv[0]))
    if r <= threshold:
        return g
    if fallback == "identity":
        return 0.0
    r0 = ratios.get(0.0)
    return 0.0 if fallback == "probed" and r0 is not None and r0 <= threshold else None


def probe_gain(fill, vf, holes, source, s: RepairSettings) -> dict:
    """Probe ``source`` next to ``holes`` at every gain of ``s.probe_gains`` (and at 0 for the
    ``probed`` fallback) and :func:`decide`. Returns the
    :func:`~srcurvann.repair.probe.probe_mesh` record with ``gain`` (the decision) and
    ``threshold`` (what the probes were held to) added."""
    probed = [float(g) for g in s.probe_gains]
    if s.probe_fallback == "probed" and 0.0 not in probed:
        probed.append(0.0)
    res = probe_mesh(fill, vf, holes, {g: Scaled(source, g) for g in probed}, s)
    if not any(res["ratios"].get(float(g)) is not None for g in s.probe_gains):
        return {**res, "gain": 1.0}
    threshold = gate_threshold(s.probe_threshold, s.probe_margin, res["radius2"], res["liepa"])
    res["threshold"] = threshold
    return {**res, "gain": decide(res["ratios"], threshold, s.probe_fallback, s.probe_gains)}
