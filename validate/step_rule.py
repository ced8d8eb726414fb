#!/usr/bin/python3
"""SPEC 6.1's step rule against --regrow-step, seed by seed (compression jamming).

Usage: /usr/bin/python3 validate/step_rule.py JAMODE WORK_DIR OUT_DIR
                        --N N --mu MU --seeds A-B[,C-D...] [--integrator fire] [--jobs J]
                        [--dphi D] [--spec-file F ...] [--regrow-file F ...]
                        [--report-only] [--scale smoke]

SPEC 6.1 halves dphi after an overshoot and never lets it grow again. At large
friction some seeds then "creep": after 10-14 halvings every accepted step of
1e-8 ends unjammed and the jamming point keeps receding, for hours. The
experiment `--regrow-step` (not SPEC) doubles the step after each accepted one,
back up to dphi. This study runs both rules on the same seeds and sets them
side by side: status, phi_J, z, minimizations, halvings, force evaluations and
wall time, and whether the two reach the same phi_J (to 1e-12).

The rules' files are WORK_DIR/step_<rule>_N<N>_mu<MU>[_<integrator>].h5, made
by `jamode --protocol compress` (which resumes them; one run per range of
seeds). `--spec-file F` (and `--regrow-file F`, each may be repeated) takes
that rule's packings from existing files instead (e.g. the fire128 ensemble of
validate/paper_figures.py), the first file with a record of the seed; they are
read, never written. A seed with no record but a checkpoint
(`F.checkpoints/<id>.ckpt`) is reported as in_progress with the phi its run
has reached. `--report-only` runs nothing.
`--scale smoke` is the ctest run: N = 16, mu = 1, seeds 1-2, dphi 1e-3, FIRE.

Writes OUT_DIR/step_rule_N<N>_mu<MU>.csv (a row per seed and rule),
step_rule_N<N>_mu<MU>.png (phi reached and force evaluations, rule against rule)
and step_rule_N<N>_mu<MU>.md (the table). Exits 1 if jamode fails, 2 on bad
arguments.
"""
import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402
from paper_figures import JAMMED, jamode_json, run_jamode, write_csv  # noqa: E402

RULES = ("spec", "regrow")
FIELDS = ("status", "phi", "z", "minimizations", "bisection_halvings", "solver_rhs_evals",
          "wall_seconds")


def mu_text(mu):
    return f"{mu:g}"


def seed_ranges(text):
    """[(first, last)] of 'A-B,C,D-E'."""
    out = []
    for part in text.split(","):
        try:
            a, _, b = part.partition("-")
            first, last = int(a), int(b or a)
        except ValueError:
            raise InputError(f"--seeds must be ranges A-B or seeds A, comma-separated "
                             f"(got '{text}')") from None
        if first < 1 or last < first:
            raise InputError(f"--seeds: a range A-B needs 1 <= A <= B (got '{part}')")
        out.append((first, last))
    return out


def file_name(args, rule):
    tail = f"_{args.integrator}" if args.integrator else ""
    return f"step_{rule}_N{args.N}_mu{mu_text(args.mu)}{tail}.h5"


def command(args, rule, path, first, last):
    c = ["--protocol", "compress", "--quiet", "--N", str(args.N), "--mu", mu_text(args.mu),
         "--seed", str(first), "--count", str(last - first + 1), "--jobs", str(args.jobs),
         "--out", path]
    if args.integrator:
        c += ["--integrator", args.integrator]
    if args.dphi:
        c += ["--dphi", args.dphi]
    if rule == "regrow":
        c.append("--regrow-step")
    return c


def rows_of(jamode, paths, rule, seeds, work_dir):
    """A row per seed: its record in the first of `paths` that has one, else
    the first checkpoint of it, else missing."""
    records = {}
    for path in paths:
        if os.path.exists(path):
            for r in jamode_json(jamode, ["info", path], work_dir):
                records.setdefault(int(r["seed"]), r)
    rows = []
    for seed in seeds:
        r = records.get(seed)
        for path in paths if r is None else []:
            ck = os.path.join(path + ".checkpoints", f"{seed:06d}.ckpt")
            if os.path.exists(ck):
                r = jamode_json(jamode, ["info", ck], work_dir)[0]
                r["phi"] = r.get("control", r.get("phi"))
                break
        row = {"seed": seed, "rule": rule}
        if r is None:
            row["status"] = "missing"
        else:
            for k in FIELDS:
                row[k] = r.get(k, math.nan)
            if r.get("status") == "failed":
                row["reason"] = r.get("reason", "")
        rows.append(row)
    return rows


