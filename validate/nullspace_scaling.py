#!/usr/bin/python3
"""Past the paper: force indeterminacy against N and mu, set against the
fluctuations between contact networks.

Usage: /usr/bin/python3 validate/nullspace_scaling.py JAMODE WORK_DIR OUT_DIR
                        [--scale smoke|quick|full] [--jobs J] [--report-only]

The paper's stated next step is how the null-space fluctuations scale with
N and mu. For each (N, mu) of the scale this takes compression-jammed
packings under the strict rule (the same ensembles as
validate/false_jamming.py, same files in WORK_DIR: a run made by either
script serves both, and missing ones are run here) and runs
`jamode nullspace` on each: the polytope of forces that balance the
packing's own contact network at its own pressure with f_n >= 0 and
|f_t| <= mu f_n, sampled by hit-and-run (10000 samples, 4 chains). Two
spreads of Sigma_hat_xy are compared:
  within one network   sd_null: the sd of Sigma_hat_xy over the polytope
                       of one packing (the force indeterminacy);
  between networks     sd_between: the sd of the DEM Sigma_hat_xy over the
                       packings of the ensemble (each its own network).
Writes to OUT_DIR:
  nullspace_packings.csv  one row per packing (N, mu, seed, N', N_c,
                          polytope dimension, sd_null, DEM value, its
                          percentile in the polytope)
  nullspace_summary.csv   one row per (N, mu): packings sampled, median and
                          quartiles of sd_null, sd_between, their ratio,
                          and the mean polytope dimension
  nullspace_fits.csv      per mu: the exponent of sd_null and of sd_between
                          against N (log-log least squares)
  nullspace_scaling.png   sd_null (median, quartiles) and sd_between against
                          N, one colour per mu; and the polytope dimension
                          per non-rattler against N (numbers drawn: .csv)
Scales: smoke (N = 16, mu = 0.1, 1 seed, dphi = 1e-3: a pipeline check);
quick (N = 16, mu = 0.1, 5 seeds); full (N = 16 at mu = 0.01, 0.1, 1 with
20 seeds; N = 32 at mu = 0.1, 1 with 10; N = 64 and 128 at mu = 0.1, 1
with 6).
Packings whose polytope has dimension 0 (unique forces) have sd_null = 0
and count as such; packings the sampler could not sample are listed with
their status and left out of the medians.
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402
from false_jamming import SCALES as FJ_SCALES, STRICT, file_name, mu_text, run_ensemble, \
    run_in, write_csv  # noqa: E402

import numpy as np  # noqa: E402

SCALES = {
    "smoke": [(16, 0.1, 1)],
    "quick": [(16, 0.1, 5)],
    "full": [(16, 0.01, 20), (16, 0.1, 20), (16, 1.0, 20), (32, 0.1, 10), (32, 1.0, 10),
             (64, 0.1, 6), (64, 1.0, 6), (128, 0.1, 6), (128, 1.0, 6)],
}
JAMMED = ("jammed_certified", "jammed_uncertified")
MU_COLOUR = {0.01: "tab:green", 0.1: "tab:blue", 1.0: "tab:red"}


def nullspace_rows(jamode, path):
    work_dir, name = os.path.split(os.path.abspath(path))
    done = run_in(jamode, ["nullspace", name, "--json"], work_dir, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"jamode nullspace {path}: exit {done.returncode}: {done.stderr.strip()}")
    return json.loads(done.stdout)


def quartiles(values):
    if not values:
        return math.nan, math.nan, math.nan
    q = np.percentile(values, [25, 50, 75])
    return float(q[0]), float(q[1]), float(q[2])


def plot(summary, out_dir):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    rows = []
    for mu in sorted({s["mu"] for s in summary}):
        sel = sorted((s for s in summary if s["mu"] == mu), key=lambda s: s["N"])
        n = np.array([s["N"] for s in sel], dtype=float)
        colour = MU_COLOUR.get(mu, "tab:gray")
        med = np.array([s["sd_null_median"] for s in sel])
        lo = np.array([s["sd_null_q1"] for s in sel])
        hi = np.array([s["sd_null_q3"] for s in sel])
        between = np.array([s["sd_between"] for s in sel])
        ax.errorbar(n, med, yerr=[med - lo, hi - med], marker="o", color=colour, capsize=3,
                    label=f"within a network (null space), $\\mu$ = {mu_text(mu)}")
        ax.plot(n, between, marker="s", linestyle="--", color=colour, fillstyle="none",
                label=f"between networks (ensemble), $\\mu$ = {mu_text(mu)}")
        bx.plot(n, [s["dimension_per_disk"] for s in sel], marker="o", color=colour,
                label=f"$\\mu$ = {mu_text(mu)}")
        rows += [dict(N=s["N"], mu=mu, sd_null_median=s["sd_null_median"],
                      sd_null_q1=s["sd_null_q1"], sd_null_q3=s["sd_null_q3"],
                      sd_between=s["sd_between"], dimension_per_disk=s["dimension_per_disk"])
                 for s in sel]
    if rows:
        # The guide starts on the sd_null of the mu sampled at the most sizes.
        best = max({r["mu"] for r in rows}, key=lambda m: sum(r["mu"] == m for r in rows))
        ref = sorted((r["N"], r["sd_null_median"]) for r in rows if r["mu"] == best)
        ns = np.array([p[0] for p in ref], dtype=float)
        if np.isfinite(ref[0][1]) and ref[0][1] > 0:
            ax.plot(ns, ref[0][1] * np.sqrt(ns[0] / ns), "k:", lw=1,
                    label=rf"$\propto N^{{-1/2}}$ (from $\mu$ = {mu_text(best)})")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("N")
    ax.set_ylabel(r"sd of $\hat\Sigma_{xy}$")
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    ax.set_title("Force indeterminacy against network-to-network spread", fontsize=9)
    bx.set_xscale("log", base=2)
    bx.set_xlabel("N")
    bx.set_ylabel("polytope dimension / N'")
    bx.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out_dir, "nullspace_scaling", rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jamode")
    ap.add_argument("work_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--scale", choices=sorted(SCALES), default="quick")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args()
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1 (got {args.jobs})")
    os.makedirs(args.work_dir, exist_ok=True)
    make_output_dir(args.out_dir)
    packings, summary = [], []
    for n, mu, count in SCALES[args.scale]:
        path = os.path.join(args.work_dir, file_name(args.scale, n, mu, STRICT[0]))
        if not args.report_only:
            run_ensemble(args.jamode, path, n, mu, count, STRICT[1],
                         FJ_SCALES[args.scale]["extra"], args.jobs)
        if not os.path.exists(path):
            print(f"missing: {path} (skipped)", file=sys.stderr)
            continue
        try:
            rows = [r for r in nullspace_rows(args.jamode, path) if r["status"] in JAMMED]
        except RuntimeError as e:
            if not args.report_only:
                raise
            print(f"skipped: {e}", file=sys.stderr)
            continue
        sampled = [r for r in rows if r["nullspace_status"] == "sampled" or r["dimension"] == 0]
        for r in rows:
            sd = 0.0 if r["dimension"] == 0 else r.get("sd_sigma_hat_xy", math.nan)
            packings.append(dict(N=n, mu=mu, seed=r["seed"], status=r["nullspace_status"],
                                 N_prime=r["N_prime"], N_c=r["N_c"], dimension=r["dimension"],
                                 sd_null=sd, dem_sigma_hat_xy=r["dem_sigma_hat_xy"],
                                 dem_percentile=r.get("dem_percentile", math.nan)))
        sds = [0.0 if r["dimension"] == 0 else r["sd_sigma_hat_xy"] for r in sampled]
        dem = [r["dem_sigma_hat_xy"] for r in rows]
        q1, med, q3 = quartiles(sds)
        between = float(np.std(dem, ddof=1)) if len(dem) > 1 else math.nan
        s = dict(N=n, mu=mu, packings=len(rows), sampled=len(sampled), sd_null_q1=q1,
                 sd_null_median=med, sd_null_q3=q3, sd_between=between,
                 ratio=med / between if between > 0 else math.nan,
                 dimension_mean=float(np.mean([r["dimension"] for r in rows])) if rows else math.nan,
                 dimension_per_disk=float(np.mean([r["dimension"] / r["N_prime"] for r in rows
                                                   if r["N_prime"] > 0])) if rows else math.nan)
        summary.append(s)
        print(f"N {n:3d} mu {mu_text(mu):>5}: {len(rows)} jammed, {len(sampled)} sampled; "
              f"sd_null median {med:.4f} (quartiles {q1:.4f}-{q3:.4f}), sd_between "
              f"{between:.4f}, ratio {s['ratio']:.3f}, dimension {s['dimension_mean']:.1f} "
              f"({s['dimension_per_disk']:.3f} per non-rattler)", flush=True)
    # Power laws against N per mu (least squares on log-log; two or more N).
    fits = []
    for mu in sorted({s["mu"] for s in summary}):
        sel = [s for s in summary if s["mu"] == mu]
        for q in ("sd_null_median", "sd_between"):
            pts = [(s["N"], s[q]) for s in sel if np.isfinite(s[q]) and s[q] > 0]
            if len(pts) >= 2:
                x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
                slope = float(np.polyfit(x, y, 1)[0])
                fits.append(dict(mu=mu, quantity=q, N_values=len(pts), exponent=slope))
                print(f"mu {mu_text(mu)}: {q} ~ N^{slope:.2f} over N = "
                      f"{', '.join(str(p[0]) for p in pts)}")
    write_csv(os.path.join(args.out_dir, "nullspace_fits.csv"), fits)
    write_csv(os.path.join(args.out_dir, "nullspace_packings.csv"), packings)
    write_csv(os.path.join(args.out_dir, "nullspace_summary.csv"), summary)
    if summary:
        plot(summary, args.out_dir)


if __name__ == "__main__":
    run_main(main)
