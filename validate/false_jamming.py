#!/usr/bin/python3
"""False jamming: the paper's stopping rule against jamode's strict one.

Usage: /usr/bin/python3 validate/false_jamming.py JAMODE WORK_DIR OUT_DIR
                        [--scale smoke|quick|full|large] [--jobs J] [--report-only]

For every (N, mu) of the scale, runs the compression protocol (SPEC 6.1:
RSA at phi0 = 0.3, dphi = 1e-4 with bisection, U_tol = 1e-16) on the same
seeds twice with the faithful default integrator: once under the strict
rule (relative force and torque balance to 1e-6, SPEC 5) and once under the
paper's (K_max < 1e-20). jamode certifies every packing a rule calls jammed
by relaxing it further under a rule 100x stricter than the one that stopped
it; a packing that loses more than 10% of U/N or changes its non-rattler
contact network there is a false jam (SPEC 5). At N = 16, mu = 0.1 the full
scale also runs velocity Verlet at the paper's settings (m = 1, dt = 0.05)
with the paper's rule, the paper's own method.

The ensembles are ordinary jamode runs in WORK_DIR (cj<N>_mu<mu>_<rule>.h5),
so rerunning resumes them and --report-only analyses what is there. Writes
to OUT_DIR:
  false_jamming.csv  one row per ensemble: packings by status, the false-jam
                     fraction with its 95% (Wilson) interval, and <phi_J>,
                     <z>, <Sigma_hat_xy> and sd(Sigma_hat_xy) over the
                     packings the rule accepted as jammed (certified or not)
                     and over the certified ones
  pairs.csv          one row per seed and (N, mu): phi_J, z, Sigma_hat_xy
                     under each rule, and their differences
  distributions.csv  per (N, mu) and rule, against the strict rule on the
                     same seeds: each quantity's mean under both, the
                     difference with its standard error, the two-sample
                     Kolmogorov-Smirnov statistic D and its permutation
                     p-value (5000 relabellings, fixed seed), over the
                     packings each rule accepted as jammed
  false_fraction.png the false-jam fraction against mu, one curve per N
                     and rule
  rules.png          per (N, mu): phi_J(paper) - phi_J(strict) per seed,
                     and P(Sigma_hat_xy) under each rule
Scales: smoke (N = 16, mu = 0.1, 1 seed, dphi = 1e-3 instead of 1e-4 so it
runs in seconds: it checks the pipeline, not the physics), quick (N = 16,
mu = 0.1, 5 seeds, SPEC's protocol; minutes), full (N = 16 at mu = 0.01,
0.1, 1 with 20 seeds; N = 32 at mu = 0.1 and 1 with 10 seeds; hours),
large (N = 64 and 128 with 6 seeds, both rules, at mu = 0.1 and 1; the
strict-rule ensembles are the files
validate/nullspace_scaling.py --scale full makes, so run that first or let
this run them; hours).
Exits 1 if the counts do not add up (a record whose status is neither
jammed, false jam, unjammed nor failed) or a run fails to start.
"""
import argparse
import math
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

# (N, mu, seeds, rules); a rule is (tag, extra jamode options).
STRICT = ("strict", [])
PAPER = ("paper", ["--stop", "paper"])
VERLET_PAPER = ("verlet_paper", ["--integrator", "verlet", "--stop", "paper"])
SCALES = {
    "smoke": dict(prefix="smoke_", extra=["--dphi", "1e-3"],
                  ensembles=[(16, 0.1, 1, [STRICT, PAPER])]),
    "quick": dict(prefix="", extra=[], ensembles=[(16, 0.1, 5, [STRICT, PAPER])]),
    "full": dict(prefix="", extra=[], ensembles=[
        (16, 0.1, 20, [STRICT, PAPER, VERLET_PAPER]),
        (16, 1.0, 20, [STRICT, PAPER]),
        (16, 0.01, 20, [STRICT, PAPER]),
        (32, 0.1, 10, [STRICT, PAPER]),
        (32, 1.0, 10, [STRICT, PAPER]),
    ]),
    "large": dict(prefix="", extra=[], ensembles=[
        (64, 0.1, 6, [STRICT, PAPER]),
        (128, 0.1, 6, [STRICT, PAPER]),
        (64, 1.0, 6, [STRICT, PAPER]),
        (128, 1.0, 6, [STRICT, PAPER]),
    ]),
}
JAMMED = ("jammed_certified", "jammed_uncertified")
KNOWN = JAMMED + ("false_jam", "unjammed", "failed")
RULE_STYLE = {"strict": dict(colour="tab:blue", marker="o", label="strict rule"),
              "paper": dict(colour="tab:red", marker="s", label="paper's rule (default dynamics)"),
              "verlet_paper": dict(colour="tab:gray", marker="P",
                                   label="paper's rule, velocity Verlet dt 0.05")}


