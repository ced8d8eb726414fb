#!/usr/bin/python3
"""FIRE against the faithful default on the same seeds: ensemble means and packings.

Usage: /usr/bin/python3 validate/fire_vs_default.py JAMODE FIRE_DIR OUT_DIR
                        DEFAULT_DIR [DEFAULT_DIR ...]

FIRE (`--integrator fire`, SPEC's labelled fast mode) certifies every packing
under the strict rule, but its inertial path is not the overdamped one, so
from the same random start it can reach another frictional packing. This
study asks whether that changes what the paper measures. For every ensemble
file fire_X of FIRE_DIR (validate/paper_figures.py --scale fire128 names its
files so) whose X is in one of the DEFAULT_DIRs (the first that has it; the
file names of paper_figures.py and false_jamming.py), it sets the two side by
side:
  - over the jammed packings of each (`jamode analyze --json`): mean ± se of
    phi_J, z and Sigma_hat_xy, and of gamma_J for shear; the difference
    FIRE - default with its standard error sqrt(se_a^2 + se_b^2) and the
    difference in those units; the fraction of packings jammed;
  - seed by seed (`jamode compare --json`): how many pairs reach the same
    non-rattler contact network, a different one, or one side unjammed, and
    the mean Delta r and Delta Sigma_hat_xy of the pairs;
  - the mean wall seconds per packing of each from the records, and their
    ratio (the two files may have been made on differently loaded machines:
    the ratio is indicative, validate/results/bench_protocol measures it).
Writes into OUT_DIR: means.csv (a row per file pair and quantity), pairs.csv
(a row per file pair), fire_vs_default.png (the differences in units of their
standard error, and the wall-time ratios) and fire_vs_default.md (the tables).
Exits 1 if no file pair is found or jamode fails, 2 on bad arguments.
"""
import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402
from paper_figures import Analysis, JAMMED, jamode_json, read_records, write_csv  # noqa: E402

import numpy as np  # noqa: E402

PREFIX = "fire_"


def quantities(protocol):
    return ["phi_J", "gamma_J", "z", "Sigma_hat_xy"] if protocol == "shear" else \
        ["phi_J", "z", "Sigma_hat_xy"]


def file_pairs(fire_dir, default_dirs):
    """[(name, fire path, default path)] sorted by name."""
    out = []
    for f in sorted(os.listdir(fire_dir)):
        if not (f.startswith(PREFIX) and f.endswith(".h5")):
            continue
        x = f[len(PREFIX):]
        if not (x.startswith("cj") or x.startswith("sj")):
            continue
        for d in default_dirs:
            if os.path.exists(os.path.join(d, x)):
                out.append((x, os.path.join(fire_dir, f), os.path.join(d, x)))
                break
    return out


def wall_per_packing(path):
    walls = [w for _, w, _ in read_records(path) if math.isfinite(w)]
    return float(np.mean(walls)) if walls else math.nan


def side(an, path, q):
    g = an.group_of(os.path.basename(path))
    r = an.quantity(g["group"], q) if g else None
    if not r or not r["n"]:
        return dict(n=0, mean=math.nan, se=math.nan)
    return dict(n=int(r["n"]), mean=float(r["mean"]), se=float(r["se"]))


def jammed_fraction(path):
    rec = read_records(path)
    return (sum(s in JAMMED for s, _, _ in rec), len(rec))


def compare_one(jamode, name, fire, default):
    an_default = Analysis(jamode_json(jamode, ["analyze", os.path.basename(default)],
                                      os.path.dirname(default)))
    an_fire = Analysis(jamode_json(jamode, ["analyze", os.path.basename(fire)],
                                   os.path.dirname(fire)))
    protocol = "shear" if name.startswith("sj") else "compress"
    rows = []
    for q in quantities(protocol):
        a, b = side(an_default, default, q), side(an_fire, fire, q)
        diff = b["mean"] - a["mean"]
        se = math.sqrt(a["se"] ** 2 + b["se"] ** 2) if a["n"] > 1 and b["n"] > 1 else math.nan
        rows.append(dict(file=name, quantity=q, default_n=a["n"], default_mean=a["mean"],
                         default_se=a["se"], fire_n=b["n"], fire_mean=b["mean"], fire_se=b["se"],
                         difference=diff, difference_se=se,
                         difference_in_se=diff / se if se > 0 else math.nan))
    cmp = jamode_json(jamode, ["compare", default, fire], os.path.dirname(default))
    t1 = {r["category"]: int(r["count"]) for r in cmp.get("table1", [])}

    def delta(q):
        for r in cmp.get("deltas", []):
            if r["quantity"] == q and r["pairs"] == "all":
                return float(r["mean"]), int(r["n"])
        return math.nan, 0

    dr, n_pairs = delta("delta_r")
    ds, _ = delta("delta_sigma_hat_xy")
    jd, nd = jammed_fraction(default)
    jf, nf = jammed_fraction(fire)
    wd, wf = wall_per_packing(default), wall_per_packing(fire)
    pair = dict(file=name, default_packings=nd, default_jammed=jd, fire_packings=nf, fire_jammed=jf,
                pairs_compared=n_pairs, same_network=t1.get("same_network", 0),
                different_network=t1.get("different_network", 0),
                one_unjammed=t1.get("unjammed", 0), mean_delta_r=dr, mean_delta_sigma_hat_xy=ds,
                default_wall_s=wd, fire_wall_s=wf,
                wall_ratio=wd / wf if wf > 0 else math.nan)
    return rows, pair


