#!/usr/bin/python3
"""Paper-style figures from `jamode nullspace` output (Xiong et al., Figs. 10, 11).

Usage:
  jamode nullspace cj.h5 --json > nullspace.json            # histograms only
  jamode nullspace cj.h5 --csv NS_DIR                       # every sample
  jamode compare cj.h5 B.h5 --json > cj_B.json              # optional band
  /usr/bin/python3 validate/plot_nullspace.py NS_DIR OUT_DIR [--id 000002] \
      [--compare cj_B.json]

Written into OUT_DIR:
  nullspace_<id>.png (+ .csv)  paper Fig. 10: P(Sigma_hat_xy) over the force
                   solutions of one packing's contact network (hit-and-run
                   samples of A F = 0, P = P_DEM, f_n >= 0, |f_t| <= mu f_n),
                   with the DEM packing's own Sigma_hat_xy as a dashed line.
                   With --compare, the band DEM +- Delta Sigma_hat_xy of that
                   packing against its rejammed partner (paper: CJ against
                   protocol B) is shaded: the spread the DEM itself shows for
                   the same network. From a JSON input the histogram is
                   nullspace's own (--histogram-bins); from a CSV directory the
                   samples are binned here (--bins).
  nullspace_sd.png (+ .csv)    paper Fig. 11: the distribution over packings of
                   the null-space standard deviation sigma(Sigma_hat_xy), on
                   log bins, as the fraction of sampled packings per bin; the
                   dotted line is the standard deviation of the DEM
                   Sigma_hat_xy over the same packings (the paper compares
                   the two), and with --compare the dash-dotted line is the
                   mean Delta Sigma_hat_xy of the comparison.
The packing of Fig. 10 defaults to the first one sampled (with --compare, the
first with a compared partner).
"""
import argparse
import math
import os

import numpy as np

import jamode_plot as jp

ROW_COLUMNS = ["id", "nullspace_status", "N", "mu", "samples", "sd_sigma_hat_xy",
               "mean_sigma_hat_xy", "dem_sigma_hat_xy", "dem_percentile"]


def read_nullspace(path):
    """(rows, samples by id or None). A JSON row carries its histogram."""
    tables = jp.load_tables(path, list_table="nullspace")
    rows = jp.require(tables, path, "nullspace", ROW_COLUMNS, text=("id", "nullspace_status"))
    if not rows:
        raise jp.InputError(f"'{path}': no packings in the nullspace table")
    samples = None
    if "nullspace_samples" in tables:
        samples = {}
        for r in jp.require(tables, path, "nullspace_samples", ["id", "sigma_hat_xy"],
                            text=("id",)):
            samples.setdefault(r["id"], []).append(r["sigma_hat_xy"])
    elif os.path.isdir(path):
        raise jp.InputError(f"'{path}': no nullspace_samples.csv (written by jamode nullspace "
                            "--csv)")
    return rows, samples


def read_pair_deltas(path):
    """{id of the original packing: Delta Sigma_hat_xy} and the mean over pairs."""
    tables = jp.load_tables(path)
    pairs = jp.require(tables, path, "pairs", ["a_id", "delta_sigma_hat_xy"], text=("a_id",))
    if not pairs:
        raise jp.InputError(f"'{path}': no pairs table rows (run jamode compare with --pairs "
                            "or --json)")
    by_id = {r["a_id"]: r["delta_sigma_hat_xy"] for r in pairs
             if isinstance(r["delta_sigma_hat_xy"], float)
             and not math.isnan(r["delta_sigma_hat_xy"])}
    return by_id, (float(np.mean(list(by_id.values()))) if by_id else math.nan)


def plot_one_packing(row, samples, bins, deltas, out_dir):
    pid = row["id"]
    if samples is not None:
        values = np.array(samples.get(pid, []))
        if values.size == 0:
            raise jp.InputError(f"packing '{pid}': no samples in nullspace_samples.csv")
        counts, edges = np.histogram(values, bins=bins)
    else:
        h = row.get("histogram")
        if not isinstance(h, dict) or not all(k in h for k in ("lo", "hi", "counts")):
            raise jp.InputError(f"packing '{pid}': no histogram in the JSON row")
        counts = np.array(h["counts"], dtype=float)
        edges = np.linspace(h["lo"], h["hi"], len(counts) + 1)
    total = counts.sum()
    width = np.diff(edges)
    density = counts / (total * width) if total > 0 else counts
    fig, ax = jp.new_figure()
    centre = 0.5 * (edges[:-1] + edges[1:])
    ax.stairs(density, edges, color="tab:blue", alpha=0.3, fill=True)
    ax.plot(centre, density, "^", fillstyle="none", color="tab:blue",
            label=f"null-space solutions ({int(total)} samples)")
    dem = row["dem_sigma_hat_xy"]
    delta = deltas.get(pid) if deltas else None
    if delta is not None:
        ax.axvspan(dem - delta, dem + delta, color="tab:orange", alpha=0.35,
                   label=rf"DEM $\pm\,\Delta${jp.SIGMA_HAT} vs rejammed ({delta:.2g})")
    ax.axvline(dem, color="k", linestyle="--",
               label=f"DEM packing ({dem:.3g}, percentile {row['dem_percentile']:.0f})")
    ax.set_xlabel(jp.SIGMA_HAT)
    ax.set_ylabel(rf"$P$({jp.SIGMA_HAT})")
    ax.set_ylim(0, 1.45 * density.max() if density.max() > 0 else 1)
    ax.set_title(f"packing {pid}: N = {int(row['N'])}, $\\mu$ = {row['mu']:g}, "
                 f"sd {row['sd_sigma_hat_xy']:.2g}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    jp.save_figure(fig, out_dir, f"nullspace_{pid}",
                   [dict(id=pid, bin_lo=a, bin_hi=b, count=int(c), density=d,
                         dem_sigma_hat_xy=dem, delta_sigma_hat_xy=delta if delta else "")
                    for a, b, c, d in zip(edges[:-1], edges[1:], counts, density)])