def mu_text(mu):
    return f"{mu:g}"


def file_name(scale, n, mu, tag):
    return f"{SCALES[scale]['prefix']}cj{n}_mu{mu_text(mu)}_{tag}.h5"


def run_in(jamode, args, cwd, **kw):
    """Run jamode in folder cwd as `jamode ARGS` with file names relative to cwd.

    The output files' command_line header is argv joined, so it then records
    `jamode --protocol ... --out cj16_mu0.1_strict.h5` and no path of the
    machine the ensemble was made on (the ensembles' files are committed).
    """
    # A bare name is looked up on PATH, as the shell would; a path is made
    # absolute, since the run's folder is not this one.
    path = os.path.abspath(jamode) if os.sep in jamode else shutil.which(jamode)
    if path is None:
        raise InputError(f"{jamode}: not found on PATH")
    return subprocess.run(["jamode"] + args, executable=path, cwd=cwd, **kw)


def run_ensemble(jamode, path, n, mu, count, options, extra, jobs):
    work_dir, name = os.path.split(os.path.abspath(path))
    command = ["--protocol", "compress", "--quiet", "--N", str(n), "--mu", mu_text(mu),
               "--count", str(count), "--jobs", str(jobs), "--out", name] + extra + options
    print("running: jamode", " ".join(command), flush=True)
    done = run_in(jamode, command, work_dir)
    if done.returncode != 0:
        raise RuntimeError(f"jamode {' '.join(command)} exited with {done.returncode}")


class BusyFile(RuntimeError):
    """An ensemble file that cannot be opened now (a run may be writing it)."""


def read_ensemble(path):
    """One dict per packing: seed, status and the measurements."""
    rows = []
    try:
        f = h5py.File(path, "r")
    except OSError as e:  # e.g. locked by the jamode run still writing it
        raise BusyFile(f"{path}: cannot open ({e})") from None
    with f:
        for key in sorted(f["packings"].keys()):
            a = f["packings"][key].attrs

            def text(name):
                v = a.get(name, b"")
                return v.decode() if isinstance(v, bytes) else str(v)

            rows.append(dict(seed=int(a["seed"]), status=text("status"),
                             phi_J=float(a.get("phi_J", math.nan)), z=float(a["z"]),
                             sigma_hat_xy=float(a["sigma_hat_xy"]),
                             reason=text("certification_reason") or text("reason"),
                             wall=float(a.get("wall_seconds", math.nan))))
    return rows


def wilson(k, n, z=1.96):
    if n == 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def mean_se(values):
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return math.nan, math.nan
    se = v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else math.nan
    return float(v.mean()), float(se)


def summarize(n, mu, tag, rows):
    counts = {s: sum(r["status"] == s for r in rows) for s in KNOWN}
    unknown = [r["status"] for r in rows if r["status"] not in KNOWN]
    if unknown:
        raise RuntimeError(f"N {n} mu {mu} {tag}: unexpected statuses {sorted(set(unknown))}")
    accepted = [r for r in rows if r["status"] in JAMMED or r["status"] == "false_jam"]
    certified = [r for r in rows if r["status"] in JAMMED]
    lo, hi = wilson(counts["false_jam"], len(accepted))
    out = dict(N=n, mu=mu, rule=tag, packings=len(rows), accepted=len(accepted),
               certified=len(certified), false_jam=counts["false_jam"],
               unjammed=counts["unjammed"], failed=counts["failed"],
               false_fraction=counts["false_jam"] / len(accepted) if accepted else math.nan,
               false_lo=lo, false_hi=hi,
               wall_per_packing=float(np.nanmean([r["wall"] for r in rows])) if rows else math.nan)
    for group, members in (("accepted", accepted), ("certified", certified)):
        for q in ("phi_J", "z", "sigma_hat_xy"):
            out[f"{q}_mean_{group}"], out[f"{q}_se_{group}"] = mean_se([r[q] for r in members])
        s = [r["sigma_hat_xy"] for r in members]
        out[f"sigma_hat_xy_sd_{group}"] = float(np.std(s, ddof=1)) if len(s) > 1 else math.nan
    return out


