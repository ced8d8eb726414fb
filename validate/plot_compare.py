#!/usr/bin/python3
"""Paper-style figures from `jamode compare` output (Xiong et al., Table 1, Fig. 8).

Usage:
  jamode compare sj.h5 A.h5 --json > sj_A.json      # SJ against protocol A
  jamode compare cj.h5 B.h5 --json > cj_B.json      # CJ against protocol B
  /usr/bin/python3 validate/plot_compare.py sj_A.json cj_B.json OUT_DIR \
      --label "SJ / A" --label "CJ / B"
  (each input may also be the directory of `jamode compare ... --csv DIR`)

Written into OUT_DIR:
  table1.png, table1.md, table1.csv  paper Table 1, one row per comparison: the
                   original jammed packings compared, and how many of their
                   rejammed partners have the same contact network, a different
                   one, or did not jam. The Markdown is also printed.
  deltas.png (+ .csv)  paper Fig. 8: (a) the frequency distribution of the rms
                   displacement Delta r between the original and the rejammed
                   packing, (b) that of Delta Sigma_hat_xy = |Sigma_hat_xy(orig)
                   - Sigma_hat_xy(rejammed)|, both on compare's log bins (log
                   abscissa), as the fraction of compared pairs per bin;
                   triangles for the first input, circles for the second, as in
                   the paper; dotted lines at the means.
"""
import argparse
import os

import jamode_plot as jp

CATEGORIES = [("same_network", "same CN"), ("different_network", "different CN"),
              ("unjammed", "unjammed")]
MARKERS = ["^", "o", "s", "D", "v", "*"]
COLOURS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:gray"]


def default_label(tables, path):
    """'a.h5 / b.h5' from the JSON notes, else the input's name."""
    for note in tables.get("notes", {}).get("table1", []) if isinstance(
            tables.get("notes"), dict) else []:
        if note.startswith("A = ") and ", B = " in note:
            a = note[4:].split(" (")[0]
            b = note.split(", B = ")[1].split(" (")[0]
            return f"{a} / {b}"
    return os.path.basename(os.path.normpath(path))


def read_comparison(path, label):
    tables = jp.load_tables(path)
    table1 = jp.require(tables, path, "table1", ["category", "count"], text=("category",))
    counts = {r["category"]: int(r["count"]) for r in table1}
    unknown = set(counts) - {c for c, _ in CATEGORIES}
    if unknown:
        raise jp.InputError(f"'{path}': table 'table1': unknown categories "
                            f"{', '.join(sorted(unknown))}")
    deltas = jp.require(tables, path, "deltas", ["quantity", "pairs", "n", "mean"],
                        text=("quantity", "pairs"))
    hists = {q: jp.require(tables, path, q + "_histogram", ["bin_lo", "bin_hi", "count"])
             for q in ("delta_r", "delta_sigma_hat_xy")}
    return dict(path=path, label=label or default_label(tables, path), counts=counts,
                deltas=deltas, hists=hists)


def table1(comparisons, out_dir):
    header = ["comparison", "originals"] + [name for _, name in CATEGORIES]
    rows = []
    for c in comparisons:
        total = sum(c["counts"].values())
        cells = [c["label"], str(total)]
        for key, _ in CATEGORIES:
            n = c["counts"].get(key, 0)
            cells.append(f"{n} ({100.0 * n / total:.0f}%)" if total else "0")
        rows.append(cells)
    markdown = "\n".join(["| " + " | ".join(header) + " |",
                          "|" + "|".join("---" for _ in header) + "|"] +
                         ["| " + " | ".join(r) + " |" for r in rows]) + "\n"
    print(markdown)
    with open(os.path.join(out_dir, "table1.md"), "w") as f:
        f.write("Table 1 (Xiong et al.): contact networks (CN) of the rejammed packings against "
                "the original jammed ones.\n\n" + markdown)
    print("wrote", os.path.join(out_dir, "table1.md"))

    fig, ax = jp.plt.subplots(figsize=(6.4, 0.6 + 0.35 * (len(rows) + 1)),
                              constrained_layout=True)
    ax.axis("off")
    table = ax.table(cellText=rows, colLabels=header, loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.scale(1.0, 1.4)
    for col in range(len(header)):
        table[0, col].set_text_props(fontweight="bold")
    ax.set_title("Table 1: contact networks after unjamming and rejamming", fontsize=10)
    jp.save_figure(fig, out_dir, "table1",
                   [dict(comparison=c["label"], originals=sum(c["counts"].values()),
                         **{key: c["counts"].get(key, 0) for key, _ in CATEGORIES})
                    for c in comparisons])


def deltas(comparisons, out_dir):
    fig, axes = jp.plt.subplots(1, 2, figsize=(8.8, 3.4), constrained_layout=True)
    quantities = [("delta_r", r"$\Delta r$ (rms displacement, $\sigma_s$)", "(a)"),
                  ("delta_sigma_hat_xy", rf"$\Delta${jp.SIGMA_HAT}", "(b)")]
    out = []
    for ax, (quantity, xlabel, panel) in zip(axes, quantities):
        for k, c in enumerate(comparisons):
            summary = [r for r in c["deltas"] if r["quantity"] == quantity and r["pairs"] == "all"]
            n = summary[0]["n"] if summary else sum(r["count"] for r in c["hists"][quantity])
            rows = c["hists"][quantity]
            if not n > 0 or not rows:
                continue
            centre = jp.log_bin_centres(rows)
            fraction = [r["count"] / n for r in rows]
            marker, colour = MARKERS[k % len(MARKERS)], COLOURS[k % len(COLOURS)]
            ax.plot(centre, fraction, marker=marker, fillstyle="none", color=colour, lw=0.8,
                    label=f"{c['label']} ({int(n)} pairs)")
            if summary and summary[0]["mean"] > 0:
                ax.axvline(summary[0]["mean"], color=colour, linestyle=":", lw=1)
            out += [dict(comparison=c["label"], quantity=quantity, bin_lo=r["bin_lo"],
                         bin_hi=r["bin_hi"], count=int(r["count"]), fraction=f)
                    for r, f in zip(rows, fraction)]
        ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("fraction of pairs per bin")
        ax.set_ylim(bottom=0)
        ax.set_title(f"{panel} dotted: mean", fontsize=9, loc="left")
        ax.legend(fontsize=7)
    jp.save_figure(fig, out_dir, "deltas", out)


def main():
    parser = argparse.ArgumentParser(
        description="Table 1 and the Delta r / Delta Sigma_hat_xy distributions (paper Fig. 8) "
                    "from one or more `jamode compare` outputs.",
        epilog="Each INPUT is the output of `jamode compare A B --json` or the directory of "
               "`jamode compare A B --csv DIR`.")
    parser.add_argument("inputs", nargs="+", metavar="INPUT", help="compare JSON file or CSV dir")
    parser.add_argument("out_dir", help="directory for the figures and tables (created)")
    parser.add_argument("--label", action="append", default=[],
                        help="name of each comparison in order (repeat; default: the two files "
                             "compared, from the JSON notes)")
    args = parser.parse_args()
    if len(args.label) > len(args.inputs):
        parser.error(f"{len(args.label)} --label for {len(args.inputs)} inputs")
    labels = args.label + [None] * (len(args.inputs) - len(args.label))
    comparisons = [read_comparison(p, l) for p, l in zip(args.inputs, labels)]
    jp.make_output_dir(args.out_dir)
    table1(comparisons, args.out_dir)
    deltas(comparisons, args.out_dir)


if __name__ == "__main__":
    jp.run_main(main)