def plot_sd_distribution(rows, per_decade, mean_delta, out_dir):
    sampled = [r for r in rows if r["nullspace_status"] == "sampled"]
    sd = np.array([r["sd_sigma_hat_xy"] for r in sampled])
    positive = sd[sd > 0]
    if positive.size == 0:
        print("no packing with a positive null-space sd: nullspace_sd.png not drawn")
        return
    lo = math.floor(math.log10(positive.min()) * per_decade) / per_decade
    hi = math.ceil(math.log10(positive.max()) * per_decade) / per_decade
    edges = 10.0 ** np.arange(lo, hi + 0.5 / per_decade, 1.0 / per_decade)
    if edges.size < 2:
        edges = np.array([10.0 ** lo, 10.0 ** (lo + 1.0 / per_decade)])
    counts, _ = np.histogram(positive, bins=edges)
    fraction = counts / sd.size
    centre = np.sqrt(edges[:-1] * edges[1:])
    fig, ax = jp.new_figure()
    ax.plot(centre, fraction, "^-", fillstyle="none", color="tab:blue", lw=0.8,
            label=f"null space, {sd.size} packings")
    dem = np.array([r["dem_sigma_hat_xy"] for r in sampled])
    if dem.size > 1:
        ax.axvline(np.std(dem, ddof=1), color="k", linestyle=":",
                   label=rf"sd of DEM {jp.SIGMA_HAT} over packings")
    if not math.isnan(mean_delta):
        ax.axvline(mean_delta, color="tab:orange", linestyle="-.",
                   label=rf"mean DEM $\Delta${jp.SIGMA_HAT} (rejammed)")
    ax.set_xscale("log")
    ax.set_xlabel(rf"null-space standard deviation $\sigma_{{\hat\Sigma_{{xy}}}}$")
    ax.set_ylabel("fraction of packings per bin")
    ax.set_ylim(0, 1.45 * fraction.max())
    others = len(rows) - len(sampled) + int((sd <= 0).sum())
    title = (f"N = {int(rows[0]['N'])}, $\\mu$ = {rows[0]['mu']:g}" +
             (f"; {others} packings with sd 0 or not sampled left out" if others else ""))
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    jp.save_figure(fig, out_dir, "nullspace_sd",
                   [dict(bin_lo=a, bin_hi=b, count=int(c), fraction=f)
                    for a, b, c, f in zip(edges[:-1], edges[1:], counts, fraction)])


def main():
    parser = argparse.ArgumentParser(
        description="Null-space P(Sigma_hat_xy) of one packing with its DEM value (paper Fig. "
                    "10) and the distribution of the null-space sd over packings (Fig. 11).",
        epilog="INPUT is the output of `jamode nullspace FILE --json` or the directory of "
               "`jamode nullspace FILE --csv DIR` (which holds every sample).")
    parser.add_argument("input", help="nullspace JSON file or CSV directory")
    parser.add_argument("out_dir", help="directory for the PNG and CSV files (created)")
    parser.add_argument("--id", help="packing of Fig. 10 (default: the first sampled one)")
    parser.add_argument("--compare", metavar="COMPARE",
                        help="`jamode compare ORIG REJAMMED --json` output (or --csv dir): "
                             "shade DEM +- Delta Sigma_hat_xy in Fig. 10, mark its mean in Fig. 11")
    parser.add_argument("--bins", type=int, default=30,
                        help="bins of Fig. 10 from samples (CSV input; default 30)")
    parser.add_argument("--per-decade", type=int, default=4,
                        help="log bins per decade in Fig. 11 (default 4)")
    args = parser.parse_args()
    if args.bins < 1 or args.per_decade < 1:
        parser.error("--bins and --per-decade must be >= 1")

    rows, samples = read_nullspace(args.input)
    deltas, mean_delta = read_pair_deltas(args.compare) if args.compare else ({}, math.nan)
    sampled = [r for r in rows if r["nullspace_status"] == "sampled"]
    if args.id is not None:
        chosen = [r for r in rows if r["id"] == args.id]
        if not chosen:
            raise jp.InputError(f"--id: no packing '{args.id}' in '{args.input}'")
        if chosen[0]["nullspace_status"] != "sampled":
            raise jp.InputError(f"--id: packing '{args.id}' was not sampled (status "
                                f"{chosen[0]['nullspace_status']})")
        chosen = chosen[0]
    elif sampled:
        # With --compare, the first packing that has a rejammed partner to shade.
        with_delta = [r for r in sampled if r["id"] in deltas]
        chosen = (with_delta or sampled)[0]
    else:
        raise jp.InputError(f"'{args.input}': no packing was sampled")
    jp.make_output_dir(args.out_dir)
    plot_one_packing(chosen, samples, args.bins, deltas, args.out_dir)
    plot_sd_distribution(rows, args.per_decade, mean_delta, args.out_dir)


if __name__ == "__main__":
    jp.run_main(main)
