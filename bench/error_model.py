#!/usr/bin/env python3
"""The error model of the error budget (not a test): fits the field's error at the visible
points against light count, the TF's optical depth per field cell, precision and the
field sampling rule on the trade study's measurements (docs/tradeoff.json, written by
bench/bench_tradeoff.py against the reference renderer), compares the fit with the
coefficients the core holds (core.error_model(), Rendering/Core/ErrorBudget.cpp), and
checks the budget (core.choose_field_setting) against the measured error on the CT and
the MR: for each requested error it computes the chosen field, measures its error at the
scene's visible points against the reference's gather (the study's cached points) and
the image's PSNR against the study's cached reference image.

The model (Rendering/Core/shadowless/ErrorBudget.h):

    e = sqrt( (A_s tau^P)^2 + (B N^-Q)^2 ) + E16 [float16]

A_s and P fitted in log space (scipy least squares), then made conservative: A_s is
scaled by the 90th percentile of measured / predicted, so that the prediction bounds 90%
of the measured points. The light term is not fitted: from 12 lights up the study's
visible error does not resolve the light count (the surface term dominates), so B and Q
come from the light-count convergence of the opaque phantom against 1024 lights
(algorithm.md 5.5: 15.5% at 6 lights, 8.3% at 12, 3.5% at 24, 0.90% at 72, 0.29% at 162,
0.05% at 512), B N^-Q through 6 and 72 lights: LIGHT_TERM below.

Writes OUT/tradeoff-error-model.json and OUT/tradeoff-error-model.md (bench_tradeoff.py's
report includes the .md as the section "The error model and the budget").

Usage:  .venv/bin/python bench/error_model.py [--json docs/tradeoff.json] [--out docs]
            [--cache out/bench-tradeoff] [--no-check]
"""
import argparse
import json
import pathlib
import sys
import time
import types

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import bench_tradeoff as bt  # noqa: E402

BUDGETS = [0.5, 0.3, 0.2, 0.15, 0.1, 0.01]
SAMPLINGS = ["slab-entry", "entry-exit-mean"]
CHECK_SCENES = ["ct-bone", "ct-skin", "mr"]
CONSERVATIVE_QUANTILE = 0.9
#: (B, Q): 15.5% at 6 lights and 0.90% at 72 (algorithm.md 5.5, opaque phantom).
LIGHT_Q = float(np.log(0.155 / 0.009) / np.log(72 / 6))
LIGHT_TERM = (0.155 * 6 ** LIGHT_Q, LIGHT_Q)


def model_rows(rows):
    """The rows that vary only the field's knobs: F0 0, masked trilinear, measured error."""
    return [r for r in rows if r["knob"] not in ("reference",) and r.get("f0", 0) == 0
            and r.get("interpolation") == "masked-trilinear" and r.get("sampling") in ("slab-entry", "entry-exit-mean")
            and np.isfinite(r.get("err_surface", np.nan)) and r["err_surface"] > 0]


def predict(x, lights, tau, eem, f16):
    a_se, a_eem, p, b, q, e16 = x
    a = np.where(eem, a_eem, a_se)
    return np.sqrt((a * tau ** p) ** 2 + (b * lights ** -q) ** 2) + e16 * f16


def fit(rs):
    from scipy.optimize import least_squares

    lights = np.array([r["lights"] for r in rs], float)
    tau = np.array([r["optical_depth"] for r in rs], float)
    eem = np.array([r["sampling"] == "entry-exit-mean" for r in rs])
    f16 = np.array([r["precision"] == "float16" for r in rs], float)
    err = np.array([r["err_surface"] for r in rs], float)

    def full(x):
        return np.concatenate([x, LIGHT_TERM, [0.0]])

    def residual(x):
        return np.log(predict(full(x), lights, tau, eem, 0.0)) - np.log(err)

    sol = least_squares(residual, x0=[0.3, 0.1, 1.0], bounds=([1e-4, 1e-4, 0.05], [10, 10, 4]))
    x = full(sol.x)
    # Float16: the mean extra error of the float16 rows over their float32 twins.
    twins = []
    for r in rs:
        if r["precision"] == "float16":
            t = next((u for u in rs if u["scene"] == r["scene"] and u["precision"] == "float32"
                      and all(u[k] == r[k] for k in ("lights", "field_scale", "sampling"))), None)
            if t:
                twins.append(r["err_surface"] - t["err_surface"])
    # At least float16's own rounding (2^-11 relative), which the study's 3 digits do not resolve.
    x[5] = max(float(np.mean(twins)) if twins else 0.0, 2.0 ** -11)
    ratio = err / predict(x, lights, tau, eem, f16)
    k = float(np.quantile(ratio, CONSERVATIVE_QUANTILE))
    cons = x.copy()
    cons[0] *= k
    cons[1] *= k
    ratio_c = err / predict(cons, lights, tau, eem, f16)
    return dict(fit=x.tolist(), conservative=cons.tolist(), scale=k, points=len(rs), twins=len(twins),
                ratio=dict(median=float(np.median(ratio)), min=float(ratio.min()), max=float(ratio.max())),
                ratio_conservative=dict(median=float(np.median(ratio_c)), min=float(ratio_c.min()),
                                        max=float(ratio_c.max()), share_bounded=float(np.mean(ratio_c <= 1.0))),
                rms_log_residual=float(np.sqrt(np.mean(np.log(ratio) ** 2))))


