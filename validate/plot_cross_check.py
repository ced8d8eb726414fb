#!/usr/bin/python3
"""Figures of the integrator cross-check (validate/cross_check).

Usage: /usr/bin/python3 validate/plot_cross_check.py DIR

Reads DIR/cross_check_*.csv (written by `cross_check --out DIR`) and writes
into DIR, each PNG with a CSV of its plotted numbers beside it
(jamode_plot.save_figure):

  cross_check_verlet_figure.png  velocity Verlet against ARKODE on the inertial
      model, one panel per scene: the error at the scene's end time in
      positions, angles, velocities, spins and stretches against dt, log-log,
      with a slope-2 guide (and a slope-1 guide where the fitted order is
      near 1), the fitted slopes (over the dt range of cross_check_verlet_fits)
      in the legend. On the collision that creates a sticking contact the
      series drawn in full is dt = t_c / (n + 1/2) (creation in mid-step); the
      dash-dotted line is its creation offset |w| (t_{n+1} - t_c), and grey
      markers show the dt = 0.1/2^k sweep's position errors and offsets.
      The last panel is ARKODE's own convergence: position error against atol
      per scene, with the line 10 atol.
  cross_check_work_precision_figure.png  position error against force evaluations
      for verlet (dt = 0.1/2^k) and arkode-erk (its atol sweep) on every scene.
  cross_check_mass_figure.png  the m -> 0 limit: the largest and the final
      difference |r_inertial - r_overdamped| (and the same for the angles)
      against m with a slope-1 guide and the fitted slopes (left); the
      difference over time for each m (middle); the cost of each inertial run
      and of the overdamped one, with the least number of steps that
      Dormand-Prince's stability on the eigenvalue -b_n / m allows (right).
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

QUANTITIES = [("position", "positions $|\\Delta r|$", "tab:blue", "o"),
              ("angle", "angles $|\\Delta\\theta|$", "tab:orange", "s"),
              ("velocity", "velocities $|\\Delta v|$", "tab:green", "^"),
              ("spin", "spins $|\\Delta\\omega|$", "tab:red", "v"),
              ("xi", "stretches $|\\Delta\\xi|$", "tab:purple", "D")]
SCENE_COLOUR = {"collide-mu0": "tab:gray", "collide": "tab:red", "collide-slide": "tab:orange",
                "stick": "tab:blue", "stick-slip": "tab:green"}


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def load(directory, name, columns):
    path = os.path.join(directory, f"cross_check_{name}.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}")
    if not rows:
        raise InputError(f"{path}: no rows")
    missing = [c for c in columns if c not in rows[0]]
    if missing:
        raise InputError(f"{path}: not a cross_check CSV (missing columns {', '.join(missing)})")
    return rows


def ordered(values):
    out = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def guide(ax, xs, ys, order, label, style=":", lift=3.0):
    """A line of slope `order` through the geometric middle of the points,
    raised by the factor `lift` so that it does not hide them."""
    pts = [(x, y) for x, y in zip(xs, ys) if y > 0 and math.isfinite(y)]
    if len(pts) < 2:
        return
    lx = sum(math.log(x) for x, _ in pts) / len(pts)
    ly = sum(math.log(y) for _, y in pts) / len(pts) + math.log(lift)
    x0, x1 = min(x for x, _ in pts), max(x for x, _ in pts)
    ax.plot([x0, x1], [math.exp(ly + order * (math.log(x0) - lx)),
                       math.exp(ly + order * (math.log(x1) - lx))],
            color="black", linestyle=style, linewidth=1, label=label)


def plot_verlet(directory):
    rows = load(directory, "verlet", ("scene", "series", "backend", "value", "err_position",
                                      "t0", "t1", "creation_offset", "rhs"))
    fits = load(directory, "verlet_fits", ("scene", "series", "quantity", "slope", "dt_min",
                                           "dt_max"))
    scenes = ordered(r["scene"] for r in rows)
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.4))
    plotted = []
    for ax, scene in zip(axes.flat, scenes):
        mine = [r for r in rows if r["scene"] == scene and r["backend"] == "verlet"]
        series = ordered(r["series"] for r in mine)
        # The series whose every quantity is drawn: mid-step where there is one
        # (its fractions of a step are all 1/2), else the dt sweep.
        main = "mid-step" if "mid-step" in series else "sweep"
        drawn = [r for r in mine if r["series"] == main]
        dts = [number(r["value"]) for r in drawn]
        mine_fits = [f for f in fits if f["scene"] == scene and f["series"] == main]
        slope = {f["quantity"]: number(f["slope"]) for f in mine_fits}
        lo = min((number(f["dt_min"]) for f in mine_fits), default=math.nan)
        hi = max((number(f["dt_max"]) for f in mine_fits), default=math.nan)
        for q, label, colour, marker in QUANTITIES:
            ys = [number(r["err_" + q]) for r in drawn]
            if not any(math.isfinite(y) and y > 0 for y in ys):
                continue
            ax.plot(dts, ys, marker=marker, color=colour, markersize=4, linewidth=1,
                    label=f"{label}: slope {slope.get(q, math.nan):.2f}")
            for dt, y in zip(dts, ys):
                plotted.append(dict(figure="verlet", scene=scene, series=main, quantity=q, dt=dt,
                                    error=y))
        positions = [number(r["err_position"]) for r in drawn]
        # (the CSV's dt_min and dt_max are rounded: compare with a margin)
        fitted = [(d, y) for d, y in zip(dts, positions)
                  if lo * (1 - 1e-4) <= d <= hi * (1 + 1e-4)]
        order = 1 if slope.get("position", 2) < 1.5 else 2
        guide(ax, [d for d, _ in fitted], [y for _, y in fitted], order, f"slope {order}")
        if main == "mid-step":
            offsets = [number(r["creation_offset"]) for r in drawn]
            ax.plot(dts, offsets, color="black", linestyle="-.", linewidth=1, marker="x",
                    markersize=4, label=r"creation offset $|w|(t_{n+1}-t_c)$, mid-step")
            sweep = [r for r in mine if r["series"] == "sweep"]
            sweep_fit = {f["quantity"]: number(f["slope"]) for f in fits
                         if f["scene"] == scene and f["series"] == "sweep"}
            ax.plot([number(r["value"]) for r in sweep],
                    [number(r["err_position"]) for r in sweep], marker="o", color="tab:gray",
                    fillstyle="none", linestyle="none", markersize=6,
                    label="positions, dt = 0.1/2^k: slope "
                          f"{sweep_fit.get('position', math.nan):.2f}")
            ax.plot([number(r["value"]) for r in sweep],
                    [number(r["creation_offset"]) for r in sweep], marker="+", color="tab:gray",
                    linestyle="none", markersize=6, label="creation offset, dt = 0.1/2^k")
            for r in drawn + sweep:
                plotted.append(dict(figure="verlet", scene=scene, series=r["series"],
                                    quantity="creation_offset", dt=r["value"],
                                    error=r["creation_offset"]))
            for r in sweep:
                plotted.append(dict(figure="verlet", scene=scene, series="sweep",
                                    quantity="position", dt=r["value"], error=r["err_position"]))
        if math.isfinite(lo):
            ax.axvspan(lo, hi, color="0.92", zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("verlet dt" + ("  (mid-step: dt = t_c / (n + 1/2))" if main == "mid-step"
                                     else ""))
        ax.set_ylabel("error at the end time")
        ax.set_title(f"{scene}: t in [{number(mine[0]['t0']):.3f}, {number(mine[0]['t1']):.3f}]",
                     fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=6.5, loc="upper left")
    # Last panel: ARKODE against its own reference, every scene.
    ax = axes.flat[len(scenes)] if len(scenes) < axes.size else None
    if ax is not None:
        for scene in scenes:
            ark = [r for r in rows if r["scene"] == scene and r["backend"] == "arkode-erk"]
            ax.plot([number(r["value"]) for r in ark], [number(r["err_position"]) for r in ark],
                    marker="o", color=SCENE_COLOUR.get(scene, "tab:brown"), markersize=4,
                    label=scene)
            for r in ark:
                plotted.append(dict(figure="arkode", scene=scene, series="atol",
                                    quantity="position", dt=r["value"], error=r["err_position"]))
        atols = sorted({number(r["value"]) for r in rows if r["backend"] == "arkode-erk"})
        ax.plot(atols, [10 * a for a in atols], color="black", linestyle=":", linewidth=1,
                label="10 atol")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("arkode-erk atol")
        ax.set_ylabel(r"position error $|\Delta r|$ at the end time")
        ax.set_title("arkode-erk against its atol 1e-14 run", fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=7)
        for extra in list(axes.flat)[len(scenes) + 1:]:
            extra.set_visible(False)
    fig.suptitle("velocity Verlet against arkode-erk (atol 1e-14) on the inertial model, "
                 "m = b_n = 1 (grey band: the fitted dt range)", fontsize=11)
    fig.tight_layout()
    save_figure(fig, directory, "cross_check_verlet_figure", plotted)

    fig, ax = plt.subplots(figsize=(7.5, 5))
    plotted = []
    for scene in scenes:
        colour = SCENE_COLOUR.get(scene, "tab:brown")
        ark = [r for r in rows if r["scene"] == scene and r["backend"] == "arkode-erk"]
        ver = [r for r in rows if r["scene"] == scene and r["backend"] == "verlet"
               and r["series"] == "sweep"]
        ax.plot([number(r["rhs"]) for r in ver], [number(r["err_position"]) for r in ver],
                marker="o", color=colour, markersize=4, label=f"{scene}: verlet")
        ax.plot([number(r["rhs"]) for r in ark], [number(r["err_position"]) for r in ark],
                marker="s", color=colour, markersize=4, linestyle="--", fillstyle="none",
                label=f"{scene}: arkode-erk")
        for r in ark + ver:
            plotted.append(dict(scene=scene, backend=r["backend"], knob=r["value"], rhs=r["rhs"],
                                err_position=r["err_position"]))
    ax.set_xlabel("force evaluations (verlet: one per step; arkode-erk: RHS)")
    ax.set_ylabel(r"position error $|\Delta r|$ at the end time")
    ax.set_title("work-precision on the inertial scenes (verlet dt = 0.1/2^k, arkode-erk atol "
                 "1e-6 ... 1e-13)", fontsize=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    save_figure(fig, directory, "cross_check_work_precision_figure", plotted)


def plot_mass(directory):
    rows = load(directory, "mass", ("model", "mass", "atol", "max_dr", "end_dr", "max_dtheta",
                                    "end_dtheta", "steps", "rhs", "wall_s", "mean_step"))
    history = load(directory, "mass_history", ("mass", "t", "dr", "dtheta"))
    fits = load(directory, "mass_fits", ("quantity", "slope", "points", "m_min", "m_max"))
    atol = max(number(r["atol"]) for r in rows)  # the sweep's atol (the tighter one is a check)
    inertial = [r for r in rows if r["model"] == "inertial" and number(r["atol"]) == atol]
    overdamped = [r for r in rows if r["model"] == "overdamped" and number(r["atol"]) == atol]
    masses = [number(r["mass"]) for r in inertial]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    plotted = []
    ax = axes[0]
    m_max = max(number(f["m_max"]) for f in fits)
    narrow = {f["quantity"]: number(f["slope"]) for f in fits if number(f["m_max"]) < 0.02}
    wide = {f["quantity"]: number(f["slope"]) for f in fits if number(f["m_max"]) >= 0.02}
    for q, label, colour, marker in (("max_dr", r"max over t of $|\Delta r|$", "tab:blue", "o"),
                                     ("end_dr", r"$|\Delta r|$ at the end", "tab:blue", "s"),
                                     ("max_dtheta", r"max over t of $|\Delta\theta|$",
                                      "tab:orange", "o"),
                                     ("end_dtheta", r"$|\Delta\theta|$ at the end", "tab:orange",
                                      "s")):
        ys = [number(r[q]) for r in inertial]
        text = f"{label}: slope {narrow.get(q, math.nan):.2f}"
        if q in wide:
            text += f" ({wide[q]:.2f} over all m)"
        ax.plot(masses, ys, marker=marker, color=colour, markersize=5,
                fillstyle="full" if q.startswith("max") else "none",
                linestyle="-" if q.startswith("max") else "--", label=text)
        for m, y in zip(masses, ys):
            plotted.append(dict(panel="difference", quantity=q, mass=m, value=y))
    small = [(m, number(r["max_dr"])) for m, r in zip(masses, inertial) if m <= 0.0101]
    guide(ax, [m for m, _ in small], [y for _, y in small], 1, "slope 1")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("mass m (I = m sigma^2 / 8)")
    ax.set_ylabel("inertial - overdamped")
    ax.set_title(f"difference against m (slopes fitted over m <= {min(m_max, 0.01):g})",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7)

    ax = axes[1]
    cmap = plt.get_cmap("viridis")
    for k, m in enumerate(masses):
        mine = [h for h in history if number(h["mass"]) == m and number(h["t"]) > 0]
        ts = [number(h["t"]) for h in mine]
        ds = [max(number(h["dr"]), 1e-16) for h in mine]
        ax.plot(ts, ds, color=cmap(k / max(1, len(masses) - 1)), linewidth=1.2, label=f"m = {m:g}")
        ax.axvline(m, color=cmap(k / max(1, len(masses) - 1)), linestyle=":", linewidth=0.8)
        for t, d in zip(ts, ds):
            plotted.append(dict(panel="history", quantity="dr", mass=m, t=t, value=d))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("t (dotted: t = m / b_n, the initial layer)")
    ax.set_ylabel(r"max over disks of $|r_{inertial} - r_{overdamped}|$")
    ax.set_title("difference over time", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7)

    ax = axes[2]
    steps = [number(r["steps"]) for r in inertial]
    walls = [number(r["wall_s"]) for r in inertial]
    ax.plot(masses, steps, marker="o", color="tab:blue", label="arkode-erk steps (inertial)")
    ax.plot(masses, [number(r["rhs"]) for r in inertial], marker="s", color="tab:green",
            label="RHS evaluations (inertial)")
    if overdamped:
        ax.axhline(number(overdamped[0]["steps"]), color="tab:blue", linestyle="--",
                   label="steps, overdamped")
        ax.axhline(number(overdamped[0]["rhs"]), color="tab:green", linestyle="--",
                   label="RHS, overdamped")
    # The stability bound of Dormand-Prince (real interval 3.31) on the stiff
    # eigenvalue -b_n / m: at least t_end b_n / (3.31 m) steps.
    t_end = number(inertial[0]["mean_step"]) * number(inertial[0]["steps"])
    bound = [t_end / (3.31 * m) for m in masses]
    ax.plot(masses, bound, color="black", linestyle=":", linewidth=1,
            label="stability bound t_end b_n / (3.31 m)")
    for m, b in zip(masses, bound):
        plotted.append(dict(panel="cost", quantity="stability_bound", mass=m, steps=b))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("mass m")
    ax.set_ylabel("count")
    twin = ax.twinx()
    twin.plot(masses, walls, marker="x", color="tab:red", linestyle=":", label="wall s (inertial)")
    twin.set_yscale("log")
    twin.set_ylabel("wall seconds", color="tab:red")
    for m, s, w, r in zip(masses, steps, walls, inertial):
        plotted.append(dict(panel="cost", quantity="inertial", mass=m, steps=s, rhs=r["rhs"],
                            wall_s=w))
    for r in overdamped:
        plotted.append(dict(panel="cost", quantity="overdamped", mass=0, steps=r["steps"],
                            rhs=r["rhs"], wall_s=r["wall_s"]))
    ax.set_title("cost of arkode-erk (t in [0, %g])" % t_end, fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    lines, labels = ax.get_legend_handles_labels()
    l2, lab2 = twin.get_legend_handles_labels()
    ax.legend(lines + l2, labels + lab2, fontsize=7, loc="upper right")
    fig.suptitle(f"overdamped model as the m -> 0 limit of the inertial one (arkode-erk, atol "
                 f"{atol:g})", fontsize=11)
    fig.tight_layout()
    save_figure(fig, directory, "cross_check_mass_figure", plotted)


def main():
    if len(sys.argv) != 2:
        raise InputError("usage: plot_cross_check.py DIR")
    directory = sys.argv[1]
    make_output_dir(directory)
    drew = False
    if os.path.exists(os.path.join(directory, "cross_check_verlet.csv")):
        plot_verlet(directory)
        drew = True
    if os.path.exists(os.path.join(directory, "cross_check_mass.csv")):
        plot_mass(directory)
        drew = True
    if not drew:
        raise InputError(f"{directory}: no cross_check_verlet.csv or cross_check_mass.csv "
                         "(run cross_check --out DIR first)")


if __name__ == "__main__":
    run_main(main)