def pair_rows(n, mu, by_rule):
    strict = {r["seed"]: r for r in by_rule.get("strict", [])}
    rows = []
    for tag, members in by_rule.items():
        if tag == "strict":
            continue
        for r in members:
            s = strict.get(r["seed"])
            if s is None:
                continue
            rows.append(dict(N=n, mu=mu, rule=tag, seed=r["seed"], status=r["status"],
                             status_strict=s["status"], phi_J=r["phi_J"],
                             phi_J_strict=s["phi_J"], d_phi_J=r["phi_J"] - s["phi_J"],
                             z=r["z"], z_strict=s["z"], sigma_hat_xy=r["sigma_hat_xy"],
                             sigma_hat_xy_strict=s["sigma_hat_xy"]))
    return rows


def ks_statistic(a, b):
    """Two-sample Kolmogorov-Smirnov D: the largest gap between the ECDFs."""
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    return float(np.max(np.abs(np.searchsorted(a, grid, side="right") / len(a) -
                               np.searchsorted(b, grid, side="right") / len(b))))


def distribution_rows(n, mu, by_rule, permutations=5000):
    """Each non-strict rule's accepted packings against the strict rule's."""
    accepted = JAMMED + ("false_jam",)
    strict = [r for r in by_rule.get("strict", []) if r["status"] in accepted]
    rng = np.random.default_rng(12345)
    rows = []
    for tag, members in by_rule.items():
        if tag == "strict":
            continue
        other = [r for r in members if r["status"] in accepted]
        if len(other) < 2 or len(strict) < 2:
            continue
        for q in ("phi_J", "z", "sigma_hat_xy"):
            a = np.array([r[q] for r in other])
            b = np.array([r[q] for r in strict])
            d = ks_statistic(a, b)
            pooled = np.concatenate([a, b])
            hits = 0
            for _ in range(permutations):
                rng.shuffle(pooled)
                hits += ks_statistic(pooled[:len(a)], pooled[len(a):]) >= d - 1e-12
            se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
            rows.append(dict(N=n, mu=mu, rule=tag, quantity=q, n=len(a), n_strict=len(b),
                             mean=float(a.mean()), mean_strict=float(b.mean()),
                             difference=float(a.mean() - b.mean()), se_difference=se,
                             ks_D=d, ks_p_permutation=(hits + 1) / (permutations + 1)))
    return rows


def plot_fractions(summary, out_dir):
    fig, ax = plt.subplots(figsize=(5.5, 4))
    rows = []
    for n in sorted({s["N"] for s in summary}):
        for tag in RULE_STYLE:
            pts = sorted((s["mu"], s["false_fraction"], s["false_lo"], s["false_hi"])
                         for s in summary if s["N"] == n and s["rule"] == tag
                         and math.isfinite(s["false_fraction"]))
            if not pts:
                continue
            mu, f, lo, hi = (np.array(c) for c in zip(*pts))
            st = RULE_STYLE[tag]
            # Wilson's bounds can sit a rounding error inside 0 or 1 (all false
            # or none): clip, or matplotlib refuses a negative error bar.
            yerr = [np.maximum(f - lo, 0.0), np.maximum(hi - f, 0.0)]
            ax.errorbar(mu, f, yerr=yerr, marker=st["marker"], color=st["colour"],
                        linestyle="-" if n == 16 else "--", capsize=3,
                        label=f"N = {n}, {st['label']}")
            rows += [dict(N=n, rule=tag, mu=m, false_fraction=a, lo=b, hi=c)
                     for m, a, b, c in pts]
    ax.set_xscale("log")
    ax.set_xlabel(r"$\mu$")
    ax.set_ylabel("false jams / packings the rule accepted")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=7)
    ax.set_title("Certification of compression-jammed packings")
    save_figure(fig, out_dir, "false_fraction", rows)


