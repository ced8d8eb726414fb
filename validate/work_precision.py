#!/usr/bin/python3
"""Work-precision tables and target ratios from bench_relax CSV files.

Usage: /usr/bin/python3 validate/work_precision.py FILE.csv [FILE.csv ...]

Later files override earlier rows of the same (N, mu, phi, rule, method,
setting), so a rerun of one method (bench_relax --only NAME) can be laid
over a full run. Prints, per scene and stopping rule, every run sorted by
wall time with its endpoint error Delta r against the tight reference, and
then the engine issue's targets:
  - the default (erk-bdf at atol 1e-12) against fixed-step velocity Verlet
    and overdamped Euler at equal endpoint accuracy: the most accurate
    fixed-step run that reached the reference network against the cheapest
    erk-bdf run (any atol) at least as accurate, and the wall-time ratio
    (a lower bound: that erk-bdf run is usually far more accurate);
  - the default against FIRE;
  - the growth of the default's wall time with N (fitted exponent).
Figures only; nothing is asserted.
"""
import csv
import math
import sys
from collections import OrderedDict

DEFAULT = ("erk-bdf", "atol=1e-12")


def load(paths):
    rows = OrderedDict()
    for path in paths:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            for fields in reader:
                # Older runs wrote verlet's "m=..,dt=.." setting unquoted.
                extra = len(fields) - len(header)
                at = header.index("setting")
                if extra > 0:
                    fields[at:at + extra + 1] = [",".join(fields[at:at + extra + 1])]
                r = dict(zip(header, fields))
                r.setdefault("phi", "0.86")
                key = (int(r["N"]), float(r["mu"]), float(r["phi"]), r["rule"], r["method"],
                       r["setting"])
                rows[key] = r
    return rows


def scenes(rows):
    out = OrderedDict()
    for (n, mu, phi, rule, method, setting), r in rows.items():
        out.setdefault((n, mu, phi, rule), []).append(r)
    return out


def fnum(r, k):
    return float(r[k])


def main(paths):
    rows = load(paths)
    by_scene = scenes(rows)
    for (n, mu, phi, rule), runs in by_scene.items():
        print(f"\n### N = {n}, mu = {mu:g}, phi = {phi:g}, {rule} rule\n")
        print("| method | setting | status | wall s | RHS | Delta r | network |")
        print("|---|---|---|---|---|---|---|")
        for r in sorted(runs, key=lambda r: fnum(r, "wall_s")):
            net = "same" if r["same_network"] == "1" else "diff"
            print(f"| {r['method']} | {r['setting']} | {r['status']} | {fnum(r, 'wall_s'):.3f} | "
                  f"{int(r['rhs'])} | {fnum(r, 'delta_r'):.2e} | {net} |")

    print("\n## Targets\n")
    for (n, mu, phi, rule), runs in by_scene.items():
        if rule != "strict":
            continue
        ok = [r for r in runs if r["status"] == "converged"]
        default = [r for r in ok if (r["method"], r["setting"]) == DEFAULT]
        family = [r for r in ok if r["method"] == DEFAULT[0]]
        fire = [r for r in ok if r["method"] == "fire"]
        head = f"N = {n}, mu = {mu:g}, phi = {phi:g}:"
        if not default:
            print(f"- {head} no converged default run")
            continue
        d = default[0]
        print(f"- {head} default {fnum(d, 'wall_s'):.3f} s at Delta r {fnum(d, 'delta_r'):.1e}")
        for method in ("verlet", "euler"):
            fixed = [r for r in ok if r["method"] == method]
            if not fixed:
                continue
            reached = [r for r in fixed if r["same_network"] == "1"]
            if not reached:
                best = min(fixed, key=lambda r: fnum(r, "delta_r"))
                print(f"  - {method}: no run reached the reference network (closest "
                      f"{best['setting']}, Delta r {fnum(best, 'delta_r'):.1e}, "
                      f"{fnum(best, 'wall_s'):.3f} s): no equal-accuracy comparison")
                continue
            fixed = reached
            best = min(fixed, key=lambda r: fnum(r, "delta_r"))
            match = [f for f in family if fnum(f, "delta_r") <= fnum(best, "delta_r")]
            if not match:
                print(f"  - {method}: most accurate {best['setting']} Delta r "
                      f"{fnum(best, 'delta_r'):.1e}; no erk-bdf run that accurate")
                continue
            cheapest = min(match, key=lambda r: fnum(r, "wall_s"))
            ratio = fnum(best, "wall_s") / fnum(cheapest, "wall_s")
            print(f"  - {method}: its most accurate run ({best['setting']}, Delta r "
                  f"{fnum(best, 'delta_r'):.1e}, {fnum(best, 'wall_s'):.3f} s) against erk-bdf "
                  f"{cheapest['setting']} (Delta r {fnum(cheapest, 'delta_r'):.1e}, "
                  f"{fnum(cheapest, 'wall_s'):.3f} s): erk-bdf {ratio:.1f}x cheaper")
        if fire:
            f = fire[0]
            print(f"  - fire: {fnum(f, 'wall_s'):.3f} s at Delta r {fnum(f, 'delta_r'):.1e} "
                  f"(network {'same' if f['same_network'] == '1' else 'diff'}); default / fire = "
                  f"{fnum(d, 'wall_s') / fnum(f, 'wall_s'):.0f}x")

    print("\n## Growth of the default's wall time with N\n")
    series = OrderedDict()
    for (n, mu, phi, rule), runs in by_scene.items():
        if rule != "strict":
            continue
        for r in runs:
            if (r["method"], r["setting"]) == DEFAULT and r["status"] == "converged":
                series.setdefault((mu, phi), []).append((n, fnum(r, "wall_s")))
    for (mu, phi), pts in series.items():
        pts.sort()
        if len(pts) < 2:
            continue
        (n0, w0), (n1, w1) = pts[0], pts[-1]
        exponent = math.log(w1 / w0) / math.log(n1 / n0)
        text = ", ".join(f"N = {n}: {w:.2f} s" for n, w in pts)
        print(f"- mu = {mu:g}, phi = {phi:g}: {text}; exponent {exponent:.2f} from N = {n0} to {n1}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
