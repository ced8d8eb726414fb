#!/usr/bin/python3
"""Work-precision of a whole compression-jamming run (validation scene 3).

Usage: /usr/bin/python3 validate/wp_compress.py JAMODE OUT_DIR [--quick]
                        [--N 16] [--seed 1] [--mu 0.1] [--timeout 900]
       /usr/bin/python3 validate/wp_compress.py --replot OUT_DIR/wp_compress_runs.csv OUT_DIR

Runs `JAMODE --protocol compress` on one seed (N = 16, mu = 0.1, SPEC's
protocol: RSA at phi0 = 0.3, dphi = 1e-4 with bisection, U_tol = 1e-16, the
strict rule) once per backend and accuracy setting, and compares each
jammed packing with a tight reference run (erk-bdf at atol 1e-13):
|Delta phi_J|, |Delta Sigma_hat_xy|, |Delta z| and Delta r. The packings
sit in boxes of slightly different sides (phi_J differs), so Delta r is the
rms displacement (minimum image) after scaling each packing's positions to
the reference box: the difference in where the disks are, not in how the
box shrank. Settings:

  arkode-erk, erk-bdf, arkode-dirk, cvode-bdf: atol 1e-8, 1e-10, 1e-12
  euler (fixed-step overdamped Euler): dt 0.1, 0.05, 0.02
  verlet (damped inertial, the paper's reference, m = 1): dt 0.05 (the
      paper's), 0.02, 0.01
  fire (the labelled fast mode, not the protocol's dynamics): default

Every minimization is capped at --max-wall 20 s and each run at --timeout
seconds; a run that fails (a cap, a solver error, the timeout) is recorded
with its status and reason, never dropped. Prints one line per run as it
finishes, and writes OUT_DIR/wp_compress_runs.csv (one row per run, the
reference first) and OUT_DIR/wp_compress.png (each error against wall time
and against force evaluations, one curve per method) with the plotted
numbers beside it (wp_compress.csv). --replot redraws the figure from a runs
CSV without running anything.
--quick runs N = 16 with the tolerances 1e-8 and 1e-12 of erk-bdf and
arkode-erk, euler dt 0.1, fire, and verlet dt 0.05, against an erk-bdf
atol 1e-12 reference: a shorter version (about 5 minutes on an idle core;
too long for the default test suite, so not registered with ctest).
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import textwrap
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

FLOOR = 1e-16
COLOUR = {"arkode-erk": "tab:blue", "arkode-dirk": "tab:green", "cvode-bdf": "tab:orange",
          "erk-bdf": "tab:purple", "euler": "tab:brown", "verlet": "tab:gray",
          "fire": "tab:red"}
MARKER = {"arkode-erk": "o", "arkode-dirk": "s", "cvode-bdf": "^", "erk-bdf": "D",
          "euler": "v", "verlet": "P", "fire": "*"}
ERRORS = (("d_phi_J", r"$|\Delta\phi_J|$"), ("d_sigma_hat_xy", r"$|\Delta\hat\Sigma_{xy}|$"),
          ("delta_r", r"$\Delta r$ (positions scaled to the reference box)"))
COSTS = (("wall_s", "wall time per run [s]"), ("rhs", "force (RHS) evaluations"))
FIELDS = ("method", "setting", "status", "reason", "phi_J", "sigma_hat_xy", "z", "wall_s", "rhs",
          "minimizations", "d_phi_J", "d_sigma_hat_xy", "d_z", "delta_r", "same_network")


def settings(quick):
    if quick:
        runs = [(m, ["--atol", a], f"atol={a}") for m in ("erk-bdf", "arkode-erk")
                for a in ("1e-8", "1e-12")]
        runs += [("euler", ["--dt", "0.1"], "dt=0.1"), ("verlet", ["--dt", "0.05"], "dt=0.05")]
    else:
        runs = [(m, ["--atol", a], f"atol={a}")
                for m in ("arkode-erk", "erk-bdf", "arkode-dirk", "cvode-bdf")
                for a in ("1e-8", "1e-10", "1e-12")]
        runs += [("euler", ["--dt", dt], f"dt={dt}") for dt in ("0.1", "0.05", "0.02")]
        runs += [("verlet", ["--dt", dt], f"dt={dt}") for dt in ("0.05", "0.02", "0.01")]
    runs.append(("fire", [], "default"))
    return runs


def read_packing(path):
    """The one packing record of a run file, as a dict (None if there is none)."""
    with h5py.File(path, "r") as f:
        ids = sorted(f["packings"].keys()) if "packings" in f else []
        if not ids:
            return None
        g = f["packings"][ids[0]]
        a = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
        pairs = g["contacts/pairs"][()] if "contacts/pairs" in g else np.zeros((0, 2))
        fn = g["contacts/fn"][()] if "contacts/fn" in g else np.zeros(0)
        rattler = g["rattler"][()] if "rattler" in g else np.zeros(int(a["N"]))
        mean_fn = float(a.get("mean_fn", 0.0))
        network = {(int(i), int(j)) for (i, j), f_n in zip(pairs, fn)
                   if not rattler[i] and not rattler[j] and f_n > 1e-4 * mean_fn}
        return dict(attrs=a, positions=g["positions"][()], L=float(a["L"]),
                    gamma=float(a["gamma"]), network=network)


def delta_r(p, ref):
    """rms minimum-image displacement after scaling p to the reference box."""
    L = ref["L"]
    d = p["positions"] * (L / p["L"]) - ref["positions"]
    # Lees-Edwards minimum image (both at gamma = 0 for compression, kept general).
    shift = np.round(d[:, 1] / L)
    d[:, 0] -= shift * ref["gamma"] * L
    d[:, 1] -= shift * L
    d[:, 0] -= np.round(d[:, 0] / L) * L
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def run_one(jamode, common, method, extra, timeout):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run.h5")
        cmd = [jamode, "--protocol", "compress", *common, "--integrator", method, *extra,
               "--out", out, "--quiet"]
        start = time.monotonic()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return dict(status="timeout", reason=f"killed after {timeout} s",
                        wall_s=time.monotonic() - start), None
        if proc.returncode != 0 or not os.path.exists(out):
            return dict(status="error", reason=(proc.stderr.strip().splitlines() or ["?"])[-1],
                        wall_s=time.monotonic() - start), None
        p = read_packing(out)
        if p is None:
            return dict(status="error", reason="no packing written"), None
        a = p["attrs"]
        row = dict(status=a.get("status", "?"), reason=a.get("reason", ""),
                   phi_J=float(a.get("phi_J", math.nan)), sigma_hat_xy=float(a["sigma_hat_xy"]),
                   z=float(a["z"]), wall_s=float(a.get("wall_seconds", math.nan)),
                   rhs=float(a.get("solver_rhs_evals", math.nan)),
                   minimizations=float(a.get("minimizations", math.nan)))
        return row, p


def fmt(v):
    if isinstance(v, float):
        return f"{v:.10g}" if math.isfinite(v) else "nan"
    return str(v)


def plot(rows, out_dir, title):
    fig, axes = plt.subplots(len(ERRORS), len(COSTS), figsize=(11, 10), sharex="col")
    plotted, notes, clipped = [], [], False
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        ok = [r for r in mine if r["status"] == "jammed_certified"]
        colour = COLOUR.get(method, "black")
        label = method + (f"  [{len(mine) - len(ok)} failed]" if len(ok) < len(mine) else "")
        for row_ax, (err, _) in zip(axes, ERRORS):
            for ax, (cost, _) in zip(row_ax, COSTS):
                xs = [r[cost] if r in ok else math.nan for r in mine]
                ys = []
                for r in mine:
                    y = abs(r.get(err, math.nan))
                    clipped |= r in ok and y < FLOOR
                    ys.append(max(y, FLOOR) if r in ok else math.nan)
                ax.plot(xs, ys, color=colour, linewidth=1.2,
                        label=label if ax is axes[0][0] else None)
                for r, x, y in zip(mine, xs, ys):
                    if not math.isfinite(x):
                        continue
                    ax.plot([x], [y], marker=MARKER.get(method, "x"), color=colour,
                            linestyle="none", markersize=6,
                            fillstyle="full" if r["same_network"] == 1 else "none")
                    ax.annotate(r["setting"].split("=")[-1], (x, y), textcoords="offset points",
                                xytext=(3, 2), fontsize=6, color=colour)
        for r in mine:
            if r not in ok:
                reason = textwrap.shorten(r["reason"], width=110, placeholder=" ...")
                notes.append(f"FAILED {method} {r['setting']}: {r['status']} ({reason})")
            plotted.append({k: r.get(k, "") for k in FIELDS})
    for row_ax, (_, ylabel) in zip(axes, ERRORS):
        row_ax[0].set_ylabel(ylabel)
        for ax, (_, xlabel) in zip(row_ax, COSTS):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.25)
            if ax in axes[-1]:
                ax.set_xlabel(xlabel)
    fig.suptitle(title, fontsize=11)
    fig.legend(loc="center left", bbox_to_anchor=(1.0, 0.55), fontsize=8, frameon=False)
    notes.insert(0, "point labels: atol or dt; hollow: another contact network than the "
                    "reference's")
    if clipped:
        notes.append(f"errors below {FLOOR:g} drawn at {FLOOR:g}")
    fig.tight_layout(rect=(0, 0.02 + 0.016 * len(notes), 1, 1))
    fig.text(0.01, 0.005, "\n".join(notes), fontsize=7, va="bottom", ha="left",
             family="monospace")
    save_figure(fig, out_dir, "wp_compress", plotted)


def title_of(n, mu, seed, ref_row, ref_setting):
    return (f"wp_compress: compression jamming, N = {n}, mu = {mu}, seed {seed}; reference "
            f"{ref_setting} (phi_J {ref_row['phi_J']:.8f}, {ref_row['wall_s']:.0f} s)")


def replot(csv_path, out_dir):
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{csv_path}: {e.strerror}")
    if not rows or any(c not in rows[0] for c in FIELDS) or rows[0]["method"] != "reference":
        raise InputError(f"{csv_path}: not a wp_compress runs CSV (reference row first)")
    numeric = set(FIELDS) - {"method", "setting", "status", "reason"}
    for r in rows:
        for k in numeric:
            try:
                r[k] = float(r[k])
            except ValueError:
                r[k] = math.nan
    ref = rows[0]
    make_output_dir(out_dir)
    meta = ref["reason"].split(";") if ref["reason"] else []
    info = dict(kv.split("=", 1) for kv in meta if "=" in kv)
    plot(rows[1:], out_dir, title_of(info.get("N", "?"), info.get("mu", "?"),
                                     info.get("seed", "?"), ref, ref["setting"]))


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--replot":
        replot(sys.argv[2], sys.argv[3])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("jamode")
    ap.add_argument("out_dir")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--N", default="16")
    ap.add_argument("--seed", default="1")
    ap.add_argument("--mu", default="0.1")
    ap.add_argument("--timeout", type=float, default=900.0)
    args = ap.parse_args()
    if not os.access(args.jamode, os.X_OK):
        raise InputError(f"{args.jamode}: not an executable")
    make_output_dir(args.out_dir)
    common = ["--N", args.N, "--seed", args.seed, "--mu", args.mu, "--max-wall", "20"]
    ref_atol = "1e-12" if args.quick else "1e-13"
    ref_row, ref = run_one(args.jamode, common, "erk-bdf", ["--atol", ref_atol], args.timeout)
    if ref is None or ref_row["status"] != "jammed_certified":
        raise InputError(f"the reference run failed: {ref_row['status']} ({ref_row['reason']})")
    ref_row.update(method="reference", setting=f"erk-bdf atol={ref_atol}", d_phi_J=0.0,
                   d_sigma_hat_xy=0.0, d_z=0.0, delta_r=0.0, same_network=1,
                   reason=f"N={args.N};mu={args.mu};seed={args.seed}")
    rows = [ref_row]
    print(f"reference erk-bdf atol {ref_atol}: phi_J {ref_row['phi_J']:.10f}, Sigma_hat_xy "
          f"{ref_row['sigma_hat_xy']:.6g}, z {ref_row['z']:.4g}, {ref_row['rhs']:.0f} RHS, "
          f"{ref_row['wall_s']:.1f} s", flush=True)
    for method, extra, setting in settings(args.quick):
        row, p = run_one(args.jamode, common, method, extra, args.timeout)
        row.update(method=method, setting=setting)
        if p is not None and row["status"] == "jammed_certified":
            row.update(d_phi_J=abs(row["phi_J"] - ref_row["phi_J"]),
                       d_sigma_hat_xy=abs(row["sigma_hat_xy"] - ref_row["sigma_hat_xy"]),
                       d_z=abs(row["z"] - ref_row["z"]), delta_r=delta_r(p, ref),
                       same_network=int(p["network"] == ref["network"]))
        else:
            row.update(d_phi_J=math.nan, d_sigma_hat_xy=math.nan, d_z=math.nan,
                       delta_r=math.nan, same_network=0)
        rows.append(row)
        print(f"{method:11s} {setting:10s} {row['status']:17s} phi_J {fmt(row.get('phi_J', math.nan))}"
              f"  |dphi_J| {fmt(row['d_phi_J'])}  |dSigma| {fmt(row['d_sigma_hat_xy'])}"
              f"  dr {fmt(row['delta_r'])}  net {'same' if row['same_network'] else 'diff'}"
              f"  {fmt(row.get('rhs', math.nan))} RHS  {fmt(row.get('wall_s', math.nan))} s"
              + (f"  ({row['reason']})" if row["status"] != "jammed_certified" else ""),
              flush=True)
    with open(os.path.join(args.out_dir, "wp_compress_runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k, "")) for k in FIELDS})
    plot([r for r in rows if r["method"] != "reference"], args.out_dir,
         title_of(args.N, args.mu, args.seed, ref_row, f"erk-bdf atol={ref_atol}"))


if __name__ == "__main__":
    run_main(main)