def plot(means, pairs, out_dir):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw=dict(width_ratios=[3, 1]))
    names = [p["file"] for p in pairs]
    qs = ["phi_J", "gamma_J", "z", "Sigma_hat_xy"]
    markers = dict(phi_J="o", gamma_J="s", z="^", Sigma_hat_xy="D")
    for k, q in enumerate(qs):
        xs, ys = [], []
        for i, n in enumerate(names):
            r = next((r for r in means if r["file"] == n and r["quantity"] == q), None)
            if r and math.isfinite(r["difference_in_se"]):
                xs.append(i + 0.15 * (k - 1.5))
                ys.append(r["difference_in_se"])
        ax.plot(xs, ys, markers[q], label=q, ms=6)
    ax.axhspan(-2, 2, color="0.9", zorder=0)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels([n[:-3] for n in names], rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("(FIRE - default) / se of the difference")
    ax.set_title("ensemble means over jammed packings (shaded: ±2 se)")
    ax.legend(fontsize=8)
    ratios = [p["wall_ratio"] for p in pairs]
    bx.barh(range(len(names)), ratios, left=1.0, color="tab:green")
    bx.set_xscale("log")
    bx.set_xlim(1.0, max([r for r in ratios if math.isfinite(r)] + [10.0]) * 2)
    for i, r in enumerate(ratios):
        if math.isfinite(r):
            bx.text(r, i, f" {r:.0f}x", va="center", fontsize=8)
    bx.set_yticks(range(len(names)))
    bx.set_yticklabels([n[:-3] for n in names], fontsize=8)
    bx.set_xlabel("wall s per packing: default / FIRE")
    bx.set_title("cost")
    fig.tight_layout()
    save_figure(fig, out_dir, "fire_vs_default")


def fmt(x, d=4):
    return "n/a" if not (isinstance(x, (int, float)) and math.isfinite(x)) else f"{x:.{d}g}"


def markdown(means, pairs):
    lines = ["# FIRE against the faithful default on the same seeds", "",
             "Means over the jammed packings (mean ± se, n); difference FIRE - default in units "
             "of its standard error.", "",
             "| file | quantity | default | FIRE | difference (se units) |", "|---|---|---|---|---|"]
    for r in means:
        lines.append(f"| {r['file']} | {r['quantity']} | {fmt(r['default_mean'])} ± "
                     f"{fmt(r['default_se'], 2)} ({r['default_n']}) | {fmt(r['fire_mean'])} ± "
                     f"{fmt(r['fire_se'], 2)} ({r['fire_n']}) | {fmt(r['difference'], 3)} "
                     f"({fmt(r['difference_in_se'], 2)}) |")
    lines += ["", "Seed by seed (`jamode compare`, pairs where both exist) and cost:", "",
              "| file | jammed: default / FIRE | same network / different / one unjammed | "
              "<Delta r> | <Delta Sigma_hat_xy> | wall s per packing: default / FIRE (ratio) |",
              "|---|---|---|---|---|---|"]
    for p in pairs:
        lines.append(f"| {p['file']} | {p['default_jammed']}/{p['default_packings']} / "
                     f"{p['fire_jammed']}/{p['fire_packings']} | {p['same_network']} / "
                     f"{p['different_network']} / {p['one_unjammed']} of {p['pairs_compared']} | "
                     f"{fmt(p['mean_delta_r'], 3)} | {fmt(p['mean_delta_sigma_hat_xy'], 3)} | "
                     f"{fmt(p['default_wall_s'], 3)} / {fmt(p['fire_wall_s'], 3)} "
                     f"({fmt(p['wall_ratio'], 3)}x) |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jamode")
    ap.add_argument("fire_dir")
    ap.add_argument("out_dir")
    ap.add_argument("default_dirs", nargs="+")
    args = ap.parse_args()
    for d in [args.fire_dir] + args.default_dirs:
        if not os.path.isdir(d):
            raise InputError(f"{d}: not a directory")
    jamode = os.path.abspath(args.jamode)
    pairs_found = file_pairs(os.path.abspath(args.fire_dir),
                             [os.path.abspath(d) for d in args.default_dirs])
    if not pairs_found:
        print(f"error: no fire_X in {args.fire_dir} with an X in the default folders",
              file=sys.stderr)
        sys.exit(1)
    make_output_dir(args.out_dir)
    means, pairs = [], []
    for name, fire, default in pairs_found:
        rows, pair = compare_one(jamode, name, fire, default)
        means += rows
        pairs.append(pair)
        print(f"{name}: " + "; ".join(f"{r['quantity']} {fmt(r['default_mean'])} vs "
                                      f"{fmt(r['fire_mean'])} ({fmt(r['difference_in_se'], 2)} se)"
                                      for r in rows) +
              f"; same network {pair['same_network']} of {pair['pairs_compared']}; wall ratio "
              f"{fmt(pair['wall_ratio'], 3)}", flush=True)
    write_csv(os.path.join(args.out_dir, "means.csv"), means)
    write_csv(os.path.join(args.out_dir, "pairs.csv"), pairs)
    plot(means, pairs, args.out_dir)
    md = markdown(means, pairs)
    with open(os.path.join(args.out_dir, "fire_vs_default.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    run_main(main)
