#!/usr/bin/python3
"""Work-precision figures of the two-disk event scenes (validate/wp_events).

Usage: /usr/bin/python3 validate/plot_wp_events.py FILE.csv OUT_DIR

Reads the CSV of `wp_events --csv FILE` and writes, per scene,
OUT_DIR/wp_events_<scene>.png: the largest event-time error
max_k |t_k - t_k*| against wall time per run (left; the fastest
repetition, the least disturbed by other jobs; the CSV also has the median)
and against RHS evaluations (right), log-log, one curve per method (colour:
backend; solid: jamode's EventLocator, dashed: SUNDIALS' root finder),
points in the order of the accuracy knob (atol 1e-6 ... 1e-12; dt for
euler), those of the solid curves labelled with log10(atol) (euler: dt).
The relax scene has no event, so its figure shows the end state error
|delta(4) - delta*(4)| instead. Failed runs (wrong events, or an error) are
drawn as red crosses where an error could be matched, and listed with their
reason in a note under the axes; methods that cannot run the scene are
listed there as not applicable. A dotted line marks the root-location
tolerance 100 U (t + h) at the latest event, the floor of any event-time
error. Each PNG gets a CSV beside it with the
plotted numbers (jamode_plot.save_figure). Errors below FLOOR are drawn at
FLOOR (the note says so).
"""
import csv
import math
import os
import sys
import textwrap

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, make_output_dir, plt, run_main, save_figure  # noqa: E402

FLOOR = 1e-16
BACKEND_COLOUR = {
    "arkode-erk": "tab:blue",
    "arkode-dirk": "tab:green",
    "cvode-bdf": "tab:orange",
    "erk-bdf": "tab:purple",
    "euler": "tab:brown",
}
BACKEND_MARKER = {"arkode-erk": "o", "arkode-dirk": "s", "cvode-bdf": "^", "erk-bdf": "D",
                  "euler": "v"}
COLUMNS = ("scene", "method", "backend", "locator", "knob", "value", "status", "reason",
           "max_abs_event_error", "end_error", "end_quantity", "wall_min_s", "rhs", "event_times")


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
        raise InputError(f"{path}: not a wp_events CSV (missing columns {', '.join(missing)})")
    return rows


def error_of(row, has_events):
    """The plotted accuracy: event-time error, or the end state error without events."""
    if has_events:
        return number(row["max_abs_event_error"])
    return abs(number(row["end_error"]))


def shorten(text, width=110):
    return textwrap.shorten(text, width=width, placeholder=" ...")


