#!/usr/bin/python3
"""Work-precision figures of relaxations (validate/bench_relax).

Usage: /usr/bin/python3 validate/plot_wp_relax.py FILE.csv OUT_DIR

Reads the CSV of `bench_relax --csv FILE` and writes, per scene (N, mu, phi,
stopping rule), OUT_DIR/wp_relax_N<N>_mu<mu>_phi<phi>_<rule>.png: the
endpoint error against the tight reference (top: Delta r, the rms
displacement; bottom: |Delta Sigma_hat_xy|) against wall time per run (left)
and RHS evaluations (right; force evaluations for the fixed-step methods and
FIRE), log-log, one curve per method (Verlet: one per mass), points in the
order of the accuracy knob, labelled with log10(atol) or dt. A run that
reached another contact network than the reference is drawn hollow; a run
that did not converge (a cap, a solver error) is drawn as a red cross where
its error is known and listed with its status in the note under the axes.
Errors below FLOOR are drawn at FLOOR (the note says so). Each PNG gets a CSV
beside it with the plotted numbers (jamode_plot.save_figure).
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

FLOOR = 1e-16
COLOUR = {"arkode-erk": "tab:blue", "arkode-dirk": "tab:green", "cvode-bdf": "tab:orange",
          "erk-bdf": "tab:purple", "euler": "tab:brown", "verlet": "tab:gray",
          "fire": "tab:red"}
MARKER = {"arkode-erk": "o", "arkode-dirk": "s", "cvode-bdf": "^", "erk-bdf": "D",
          "euler": "v", "verlet": "P", "fire": "*"}
COLUMNS = ("N", "mu", "phi", "rule", "method", "setting", "status", "wall_s", "rhs",
           "delta_r", "same_network", "delta_sigma_hat_xy")
ERRORS = (("delta_r", r"endpoint $\Delta r$ from the reference"),
          ("delta_sigma_hat_xy", r"$|\Delta\hat\Sigma_{xy}|$ from the reference"))
COSTS = (("wall_s", "wall time per run [s]"), ("rhs", "force (RHS) evaluations"))


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def load(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}")
    if not rows:
        raise InputError(f"{path}: no rows")
    missing = [c for c in COLUMNS if c not in rows[0]]
    if missing:
        raise InputError(f"{path}: not a bench_relax CSV with Sigma_hat columns "
                         f"(missing {', '.join(missing)})")
    return rows


def curve_of(row):
    """Curve name: the method, and for Verlet its mass."""
    if row["method"] == "verlet":
        return "verlet " + row["setting"].split(",")[0]
    return row["method"]


def point_label(row):
    setting = row["setting"]
    if setting.startswith("atol="):
        return f"{math.log10(float(setting[5:])):.0f}"
    if "dt=" in setting:
        return setting.split("dt=")[1]
    return ""


def plot_scene(key, rows, out_dir):
    n, mu, phi, rule = key
    reference = [r for r in rows if r["method"] == "reference"]
    runs = [r for r in rows if r["method"] != "reference"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex="col")
    curves = []
    for r in runs:
        if curve_of(r) not in curves:
            curves.append(curve_of(r))
    plotted, notes, clipped = [], [], False
    for name in curves:
        mine = [r for r in runs if curve_of(r) == name]
        method = mine[0]["method"]
        colour = COLOUR.get(method, "black")
        style = dict(color=colour, marker=MARKER.get(method, "x"), markersize=6, linewidth=1.2,
                     linestyle=":" if method == "verlet" and "1e-03" in name else "-")
        converged = [r for r in mine if r["status"] == "converged"]
        label = name
        if len(converged) < len(mine):
            label += f"  [{len(mine) - len(converged)} not converged]"
        for row_ax, (err, _) in zip(axes, ERRORS):
            for ax, (cost, _) in zip(row_ax, COSTS):
                xs = [number(r[cost]) if r["status"] == "converged" else math.nan for r in mine]
                ys = []
                for r in mine:
                    y = abs(number(r[err]))
                    clipped |= r["status"] == "converged" and y < FLOOR
                    ys.append(max(y, FLOOR) if r["status"] == "converged" else math.nan)
                ax.plot(xs, ys, label=label if ax is axes[0][0] else None,
                        **{k: v for k, v in style.items() if k != "marker"})
                for r, x, y in zip(mine, xs, ys):
                    if not math.isfinite(x):
                        continue
                    same = r["same_network"] == "1"
                    ax.plot([x], [y], marker=style["marker"], color=colour, linestyle="none",
                            markersize=6, fillstyle="full" if same else "none")
                    text = point_label(r)
                    if text:
                        ax.annotate(text, (x, y), textcoords="offset points", xytext=(3, 2),
                                    fontsize=6, color=colour)
                for r in mine:
                    if r["status"] == "converged":
                        continue
                    x, y = number(r[cost]), abs(number(r[err]))
                    if math.isfinite(x) and math.isfinite(y) and x > 0:
                        ax.plot([x], [max(y, FLOOR)], marker="x", color="red", markersize=9,
                                markeredgewidth=2, linestyle="none")
        for r in mine:
            if r["status"] != "converged":
                notes.append(f"NOT CONVERGED {name} {r['setting']}: {r['status']} after "
                             f"{number(r['wall_s']):.3g} s (Delta r {number(r['delta_r']):.2g})")
            plotted.append(dict(N=n, mu=mu, phi=phi, rule=rule, curve=name,
                                setting=r["setting"], status=r["status"],
                                same_network=r["same_network"], wall_s=r["wall_s"], rhs=r["rhs"],
                                delta_r=r["delta_r"],
                                delta_sigma_hat_xy=r["delta_sigma_hat_xy"]))
    for row_ax, (_, ylabel) in zip(axes, ERRORS):
        row_ax[0].set_ylabel(ylabel)
        for ax, (_, xlabel) in zip(row_ax, COSTS):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.25)
            if ax in axes[1]:
                ax.set_xlabel(xlabel)
    ref_text = ""
    if reference:
        ref = reference[0]
        ref_text = (f"; reference {ref['setting']} ({number(ref['wall_s']):.3g} s, "
                    f"{int(number(ref['rhs']))} RHS)")
    fig.suptitle(f"bench_relax: N = {n}, mu = {mu}, phi = {phi}, {rule} rule{ref_text}",
                 fontsize=11)
    fig.legend(loc="center left", bbox_to_anchor=(1.0, 0.55), fontsize=8, frameon=False)
    notes.insert(0, "point labels: log10(atol), or dt; hollow: another contact network than "
                    "the reference's")
    if clipped:
        notes.append(f"errors below {FLOOR:g} drawn at {FLOOR:g}")
    fig.tight_layout(rect=(0, 0.02 + 0.018 * len(notes), 1, 1))
    fig.text(0.01, 0.005, "\n".join(notes), fontsize=7, va="bottom", ha="left",
             family="monospace")
    save_figure(fig, out_dir, f"wp_relax_N{n}_mu{mu}_phi{phi}_{rule}", plotted)


def main():
    if len(sys.argv) != 3:
        raise InputError("usage: plot_wp_relax.py FILE.csv OUT_DIR")
    rows = load(sys.argv[1])
    make_output_dir(sys.argv[2])
    keys = []
    for r in rows:
        key = (r["N"], r["mu"], r["phi"], r["rule"])
        if key not in keys:
            keys.append(key)
    for key in keys:
        plot_scene(key, [r for r in rows if (r["N"], r["mu"], r["phi"], r["rule"]) == key],
                   sys.argv[2])


if __name__ == "__main__":
    run_main(main)