def core_coefficients(core):
    m = core.error_model()
    return [m["slab_entry_a"], m["entry_exit_mean_a"], m["p"], m["b"], m["q"], m["float16"]]


def per_point(rs, x):
    out = []
    for r in rs:
        pred = float(predict(np.array(x), np.array([r["lights"]], float), np.array([r["optical_depth"]]),
                             np.array([r["sampling"] == "entry-exit-mean"]),
                             np.array([float(r["precision"] == "float16")]))[0])
        out.append(dict(scene=r["scene"], label=r["label"], lights=r["lights"], field_scale=r["field_scale"],
                        precision=r["precision"], sampling=r["sampling"], optical_depth=r["optical_depth"],
                        measured=r["err_surface"], predicted=pred, precompute_s=r["precompute_s"],
                        cells=int(np.prod(r["field_dims"]))))
    return out


def cost_fit(rs):
    """Precompute seconds against lights x cells (the budget's cost model), log-log slope and r."""
    x = np.log([r["lights"] * np.prod(r["field_dims"]) for r in rs if r["precompute_s"] > 0])
    y = np.log([r["precompute_s"] for r in rs if r["precompute_s"] > 0])
    slope, icpt = np.polyfit(x, y, 1)
    return dict(slope=float(slope), r=float(np.corrcoef(x, y)[0, 1]), points=int(len(x)))


def check_budget(core, scenes, info, cache, log):
    """Predicted against measured error for each budget on each scene."""
    args = types.SimpleNamespace(reference_directions=info["reference_directions"], size=info["size"])
    out = []
    for s in scenes:
        surface, _, ref_surface, _ = bt.scene_points(core, s, args, cache, log)
        ref_img, _ = bt.reference_image(core, s, s["angles"][0], info["size"], args, cache)
        kw = {k: v for k, v in bt.tf_kwargs(s).items() if k != "color"}
        done = {}
        for sampling, budget in ((a, b) for a in SAMPLINGS for b in BUDGETS):
            c = core.choose_field_setting(s["volume"], budget, sampling=sampling, **kw)
            key = (c["lights"], c["field_scale"], c["precision"], 0.0, sampling)
            if key not in done:  # budgets that choose the same setting share its measurement
                field = bt.compute_field(core, s, key, {})
                img, _ = bt.render(core, s, field, s["angles"][0], info["size"],
                                   dict(interpolation="masked-trilinear", sd=0.5), {})
                done[key] = (field, bt.field_error(field, ref_surface, surface, "masked-trilinear"),
                             bt.compare(img, ref_img))
            field, measured, m = done[key]
            out.append(dict(scene=s["name"], budget=budget, lights=c["lights"], field_scale=c["field_scale"],
                            precision=c["precision"], sampling=sampling, met_predicted=c["met"],
                            predicted=c["predicted_field_error"], measured=measured, psnr=m["psnr"], ssim=m["ssim"],
                            precompute_s=field.seconds, bytes=int(field.bytes)))
            log(f"  {s['name']} {sampling} budget {budget:.0%}: {c['lights']} lights, scale {c['field_scale']:g}, {c['precision']}: "
                f"predicted {c['predicted_field_error']:.3f} measured {measured:.3f} (PSNR {m['psnr']:.1f})")
    return out