def number(row, key):
    try:
        return float(row.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan


def pair_up(rows):
    """{seed: {rule: row}} and each pair's same_phi_J."""
    by_seed = {}
    for r in rows:
        by_seed.setdefault(r["seed"], {})[r["rule"]] = r
    for seed, pair in by_seed.items():
        a, b = pair.get("spec"), pair.get("regrow")
        same = ""
        if a and b and a.get("status") in JAMMED and b.get("status") in JAMMED:
            same = "yes" if abs(number(a, "phi") - number(b, "phi")) < 1e-12 else "no"
        for r in pair.values():
            r["same_phi_J"] = same
    return by_seed


def fmt(v, digits):
    return "" if not math.isfinite(v) else f"{v:.{digits}g}"


def write_table(path, args, by_seed):
    lines = [f"# Step rule: SPEC 6.1 against --regrow-step (N = {args.N}, mu = {mu_text(args.mu)}"
             f", {args.integrator or 'erk-bdf'})", "",
             "in_progress: no record yet; phi is what its checkpoint has reached.", "",
             "| seed | rule | status | phi | z | minimizations | halvings | RHS | wall s | same phi_J |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for seed in sorted(by_seed):
        for rule in RULES:
            r = by_seed[seed].get(rule)
            if not r:
                continue
            lines.append(f"| {seed} | {rule} | {r.get('status', '')} | {fmt(number(r, 'phi'), 10)} | "
                         f"{fmt(number(r, 'z'), 4)} | {fmt(number(r, 'minimizations'), 7)} | "
                         f"{fmt(number(r, 'bisection_halvings'), 4)} | "
                         f"{fmt(number(r, 'solver_rhs_evals'), 3)} | "
                         f"{fmt(number(r, 'wall_seconds'), 4)} | {r.get('same_phi_J', '')} |")
    for rule in RULES:
        ok = [by_seed[s][rule] for s in by_seed
              if rule in by_seed[s] and by_seed[s][rule].get("status") in JAMMED]
        if ok:
            phis = [number(r, "phi") for r in ok]
            zs = [number(r, "z") for r in ok]
            lines.append("")
            lines.append(f"{rule}: {len(ok)} jammed of {len(by_seed)}; mean phi_J "
                         f"{sum(phis) / len(phis):.6f}, mean z {sum(zs) / len(zs):.4f}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", path)


def plot(out_dir, name, by_seed):
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.2, 3.6), constrained_layout=True)
    for seed in sorted(by_seed):
        a, b = by_seed[seed].get("spec"), by_seed[seed].get("regrow")
        if not (a and b):
            continue
        done = a.get("status") in JAMMED and b.get("status") in JAMMED
        marker = "o" if done else "^"
        ax1.plot(number(a, "phi"), number(b, "phi"), marker, color="tab:blue" if done else "tab:red",
                 fillstyle="full" if done else "none")
        ax1.annotate(str(seed), (number(a, "phi"), number(b, "phi")), fontsize=7)
        ax2.plot(number(a, "solver_rhs_evals"), number(b, "solver_rhs_evals"), marker,
                 color="tab:blue" if done else "tab:red", fillstyle="full" if done else "none")
        ax2.annotate(str(seed), (number(a, "solver_rhs_evals"), number(b, "solver_rhs_evals")),
                     fontsize=7)
    for ax in (ax1, ax2):
        lo, hi = ax.get_xlim()
        lo2, hi2 = ax.get_ylim()
        lo, hi = min(lo, lo2), max(hi, hi2)
        ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
    ax1.set_xlabel("phi, SPEC rule")
    ax1.set_ylabel("phi, --regrow-step")
    ax1.set_title("phi_J (open: a side failed or in progress)", fontsize=9)
    ax2.set_xscale("log")
    ax2.set_yscale("log")
    ax2.set_xlabel("force evaluations, SPEC rule")
    ax2.set_ylabel("force evaluations, --regrow-step")
    ax2.set_title("cost (in progress: spent so far)", fontsize=9)
    save_figure(fig, out_dir, name)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("jamode")
    p.add_argument("work_dir")
    p.add_argument("out_dir")
    p.add_argument("--N", type=int)
    p.add_argument("--mu", type=float)
    p.add_argument("--seeds")
    p.add_argument("--integrator", default="")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--dphi", default="")
    p.add_argument("--spec-file", action="append", default=[])
    p.add_argument("--regrow-file", action="append", default=[])
    p.add_argument("--report-only", action="store_true")
    p.add_argument("--scale", choices=["smoke"])
    args = p.parse_args()
    if args.scale == "smoke":
        args.N, args.mu, args.seeds, args.dphi, args.integrator = 16, 1.0, "1-2", "1e-3", "fire"
    if args.N is None or args.mu is None or args.seeds is None:
        raise InputError("give --N, --mu and --seeds (or --scale smoke)")
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1 (got {args.jobs})")
    if not os.access(args.jamode, os.X_OK):
        raise InputError(f"'{args.jamode}' is not an executable")
    args.jamode = os.path.abspath(args.jamode)
    ranges = seed_ranges(args.seeds)
    seeds = sorted({s for a, b in ranges for s in range(a, b + 1)})
    make_output_dir(args.work_dir)
    make_output_dir(args.out_dir)
    given = {"spec": args.spec_file, "regrow": args.regrow_file}
    for rule, files in given.items():
        for f in files:
            if not os.path.exists(f):
                raise InputError(f"--{rule}-file '{f}': no such file")
    rows = []
    for rule in RULES:
        paths = [os.path.abspath(f) for f in given[rule]]
        if not paths:
            paths = [os.path.join(args.work_dir, file_name(args, rule))]
            for first, last in ranges if not args.report_only else []:
                run_jamode(args.jamode, command(args, rule, os.path.basename(paths[0]), first,
                                                last), args.work_dir)
        rows += rows_of(args.jamode, paths, rule, seeds, args.work_dir)
    by_seed = pair_up(rows)
    name = f"step_rule_N{args.N}_mu{mu_text(args.mu)}"
    write_csv(os.path.join(args.out_dir, name + ".csv"),
              [r for seed in sorted(by_seed) for r in by_seed[seed].values()])
    write_table(os.path.join(args.out_dir, name + ".md"), args, by_seed)
    plot(args.out_dir, name, by_seed)


if __name__ == "__main__":
    run_main(main)