def plot_rules(pairs, ensembles, out_dir):
    keys = sorted({(p["N"], p["mu"]) for p in pairs})
    if not keys:
        return
    fig, axes = plt.subplots(2, len(keys), figsize=(3.6 * len(keys), 6.4), squeeze=False)
    rows = []
    for col, (n, mu) in enumerate(keys):
        ax = axes[0][col]
        for tag in RULE_STYLE:
            sel = [p for p in pairs if (p["N"], p["mu"], p["rule"]) == (n, mu, tag)]
            if not sel:
                continue
            st = RULE_STYLE[tag]
            for false, fill, suffix in ((False, "none", ""), (True, "full", ", false jam")):
                part = [p for p in sel if (p["status"] == "false_jam") == false]
                if part:
                    ax.plot([p["seed"] for p in part], [p["d_phi_J"] for p in part],
                            st["marker"], color=st["colour"], fillstyle=fill,
                            linestyle="none", label=st["label"] + suffix)
            rows += [dict(panel="d_phi_J", N=n, mu=mu, rule=tag, seed=p["seed"],
                          value=p["d_phi_J"]) for p in sel]
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(f"N = {n}, $\\mu$ = {mu_text(mu)}", fontsize=9)
        ax.set_xlabel("seed")
        ax.set_ylabel(r"$\phi_J - \phi_J^{\rm strict}$")
        ax.legend(fontsize=6)
        ax = axes[1][col]
        values = {tag: [r["sigma_hat_xy"] for r in ensembles.get((n, mu, tag), [])
                        if r["status"] in JAMMED + ("false_jam",)] for tag in RULE_STYLE}
        every = [v for vs in values.values() for v in vs]
        if every:
            bins = np.linspace(min(every), max(every), 9) if max(every) > min(every) else 9
            for tag, vs in values.items():
                if vs:
                    st = RULE_STYLE[tag]
                    ax.hist(vs, bins=bins, histtype="step", density=True, color=st["colour"],
                            label=st["label"])
                    rows += [dict(panel="sigma_hat_xy", N=n, mu=mu, rule=tag, seed="",
                                  value=v) for v in vs]
        ax.set_xlabel(r"$\hat\Sigma_{xy}$ (accepted packings)")
        ax.set_ylabel("density")
        if every:
            ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, out_dir, "rules", rows)


def write_csv(path, rows):
    import csv
    if not rows:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jamode")
    ap.add_argument("work_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--scale", choices=sorted(SCALES), default="quick")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--report-only", action="store_true",
                    help="analyse the ensembles already in WORK_DIR; run nothing")
    args = ap.parse_args()
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1 (got {args.jobs})")
    os.makedirs(args.work_dir, exist_ok=True)
    make_output_dir(args.out_dir)
    scale = SCALES[args.scale]
    summary, pairs, ensembles, distributions = [], [], {}, []
    for n, mu, count, rules in scale["ensembles"]:
        by_rule = {}
        for tag, options in rules:
            path = os.path.join(args.work_dir, file_name(args.scale, n, mu, tag))
            if not args.report_only:
                run_ensemble(args.jamode, path, n, mu, count, options, scale["extra"], args.jobs)
            if not os.path.exists(path):
                print(f"missing: {path} (skipped)", file=sys.stderr)
                continue
            try:
                rows = read_ensemble(path)
            except BusyFile as e:
                if not args.report_only:
                    raise
                print(f"skipped: {e}", file=sys.stderr)
                continue
            if not rows:  # a run that has not finished a packing yet
                print(f"empty: {path} (skipped)", file=sys.stderr)
                continue
            by_rule[tag] = ensembles[(n, mu, tag)] = rows
            s = summarize(n, mu, tag, rows)
            summary.append(s)
            print(f"N {n:3d} mu {mu_text(mu):>5} {tag:13s}: {s['packings']:3d} packings, "
                  f"{s['accepted']} accepted as jammed, {s['false_jam']} false "
                  f"({s['false_fraction']:.2f}, 95% {s['false_lo']:.2f}-{s['false_hi']:.2f}), "
                  f"{s['unjammed']} unjammed, {s['failed']} failed; <phi_J> "
                  f"{s['phi_J_mean_accepted']:.4f}, <z> {s['z_mean_accepted']:.3f}, "
                  f"<Sigma_hat_xy> {s['sigma_hat_xy_mean_accepted']:+.3f}, "
                  f"{s['wall_per_packing']:.0f} s/packing", flush=True)
        pairs += pair_rows(n, mu, by_rule)
        distributions += distribution_rows(n, mu, by_rule)
    write_csv(os.path.join(args.out_dir, "false_jamming.csv"), summary)
    write_csv(os.path.join(args.out_dir, "pairs.csv"), pairs)
    write_csv(os.path.join(args.out_dir, "distributions.csv"), distributions)
    for d in distributions:
        print(f"N {d['N']} mu {mu_text(d['mu'])} {d['rule']} vs strict, {d['quantity']}: "
              f"{d['mean']:.4f} vs {d['mean_strict']:.4f} (difference {d['difference']:+.4f} "
              f"+- {d['se_difference']:.4f}), KS D {d['ks_D']:.2f}, p {d['ks_p_permutation']:.3f}")
    if summary:
        plot_fractions(summary, args.out_dir)
        plot_rules(pairs, ensembles, args.out_dir)
    for p in pairs:
        if p["status"] != p["status_strict"]:
            print(f"seed {p['seed']} N {p['N']} mu {mu_text(p['mu'])}: {p['rule']} "
                  f"{p['status']}, strict {p['status_strict']}")
    return 0


if __name__ == "__main__":
    run_main(main)
