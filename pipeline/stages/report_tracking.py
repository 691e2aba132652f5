"""Stage ``report_tracking``: track error and segment-boundary F1 against the sim ground truth.

Per log kind (play, hand, hand_shifted, hand_ood; from the groundtruth scene meta): ``median_px``,
``within_3px`` (fraction of frames), ``n_frames`` over the ground-truth-visible frames of every
log of that kind, plus ``debiased_median_px`` (each log's constant offset removed: tracking apart from pointing)
and ``boundary_f1`` (play segment boundaries vs primitive switches within
+-``tol_steps``; micro-averaged over logs). Logs without ground truth are counted and skipped.
Goals (issue 4): median <= 1 px, within_3px >= 0.95 per kind, boundary_f1 >= 0.9.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.stages._plot import png_array, pyplot
from pipeline.stage import STAGES, Stage
from pipeline.tracking.scoring import LOG_KINDS, f1, log_kind, match_boundaries, track_errors, true_switches
from schemas.artefact import Artefact
from schemas.layouts import REPORT


@dataclass(frozen=True)
class ReportTrackingParams:
    tol_steps: int = 2  # boundary match tolerance, frames
    within_px: float = 3.0  # the "within" threshold, px
    plot: bool = True  # add a PNG of the error distributions

    def __post_init__(self):
        check(self.tol_steps >= 0, f"tol_steps must be >= 0, got {self.tol_steps}")
        check(self.within_px > 0, f"within_px must be > 0, got {self.within_px}")


def _r(v, n=3):
    return None if v is None else round(float(v), n)


def score(p: ReportTrackingParams, tracks: dict, segments: dict, gts: dict, points: dict) -> tuple[dict, dict]:
    errs: dict[str, list[np.ndarray]] = {k: [] for k in LOG_KINDS}
    debiased: dict[str, list[np.ndarray]] = {k: [] for k in LOG_KINDS}
    q_errs: dict[str, list[float]] = {k: [] for k in LOG_KINDS}
    counts = {k: [0, 0, 0] for k in LOG_KINDS}  # tp, fp, fn
    n_logs = {k: 0 for k in LOG_KINDS}
    skipped = []
    for lid, tr in sorted(tracks.items()):
        gt = gts.get(lid)
        cam = tr.meta.get("camera", "external")
        if gt is None or f"px/{cam}" not in gt.arrays or f"visible/{cam}" not in gt.arrays:
            skipped.append(lid[:12])
            continue
        kind = log_kind(tr.meta.get("kind", "play"), gt.meta.get("scene") or {})
        n_logs[kind] += 1
        gt_px = gt.arrays[f"px/{cam}"]
        errs[kind].append(track_errors(tr.arrays["xy_px"], gt_px, gt.arrays[f"visible/{cam}"]))
        debiased[kind].append(track_errors(tr.arrays["xy_px"], gt_px, gt.arrays[f"visible/{cam}"], debias=True))
        pt = points.get(lid)
        if pt is not None and 0 <= int(pt.meta["frame"]) < len(gt_px):
            g = gt_px[int(pt.meta["frame"])]
            if np.isfinite(g).all():
                q_errs[kind].append(float(np.hypot(pt.meta["x_px"] - g[0], pt.meta["y_px"] - g[1])))
        seg = segments.get(lid)
        if seg is not None and "primitive_index" in gt.arrays:
            pred = seg.arrays["bounds"][1:, 0].tolist()
            tp, fp, fn = match_boundaries(pred, true_switches(gt.arrays["primitive_index"]), p.tol_steps)
            for i, v in enumerate((tp, fp, fn)):
                counts[kind][i] += v
    per_kind = {}
    for k in LOG_KINDS:
        e = np.concatenate(errs[k]) if errs[k] else np.zeros(0)
        ed = np.concatenate(debiased[k]) if debiased[k] else np.zeros(0)
        per_kind[k] = {
            "n_logs": n_logs[k], "n_frames": int(e.size),
            "median_px": _r(np.median(e)) if e.size else None,
            "within_3px": _r((e <= p.within_px).mean(), 4) if e.size else None,
            "p90_px": _r(np.percentile(e, 90)) if e.size else None,
            "debiased_median_px": _r(np.median(ed)) if ed.size else None,  # each log's mean offset removed
            "query_median_px": _r(np.median(q_errs[k])) if q_errs[k] else None,
            "boundary_f1": _r(f1(*counts[k]), 4), "boundary_tp_fp_fn": counts[k],
        }
    out = {"per_kind": per_kind, "boundary_f1": per_kind["play"]["boundary_f1"], "skipped_logs": skipped,
           "within_px": p.within_px, "tol_steps": p.tol_steps,
           "goals": {"median_px": 1.0, "within_3px": 0.95, "boundary_f1": 0.9}}
    out.update({k: v for k, v in per_kind.items()})  # flat: report["play"]["median_px"]
    return out, errs


def markdown(rep: dict) -> str:
    lines = ["| log kind | logs | frames | median px | within 3 px | p90 px | query px | debiased median px | boundary F1 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for k in LOG_KINDS:
        r = rep["per_kind"][k]
        if not r["n_logs"]:
            continue
        lines.append(f"| {k} | {r['n_logs']} | {r['n_frames']} | {r['median_px']} | {r['within_3px']} | "
                     f"{r['p90_px']} | {r['query_median_px']} | {r['debiased_median_px']} | {r['boundary_f1']} |")
    lines.append(f"\nboundary F1 (play, +-{rep['tol_steps']} steps): {rep['boundary_f1']}. Goals: median <= 1 px, "
                 f">= 95% within 3 px, F1 >= 0.9.")
    if rep["skipped_logs"]:
        lines.append(f"Skipped (no ground truth): {len(rep['skipped_logs'])} log(s).")
    return "\n".join(lines)


def plot_png(errs: dict) -> np.ndarray:
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(5, 3), dpi=80)
    for k, es in errs.items():
        e = np.concatenate(es) if es else np.zeros(0)
        if e.size:
            ax.plot(np.sort(e), np.arange(1, e.size + 1) / e.size, label=f"{k} (n={e.size})")
    ax.axvline(3.0, color="grey", ls=":")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("track error, px")
    ax.set_ylabel("fraction of visible frames")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return png_array(fig)


render = markdown  # the report's Markdown from its JSON alone (`hand report NAME --from FILE.json`)


def run(p: ReportTrackingParams, inputs) -> Artefact:
    rep, errs = score(p, inputs.get("track") or {}, inputs.get("segment") or {}, inputs.get("groundtruth") or {},
                      inputs.get("point") or {})
    arrays = {"png": plot_png(errs)} if p.plot and any(errs.values()) else {}
    return REPORT.artefact(arrays, {"json": rep, "markdown": markdown(rep)})


STAGE = STAGES.add(Stage("report_tracking", 1, ReportTrackingParams, REPORT, run, doc=__doc__.splitlines()[0]))