def plot_scene(scene, rows, out_dir):
    has_events = any(r["expected_events"] not in ("", "0") for r in rows)
    y_label = ("max event-time error  $|t_k - t_k^*|$" if has_events else
               "end state error  " + rows[0]["end_quantity"].replace("delta", r"$|\delta$") + r"$|$")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    plotted, notes, clipped = [], [], False
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        backend, locator = mine[0]["backend"], mine[0]["locator"]
        if all(r["status"] == "n/a" for r in mine):
            notes.append(f"{method}: not applicable ({shorten(mine[0]['reason'], 90)})")
            continue
        ok = [r for r in mine if r["status"] == "ok"]
        failed = [r for r in mine if r["status"] == "failed"]
        style = dict(color=BACKEND_COLOUR.get(backend, "tab:gray"),
                     marker=BACKEND_MARKER.get(backend, "x"),
                     linestyle="--" if locator == "sundials" else "-",
                     fillstyle="none" if locator == "sundials" else "full",
                     markersize=5, linewidth=1.2)
        label = method.replace("+sundials-roots", " (SUNDIALS roots)")
        if failed:
            label += f"  [{len(failed)} failed]"
        for ax, cost in zip(axes, ("wall_min_s", "rhs")):
            xs, ys = [], []
            for r in mine:  # the knob's order: loose to tight
                if r["status"] != "ok":
                    xs.append(math.nan)
                    ys.append(math.nan)
                    continue
                y = error_of(r, has_events)
                clipped |= y < FLOOR
                xs.append(number(r[cost]) * (1e3 if cost == "wall_min_s" else 1))
                ys.append(max(y, FLOOR))
            ax.plot(xs, ys, label=label if ax is axes[0] else None, **style)
            if locator != "sundials":  # label the points of one curve per backend
                for r in ok:
                    value = float(r["value"])
                    text = f"{math.log10(value):.0f}" if r["knob"] == "atol" else f"{value:g}"
                    ax.annotate(text, (number(r[cost]) * (1e3 if cost == "wall_min_s" else 1),
                                       max(error_of(r, has_events), FLOOR)),
                                textcoords="offset points", xytext=(3, 2), fontsize=6,
                                color=style["color"])
            for r in failed:
                y = error_of(r, has_events)
                x = number(r[cost]) * (1e3 if cost == "wall_min_s" else 1)
                if math.isfinite(x) and math.isfinite(y):
                    ax.plot([x], [max(y, FLOOR)], marker="x", color="red", markersize=9,
                            markeredgewidth=2, linestyle="none")
        for r in failed:
            notes.append(f"FAILED {method} {r['knob']}={float(r['value']):g}: "
                         f"{shorten(r['reason'])}")
        for r in mine:
            plotted.append(dict(scene=scene, method=method, knob=r["knob"], value=r["value"],
                                status=r["status"], error=error_of(r, has_events),
                                wall_min_s=r["wall_min_s"], wall_s=r["wall_s"], rhs=r["rhs"]))
    # The root-location tolerance 100 U (|t| + |h|) at the latest event, h <= t
    # (SUNDIALS' and EventLocator's): the floor of any event-time error.
    if has_events:
        latest = max((number(t) for r in rows if r["status"] == "ok"
                      for t in r["event_times"].split(";") if t), default=math.nan)
        if math.isfinite(latest):
            floor = 100 * 0.5 * sys.float_info.epsilon * 2 * latest
            for ax in axes:
                ax.axhline(floor, color="gray", linestyle=":", linewidth=1)
            axes[1].annotate(f"root tolerance 100 U (t + h) at t = {latest:.3g}", (1, floor),
                             xycoords=("axes fraction", "data"), ha="right", va="bottom",
                             fontsize=6, color="gray")
    for ax, xlabel in zip(axes, ("wall time per run [ms] (fastest repetition)", "RHS evaluations")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.grid(True, which="both", alpha=0.25)
    axes[0].set_ylabel(y_label)
    fig.suptitle(f"wp_events: scene {scene}"
                 + ("  (red x: failed run at its matched event error)" if any(
                     r["status"] == "failed" for r in rows) else ""), fontsize=11)
    fig.legend(loc="center left", bbox_to_anchor=(1.0, 0.55), fontsize=8, frameon=False)
    notes.insert(0, "point labels: log10(atol) (euler: dt); solid curves are labelled, dashed "
                    "ones use the same settings")
    if clipped:
        notes.append(f"errors below {FLOOR:g} drawn at {FLOOR:g}")
    fig.tight_layout(rect=(0, 0.02 + 0.026 * len(notes), 1, 1))
    if notes:
        fig.text(0.01, 0.01, "\n".join(notes), fontsize=7, va="bottom", ha="left",
                 family="monospace")
    save_figure(fig, out_dir, f"wp_events_{scene}", plotted)


def main():
    if len(sys.argv) != 3:
        raise InputError("usage: plot_wp_events.py FILE.csv OUT_DIR")
    rows = load(sys.argv[1])
    out_dir = sys.argv[2]
    make_output_dir(out_dir)
    scenes = []
    for r in rows:
        if r["scene"] not in scenes:
            scenes.append(r["scene"])
    for scene in scenes:
        plot_scene(scene, [r for r in rows if r["scene"] == scene], out_dir)


if __name__ == "__main__":
    run_main(main)