def write_md(result, path):
    f = result["fit"]
    names = ["A (slab-entry)", "A (entry-exit-mean)", "P", "B", "Q", "E16"]
    lines = ["## The error model and the budget", "",
             "Written by `bench/error_model.py` from this study's JSON (the field's error at the visible points "
             "against the reference's gather, the rows of F0 0 and masked trilinear: "
             f"{f['points']} points over the scenes). The model (Rendering/Core/shadowless/ErrorBudget.h):", "",
             "    e = sqrt( (A_s tau^P)^2 + (B N^-Q)^2 ) + E16 [float16]", "",
             "tau the TF's optical depth per field cell (`core.optical_depth_per_cell`: the opacity-weighted mean "
             "of -ln(1 - a) over the volume's points, a the step-corrected opacity of one cell), N the lights. "
             f"A_s and P fitted in log space, then A_s scaled by the {CONSERVATIVE_QUANTILE:.0%} quantile of "
             f"measured / predicted (x{f['scale']:.2f}) so that the prediction bounds most points. B and Q are "
             "not fitted: from 12 lights up the visible error here does not resolve the light count (the surface "
             "term dominates), so they are the light-count convergence of the opaque phantom against 1024 lights "
             "(algorithm.md 5.5: 15.5% at 6 lights, 0.90% at 72), a conservative light-set error:", "",
             "| coefficient | fit | conservative (the core's) | core.error_model() |", "|---|---|---|---|"]
    for n, a, b, c in zip(names, f["fit"], f["conservative"], result["core"]):
        lines.append(f"| {n} | {a:.4g} | {b:.4g} | {c:.4g} |")
    rc, r = f["ratio_conservative"], f["ratio"]
    lines += ["", f"Measured / predicted over the points: fit median {r['median']:.2f} (range {r['min']:.2f} to "
              f"{r['max']:.2f}, rms log residual {f['rms_log_residual']:.2f}); conservative median {rc['median']:.2f} "
              f"(range {rc['min']:.2f} to {rc['max']:.2f}), {rc['share_bounded']:.0%} of the points at or under the "
              f"prediction. Float16's extra error, from {f['twins']} float16 / float32 pairs: {f['fit'][5]:.2g} (at least "
              "2^-11, float16's rounding).", "",
              f"Cost model: precompute seconds against lights x field cells, log-log slope "
              f"{result['cost']['slope']:.2f}, correlation {result['cost']['r']:.2f} ({result['cost']['points']} "
              "fields; the fixed costs of small fields flatten the slope).", "",
              "Optical depth per cell of each scene (field scale 1 / 0.5 / 0.25):", "",
              "| scene | tau at 1 | tau at 0.5 | tau at 0.25 |", "|---|---|---|---|"]
    for scene, t in result["tau"].items():
        lines.append(f"| {scene} | " + " | ".join(f"{t.get(str(k), float('nan')):.3f}" for k in (1.0, 0.5, 0.25)) + " |")
    if result.get("check"):
        lines += ["", "**The budget against the measurement** (`core.choose_field_setting` for each sampling rule; the chosen field computed and its error measured at the visible points against the "
                  "reference's gather; PSNR of the fused image against the reference image, first angle):", "",
                  "| scene | sampling | max error | chosen | predicted | measured | met | PSNR dB | precompute s | field MiB |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for c in result["check"]:
            met = "yes" if c["measured"] <= c["budget"] else "no"
            if not c["met_predicted"]:
                met += " (none predicted to meet it: the most accurate)"
            lines.append(f"| {c['scene']} | {c['sampling']} | {c['budget']:.0%} | {c['lights']} lights, scale {c['field_scale']:g}, "
                         f"{c['precision']} | {c['predicted']:.3f} | {c['measured']:.3f} | {met} | {c['psnr']:.1f} | "
                         f"{c['precompute_s']:.2f} | {c['bytes'] / 2**20:.2f} |")
    lines += ["", "Per point (measured against the conservative prediction):", "",
              "| scene | configuration | tau | measured | predicted |", "|---|---|---|---|---|"]
    for p in result["points"]:
        lines.append(f"| {p['scene']} | {p['label']} | {p['optical_depth']:.3f} | {p['measured']:.3f} | "
                     f"{p['predicted']:.3f} |")
    path.write_text("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=str(ROOT / "docs" / "tradeoff.json"))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--cache", default=str(ROOT / "out" / "bench-tradeoff"))
    ap.add_argument("--no-check", action="store_true")
    args = ap.parse_args()
    from shadowless import core

    t0 = time.time()
    study = json.loads(pathlib.Path(args.json).read_text())
    rs = model_rows(study["rows"])
    f = fit(rs)
    log = lambda m: print(m, flush=True)
    log(f"fit on {f['points']} points: {f['fit']}; conservative x{f['scale']:.2f}: {f['conservative']}")
    result = dict(fit=f, core=core_coefficients(core), cost=cost_fit(rs), points=per_point(rs, f["conservative"]))
    log(f"core.error_model(): {result['core']}")
    result["tau"] = {}
    for r in rs:
        result["tau"].setdefault(r["scene"], {})[str(float(r["field_scale"]))] = r["optical_depth"]
    if not args.no_check:
        info = dict(reference_directions=int(study["info"].get("reference_directions", 64)), size=study["info"]["size"])
        bt.set_defaults(core)
        scenes = bt.load_scenes([s for s in CHECK_SCENES if s in study["info"]["scenes"]], False)
        result["check"] = check_budget(core, scenes, info, pathlib.Path(args.cache), log)
    result["seconds"] = time.time() - t0
    out = pathlib.Path(args.out)
    (out / "tradeoff-error-model.json").write_text(json.dumps(result, indent=1) + "\n")
    write_md(result, out / "tradeoff-error-model.md")
    log(f"wrote {out / 'tradeoff-error-model.md'} in {result['seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
