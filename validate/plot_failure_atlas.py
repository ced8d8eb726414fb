#!/usr/bin/python3
"""Figures of the failure and stability atlas (validate/failure_atlas).

Usage: /usr/bin/python3 validate/plot_failure_atlas.py DIR [OUT_DIR]

Reads DIR/failure_atlas_<study>.csv (and the _history files) written by
`failure_atlas --out DIR` and writes OUT_DIR/failure_atlas_<study>_figure.png
(OUT_DIR defaults to DIR), each with the plotted numbers beside it in
failure_atlas_<study>_figure.csv (jamode_plot.save_figure). A study whose CSV
is missing is skipped with a note. The figures:

  verlet     the force residual left at the end (max|F| / <f_n> of the
             relaxed state) and the measured growth per step of the unstable
             mode, against dt / dt_crit; the predicted growth (largest
             eigenvalue of the scheme's step map) as a line.
  erk-stall  h rho over the real stability interval, and the force residual
             max|F| / <f_n>, against time, one line per run, per scene.
  bdf-order  BDF order and step size against time, order cap 5 and 2.
  fire       force evaluations to converge and the largest dt used, against
             dt_max / (2 / omega_max).
  chatter    events and wall time with and without chatter holds.
  grazing    contact window / step in use against delta_max (seen or missed),
             and the free disk's displacement against the prediction.
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

STATUS_STYLE = {
    "converged": dict(marker="o", color="tab:green", label="converged"),
    "unjammed": dict(marker="o", color="tab:olive", label="unjammed"),
    "step_cap": dict(marker="s", color="tab:orange", label="step cap (no convergence)"),
    "wall_cap": dict(marker="s", color="tab:brown", label="wall cap"),
    "solver_error": dict(marker="X", color="tab:red", label="diverged (solver error)"),
}


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def load(directory, name, required=True):
    path = os.path.join(directory, f"failure_atlas_{name}.csv")
    if not os.path.exists(path):
        if required:
            print(f"skipping {name}: no {path}")
        return None
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}")
    if not rows:
        raise InputError(f"{path}: no rows")
    return rows


def need(rows, path, columns):
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        raise InputError(f"{path}: missing columns {', '.join(missing)}")


def unique(rows, key):
    seen = []
    for r in rows:
        if r[key] not in seen:
            seen.append(r[key])
    return seen


# --------------------------------------------------------------------- verlet

def plot_verlet(directory, out_dir):
    rows = load(directory, "verlet")
    if rows is None:
        return
    need(rows, "verlet", ("scene", "mu", "ratio", "status", "final_max_force_over_fn",
                          "growth_measured", "growth_predicted", "growth_predicted_stick",
                          "dt_crit", "dt_crit_stick"))
    history = load(directory, "verlet_history", required=False) or []
    scenes = unique(rows, "scene")
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
    plotted = []
    colours = ["tab:blue", "tab:purple", "tab:cyan"]
    labelled = set()
    for scene, colour in zip(scenes, colours):
        mine = [r for r in rows if r["scene"] == scene]
        xs = [number(r["ratio"]) for r in mine]
        ys = [max(number(r["final_max_force_over_fn"]), 1e-12) for r in mine]
        axes[0].plot(xs, ys, color=colour, linewidth=0.8, alpha=0.6, label=scene)
        for r, x, y in zip(mine, xs, ys):
            style = STATUS_STYLE.get(r["status"], dict(marker="x", color="k", label=r["status"]))
            label = style["label"] if r["status"] not in labelled else None
            labelled.add(r["status"])
            axes[0].plot([x], [y], linestyle="none", marker=style["marker"], color=style["color"],
                         markeredgecolor=colour, markersize=6, label=label)
        # The paper's rule (K_max < 1e-20) on the same runs: where it stopped above the limit.
        fooled = [r for r in mine if r.get("paper_status") == "converged" and number(r["ratio"]) > 1]
        if fooled:
            axes[0].plot([number(r["ratio"]) for r in fooled],
                         [number(r["paper_max_force_over_fn"]) for r in fooled], linestyle="none",
                         marker="^", fillstyle="none", color="k", markersize=9,
                         label="paper rule (K_max < 1e-20) says converged"
                         if "paper" not in labelled else None)
            labelled.add("paper")
        stick = number(mine[0]["dt_crit_stick"]) / number(mine[0]["dt_crit"])
        if abs(stick - 1) > 1e-6:
            axes[0].axvline(stick, color=colour, linestyle=":", linewidth=1)
            axes[0].annotate("limit with every\ncontact sticking", (stick, 1e-4), rotation=90,
                             fontsize=7, color=colour, ha="right", va="bottom")
        axes[1].plot(xs, [number(r["growth_predicted"]) for r in mine], color=colour, linewidth=1,
                     label=f"{scene}: predicted")
        if abs(stick - 1) > 1e-6:
            axes[1].plot(xs, [number(r["growth_predicted_stick"]) for r in mine], color=colour,
                         linewidth=1, linestyle=":", label=f"{scene}: predicted, all sticking")
        good = [r for r in mine if math.isfinite(number(r["growth_measured"]))]
        axes[1].plot([number(r["ratio"]) for r in good], [number(r["growth_measured"]) for r in good],
                     linestyle="none", marker="o", fillstyle="none", color=colour,
                     label=f"{scene}: measured")
        for r in mine:
            plotted.append(dict(panel="outcome+growth", scene=scene, ratio=r["ratio"],
                                status=r["status"], paper_status=r.get("paper_status", ""),
                                paper_max_force_over_fn=r.get("paper_max_force_over_fn", ""),
                                final_max_force_over_fn=r["final_max_force_over_fn"],
                                growth_measured=r["growth_measured"],
                                growth_predicted=r["growth_predicted"],
                                growth_predicted_stick=r["growth_predicted_stick"]))
    for ax in axes[:2]:
        ax.axvline(1.0, color="gray", linestyle="--", linewidth=1)
        ax.set_xscale("log")
        ax.set_xlabel(r"$dt / dt_{crit}$  ($dt_{crit}$ from the stiffest mode, as relaxed)")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].axhline(1e-6, color="gray", linestyle=":", linewidth=1)
    axes[0].set_yscale("log")
    axes[0].set_ylabel(r"residual at the end  max$|F|$ / $\langle f_n\rangle$ (relaxed)")
    axes[0].set_title("outcome (step cap 50000)", fontsize=10)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].axhline(1.0, color="gray", linestyle=":", linewidth=1)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("growth per step of the unstable mode")
    axes[1].set_title("growth: measured vs the step map's eigenvalue", fontsize=10)
    axes[1].legend(fontsize=6, loc="upper left")
    # Speed history of the frictionless runs just below and above the limit.
    picks = ("0.98", "0.995", "1.005", "1.02", "1.05")
    cmap = plt.get_cmap("coolwarm")
    scene0 = scenes[0]
    for n, ratio in enumerate(picks):
        hh = [h for h in history if h["scene"] == scene0 and h["ratio"] == ratio]
        if not hh:
            continue
        axes[2].plot([number(h["step"]) for h in hh], [max(number(h["max_speed"]), 1e-16) for h in hh],
                     color=cmap(n / (len(picks) - 1)), linewidth=1, label=f"dt = {ratio} dt_crit")
        for h in hh:
            plotted.append(dict(panel="speed", scene=scene0, ratio=ratio, step=h["step"],
                                max_speed=h["max_speed"]))
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("step")
    axes[2].set_ylabel(r"max$_i |v_i|$")
    axes[2].set_title(f"{scene0}: speeds just below and above the limit", fontsize=10)
    axes[2].legend(fontsize=7)
    axes[2].grid(True, which="both", alpha=0.25)
    fig.suptitle("velocity Verlet beyond its stability limit (inertial model, m = b_n = 1, N = 32, "
                 "phi = 0.86; relaxed packing displaced by 1e-5)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_verlet_figure", plotted)


# --------------------------------------------------------------------- erk-stall

RUN_STYLE = {
    "arkode-erk atol 1e-12": dict(color="tab:blue", linestyle="-"),
    "arkode-erk atol 1e-14": dict(color="tab:cyan", linestyle="-"),
    "arkode-erk rtol 1e-6 atol 1e-14": dict(color="tab:gray", linestyle="--"),
    "arkode-erk atol 1e-12 margin 1e-13": dict(color="tab:olive", linestyle=":"),
    "erk-bdf (default)": dict(color="tab:purple", linestyle="-"),
    "cvode-bdf": dict(color="tab:orange", linestyle="-"),
}


def plot_erk_stall(directory, out_dir):
    rows = load(directory, "erk-stall_history")
    if rows is None:
        return
    need(rows, "erk-stall_history", ("scene", "run", "t", "h_rho_over_interval", "rel_force", "phase"))
    scenes = unique(rows, "scene")
    fig, axes = plt.subplots(2, len(scenes), figsize=(6.2 * len(scenes), 7), sharex="col",
                             squeeze=False)
    plotted = []
    for col, scene in enumerate(scenes):
        mine = [r for r in rows if r["scene"] == scene]
        for run in unique(mine, "run"):
            rr = [r for r in mine if r["run"] == run]
            style = RUN_STYLE.get(run, dict(color="k", linestyle="-"))
            t = [number(r["t"]) for r in rr]
            hr = [number(r["h_rho_over_interval"]) for r in rr]
            rel = [max(number(r["rel_force"]), 1e-12) for r in rr]
            axes[0][col].plot(t, hr, linewidth=1, label=run, **style)
            axes[1][col].plot(t, rel, linewidth=1, label=run, **style)
            for r in rr:
                plotted.append(dict(scene=scene, run=run, t=r["t"], phase=r["phase"],
                                    h_rho_over_interval=r["h_rho_over_interval"],
                                    rel_force=r["rel_force"]))
            switch = [number(r["t"]) for r in rr if r["phase"] == "bdf"]
            if run.startswith("erk-bdf") and switch:
                for ax in (axes[0][col], axes[1][col]):
                    ax.axvline(switch[0], color=style["color"], linestyle=":", linewidth=1)
                axes[0][col].annotate("erk-bdf: to BDF", (switch[0], 0.05), rotation=90,
                                      fontsize=7, color=style["color"], ha="right")
        axes[0][col].axhline(1.0, color="gray", linestyle="--", linewidth=1)
        axes[0][col].set_yscale("log")
        axes[0][col].set_ylim(1e-2, 300)
        axes[0][col].set_ylabel(r"$h \rho$ / stability interval (3.31)")
        axes[0][col].set_title(scene, fontsize=10)
        if any(number(r["rel_force"]) == 0 for r in mine):
            axes[1][col].annotate("0 (no load-bearing network left) drawn at 1e-12", (1e-2, 2e-12),
                                  fontsize=7, color="gray")
        axes[1][col].axhline(1e-6, color="gray", linestyle="--", linewidth=1)
        axes[1][col].annotate("strict rule", (1e-2, 1.3e-6), fontsize=7, color="gray")
        axes[1][col].set_yscale("log")
        axes[1][col].set_xscale("log")
        axes[1][col].set_xlabel(r"$t$  [$b_n \sigma_s / K$]")
        axes[1][col].set_ylabel(r"max$|F|$ / $\langle f_n\rangle$")
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.25)
    axes[0][0].legend(fontsize=7, loc="lower right")
    fig.suptitle("explicit RK near jamming: the step pinned at the stability boundary, the "
                 "residual floored (overdamped, N = 16)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_erk-stall_figure", plotted)


# --------------------------------------------------------------------- bdf-order

def plot_bdf_order(directory, out_dir):
    rows = load(directory, "bdf-order_history")
    if rows is None:
        return
    need(rows, "bdf-order_history", ("scene", "ordering", "max_order", "atol", "rtol", "t", "h",
                                     "order", "rel_force"))
    keys = []
    for r in rows:
        k = (r["scene"], r["ordering"], r["atol"], r["rtol"])
        if k not in keys:
            keys.append(k)
    fig, axes = plt.subplots(len(keys), 3, figsize=(14, 2.6 * len(keys)), squeeze=False)
    plotted = []
    for row, key in enumerate(keys):
        mine = [r for r in rows if (r["scene"], r["ordering"], r["atol"], r["rtol"]) == key]
        for q, colour in (("5", "tab:blue"), ("2", "tab:orange")):
            rr = [r for r in mine if r["max_order"] == q]
            if not rr:
                continue
            t = [number(r["t"]) for r in rr]
            axes[row][0].step(t, [int(r["order"]) for r in rr], where="post", color=colour,
                              linewidth=0.7, label=f"max order {q}")
            axes[row][1].plot(t, [number(r["h"]) for r in rr], color=colour, linewidth=0.7)
            axes[row][2].plot(t, [max(number(r["rel_force"]), 1e-12) for r in rr], color=colour,
                              linewidth=0.7)
            for r in rr:
                plotted.append(dict(scene=key[0], ordering=key[1], atol=key[2], rtol=key[3],
                                    max_order=q, t=r["t"], h=r["h"], order=r["order"],
                                    rel_force=r["rel_force"]))
        tol = f"atol {float(key[2]):g}" + (f", rtol {float(key[3]):g}" if float(key[3]) > 0 else "")
        axes[row][0].set_ylabel(f"{key[0]}\n{key[1]}, {tol}\norder", fontsize=7)
        axes[row][0].set_ylim(0.5, 5.5)
        axes[row][1].set_ylabel("step h")
        axes[row][1].set_yscale("log")
        axes[row][2].set_ylabel(r"max$|F|$/$\langle f_n\rangle$")
        axes[row][2].set_yscale("log")
        for ax in axes[row]:
            ax.set_xscale("log")
            ax.grid(True, which="both", alpha=0.25)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel(r"$t$")
    fig.suptitle("cvode-bdf: order, step and residual histories, maximum order 5 and 2 (steps "
                 "5% apart after the first 100, and every step of the last 300)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_bdf-order_figure", plotted)


# --------------------------------------------------------------------- fire

START_STYLE = {
    "random": dict(linestyle="-", marker="o"),
    "near-minimum": dict(linestyle="--", marker="s"),
    "near-minimum, dt0 = dt_max": dict(linestyle=":", marker="^"),
}


def plot_fire(directory, out_dir):
    rows = load(directory, "fire")
    if rows is None:
        return
    need(rows, "fire", ("scene", "start", "ratio", "status", "force_evals", "max_dt_used",
                        "dt_crit", "default"))
    starts = unique(rows, "start")
    fig, axes = plt.subplots(1, len(starts) + 1, figsize=(4.2 * (len(starts) + 1), 4.2))
    plotted = []
    colours = {s: c for s, c in zip(unique(rows, "scene"), ("tab:blue", "tab:purple"))}
    labelled = set()
    for col, start in enumerate(starts):
        ax = axes[col]
        for scene in unique(rows, "scene"):
            mine = [r for r in rows if r["scene"] == scene and r["start"] == start]
            if not mine:
                continue
            xs = [number(r["ratio"]) for r in mine]
            evals = [max(number(r["force_evals"]), 1) for r in mine]
            ax.plot(xs, evals, color=colours[scene], linewidth=0.8,
                    label=scene if col == 0 else None)
            used = [number(r["max_dt_used"]) / number(r["dt_crit"]) for r in mine]
            axes[-1].plot(xs, used, color=colours[scene], linewidth=0.8,
                          linestyle=("-", "--", ":")[col % 3], marker=("o", "s", "^")[col % 3],
                          markersize=4, label=f"{scene}, {start}")
            for r, x, y in zip(mine, xs, evals):
                st = STATUS_STYLE.get(r["status"], dict(marker="x", color="k", label=r["status"]))
                label = st["label"] if r["status"] not in labelled else None
                labelled.add(r["status"])
                ax.plot([x], [y], linestyle="none", marker=st["marker"], color=st["color"],
                        markersize=5, label=label)
                if r["default"] == "1":
                    ax.plot([x], [y], linestyle="none", marker="*", color="k", markersize=12,
                            fillstyle="none",
                            label="default dt_max = 0.5" if "default" not in labelled else None)
                    labelled.add("default")
                plotted.append(dict(scene=scene, start=start, ratio=r["ratio"], status=r["status"],
                                    force_evals=r["force_evals"],
                                    max_dt_over_dt_crit=number(r["max_dt_used"]) / number(r["dt_crit"]),
                                    default=r["default"]))
        ax.set_title(f"start: {start}", fontsize=9)
        ax.set_ylabel("force evaluations (to the strict rule, or to the failure)", fontsize=8)
        ax.set_yscale("log")
    for ax in axes[:-1]:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="lower left")
    axes[-1].axhline(1.0, color="gray", linestyle="--", linewidth=1)
    axes[-1].set_yscale("log")
    axes[-1].set_ylabel(r"largest dt used / (2 / $\omega_{max}$)", fontsize=8)
    axes[-1].set_title("the step FIRE actually took", fontsize=9)
    axes[-1].legend(fontsize=5, loc="upper left")
    for ax in axes:
        ax.axvline(1.0, color="gray", linestyle="--", linewidth=1)
        ax.set_xscale("log")
        ax.set_xlabel(r"dt_max / (2 / $\omega_{max}$)")
        ax.grid(True, which="both", alpha=0.25)
    fig.suptitle("FIRE 2.0 with dt_max across the kick-drift limit 2/omega_max (inertial model, "
                 "m = 1, N = 32, phi = 0.86)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_fire_figure", plotted)


# --------------------------------------------------------------------- chatter

def plot_chatter(directory, out_dir):
    rows = load(directory, "chatter")
    if rows is None:
        return
    need(rows, "chatter", ("backend", "holds", "t_end", "events", "wall_s", "chatter_holds",
                           "event_bound", "steps"))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    plotted = []
    groups = []
    for r in rows:
        g = (r["backend"], r["t_end"])
        if g not in groups:
            groups.append(g)
    width = 0.38
    for k, (backend, t_end) in enumerate(groups):
        for holds, offset, colour in (("0", -width / 2, "tab:red"), ("1", width / 2, "tab:green")):
            rr = [r for r in rows if r["backend"] == backend and r["t_end"] == t_end and
                  r["holds"] == holds]
            if not rr:
                continue
            r = rr[0]
            label = ("without holds" if holds == "0" else "with holds (default)") if k == 0 else None
            axes[0].bar(k + offset, max(number(r["events"]), 0.5), width, color=colour, label=label)
            if number(r["events"]) == 0:
                axes[0].annotate(f"no event seen\n({int(number(r['steps']))} step)", (k + offset, 0.6),
                                 ha="center", va="bottom", fontsize=6, rotation=90)
            axes[1].bar(k + offset, number(r["wall_s"]) * 1e3, width, color=colour, label=label)
            plotted.append(dict(backend=backend, t_end=t_end, holds=holds, events=r["events"],
                                chatter_holds=r["chatter_holds"], wall_s=r["wall_s"]))
    names = [f"{b}\nt = {float(t):g}" for b, t in groups]
    for ax in axes:
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(names, fontsize=7)
        ax.set_yscale("log")
        ax.grid(True, axis="y", which="both", alpha=0.25)
    axes[0].set_ylabel("events (0 drawn at 0.5)")
    axes[0].legend(fontsize=7)
    axes[1].set_ylabel("wall time [ms]")
    fig.suptitle("a contact driven through stick-slip at 1e7 Hz (1000 and 10000 periods): "
                 "events and cost with and without chatter holds", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_chatter_figure", plotted)


# --------------------------------------------------------------------- grazing

def plot_grazing(directory, out_dir):
    rows = load(directory, "grazing")
    if rows is None:
        return
    need(rows, "grazing", ("variant", "backend", "locator", "atol", "max_step", "delta_max",
                           "window", "h_at_graze", "seen", "displacement",
                           "displacement_predicted"))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    plotted = []
    settings = []
    for r in rows:
        k = (r["variant"], r["atol"], r["max_step"])
        if k not in settings:
            settings.append(k)
    cmap = plt.get_cmap("viridis")
    for ax, backend in zip(axes[:2], ("arkode-erk", "cvode-bdf")):
        for n, key in enumerate(settings):
            colour = cmap(n / max(len(settings) - 1, 1))
            mine = [r for r in rows if (r["variant"], r["atol"], r["max_step"]) == key and
                    r["backend"] == backend and r["locator"] == "jamode"]
            if not mine:
                continue
            label = (f"free, max_step {float(key[2]):g}" if key[0] == "free" and float(key[2]) > 0
                     else "free, no max_step" if key[0] == "free"
                     else f"clock, atol {float(key[1]):g}")
            xs = [number(r["delta_max"]) for r in mine]
            ys = [number(r["window"]) / number(r["h_at_graze"]) for r in mine]
            ax.plot(xs, ys, color=colour, linewidth=0.6, alpha=0.5)
            for r, x, y in zip(mine, xs, ys):
                seen = r["seen"] == "1"
                ax.plot([x], [y], linestyle="none", marker="o" if seen else "x",
                        fillstyle="full" if seen else "none", color=colour, markersize=5,
                        label=label if r is mine[0] else None)
                plotted.append(dict(backend=backend, variant=key[0], atol=key[1], max_step=key[2],
                                    delta_max=r["delta_max"], window_over_h=y, seen=r["seen"]))
        ax.axhline(1.0, color="gray", linestyle="--", linewidth=1)
        ax.axhline(2.0, color="gray", linestyle=":", linewidth=1)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\delta_{max}$ (largest overlap of the graze)")
        ax.set_ylabel(r"contact window $2\sqrt{2\sigma\delta_{max}}/v$ / step in use")
        ax.set_title(f"{backend} (EventLocator): o seen, x missed", fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
    axes[0].legend(fontsize=6, loc="lower right")
    # The missed contact's effect: the free disk's displacement.
    xs = sorted({number(r["delta_max"]) for r in rows})
    pred = {number(r["delta_max"]): number(r["displacement_predicted"]) for r in rows}
    axes[2].plot(xs, [pred[x] for x in xs], color="k", linewidth=1,
                 label=r"predicted $\frac{4}{3}\delta_{max}\sqrt{2\sigma\delta_{max}}/v$")
    seen = [r for r in rows if r["seen"] == "1" and r["locator"] == "jamode"]
    axes[2].plot([number(r["delta_max"]) for r in seen],
                 [max(number(r["displacement"]), 1e-18) for r in seen], linestyle="none",
                 marker="o", markersize=3, color="tab:green", alpha=0.5, label="measured, seen")
    missed = [r for r in rows if r["seen"] == "0" and r["locator"] == "jamode"]
    axes[2].plot([number(r["delta_max"]) for r in missed],
                 [max(number(r["displacement"]), 1e-18) for r in missed], linestyle="none",
                 marker="x", markersize=4, color="tab:red", alpha=0.5,
                 label="measured, missed (roundoff)")
    for atol, style in ((1e-12, ":"), (1e-8, "--")):
        axes[2].axhline(atol, color="gray", linestyle=style, linewidth=1)
        axes[2].annotate(f"atol {atol:g}", (xs[0], atol * 1.5), fontsize=7, color="gray")
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_ylim(1e-18, 1)
    axes[2].set_xlabel(r"$\delta_{max}$")
    axes[2].set_ylabel("free disk's displacement (the contact's effect)")
    axes[2].set_title("what a missed graze leaves out", fontsize=9)
    axes[2].legend(fontsize=6, loc="upper left")
    axes[2].grid(True, which="both", alpha=0.25)
    for r in rows:
        plotted.append(dict(backend=r["backend"], locator=r["locator"], variant=r["variant"],
                            atol=r["atol"], max_step=r["max_step"], delta_max=r["delta_max"],
                            displacement=r["displacement"],
                            displacement_predicted=r["displacement_predicted"], seen=r["seen"]))
    fig.suptitle("grazing contacts: one disk driven past another at v = 0.1 (overlap rising to "
                 r"$\delta_{max}$ and back)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_grazing_figure", plotted)


# ---------------------------------------------------------------------- mirror

def plot_mirror(directory, out_dir):
    rows = load(directory, "mirror")
    if rows is None:
        return
    need(rows, "mirror", ("method", "mu", "seed", "max_displacement", "sigma_hat_xy",
                          "minus_sigma_hat_xy_mirror", "same_network"))
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 4.0))
    styles = {"erk-bdf": dict(color="tab:blue", label="default (erk-bdf)"),
              "fire": dict(color="tab:red", label="FIRE")}
    markers = {0.1: "o", 1.0: "s"}
    plotted = []
    for method in unique(rows, "method"):
        st = styles.get(method, dict(color="k", label=method))
        for mu in unique(rows, "mu"):
            mine = [r for r in rows if r["method"] == method and r["mu"] == mu]
            if not mine:
                continue
            m = markers.get(number(mu), "^")
            label = f"{st['label']}, mu = {mu}"
            seeds = [number(r["seed"]) for r in mine]
            dr = [max(number(r["max_displacement"]), 1e-16) for r in mine]
            axes[0].plot(seeds, dr, linestyle="none", marker=m, color=st["color"],
                         fillstyle="full" if number(mu) > 0.5 else "none", label=label)
            a = [number(r["sigma_hat_xy"]) for r in mine]
            b = [number(r["minus_sigma_hat_xy_mirror"]) for r in mine]
            axes[1].plot(a, b, linestyle="none", marker=m, color=st["color"],
                         fillstyle="full" if number(mu) > 0.5 else "none", label=label)
            plotted += [dict(method=method, mu=mu, seed=r["seed"], max_displacement=d,
                             sigma_hat_xy=x, minus_sigma_hat_xy_mirror=y,
                             same_network=r["same_network"])
                        for r, d, x, y in zip(mine, dr, a, b)]
    axes[0].axhline(1e-6, color="gray", linestyle="--", linewidth=1)
    axes[0].set_yscale("log")
    axes[0].set_xlabel("seed")
    axes[0].set_ylabel("largest distance of a disk from its mirror image", fontsize=8)
    axes[0].set_title("the two ends, disk by disk (dashed: the check, 1e-6)", fontsize=9)
    axes[0].legend(fontsize=7)
    lim = max([abs(number(p["sigma_hat_xy"])) for p in plotted] +
              [abs(number(p["minus_sigma_hat_xy_mirror"])) for p in plotted] + [0.1]) * 1.1
    axes[1].plot([-lim, lim], [-lim, lim], color="gray", linewidth=0.8)
    axes[1].set_xlim(-lim, lim)
    axes[1].set_ylim(-lim, lim)
    axes[1].set_xlabel(r"$\hat\Sigma_{xy}$ from the start")
    axes[1].set_ylabel(r"$-\hat\Sigma_{xy}$ from its mirror image")
    axes[1].set_title("on the diagonal: the mirror image's packing", fontsize=9)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.25)
    fig.suptitle("A compression from a start and from its mirror image x -> -x (N = 16, "
                 "phi0 = 0.5, dphi = 1e-3): only the rounding differs", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_dir, "failure_atlas_mirror_figure", plotted)


def main():
    if len(sys.argv) not in (2, 3):
        raise InputError("usage: plot_failure_atlas.py DIR [OUT_DIR]")
    directory = sys.argv[1]
    out_dir = sys.argv[2] if len(sys.argv) == 3 else directory
    if not os.path.isdir(directory):
        raise InputError(f"{directory}: not a directory")
    make_output_dir(out_dir)
    for plot in (plot_verlet, plot_erk_stall, plot_bdf_order, plot_fire, plot_chatter,
                 plot_grazing, plot_mirror):
        plot(directory, out_dir)


if __name__ == "__main__":
    run_main(main)
