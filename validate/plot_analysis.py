#!/usr/bin/python3
"""Paper-style figures from `jamode analyze` output (Xiong et al., Figs. 3-7, 9).

Usage:
  jamode analyze cj.h5 sj.h5 A.h5 B.h5 --json > analysis.json
  /usr/bin/python3 validate/plot_analysis.py analysis.json OUT_DIR
  (or `jamode analyze ... --csv DIR` and pass DIR instead of the JSON file)

Figures written into OUT_DIR (each PNG with a CSV of the plotted numbers):
  sigma_hat_xy_group<G>.png  P(Sigma_hat_xy) of group G (one (protocol, N, mu,
                             phi_t, method) of analyze's groups table): the histogram
                             as a probability density, with the maximum-
                             likelihood Gaussian (dashed) and Weibull (solid)
                             fits. The Weibull is fitted to the positive values
                             only and drawn times their fraction, as analyze
                             states. Paper Figs. 4 and 5.
  sigma_hat_xy.png           every group's P(Sigma_hat_xy) overlaid, one panel
                             per N: compression-made ensembles (CJ) with their
                             Gaussian, shear-made ones (SJ) with their Weibull;
                             protocol A beside SJ and B beside CJ are paper
                             Figs. 6(b) and 7(b). Open symbols compression, filled
                             shear, as in the paper.
  sigma_hat_xy_mean.png      <Sigma_hat_xy> against mu per protocol and N, error
                             bars the standard deviation of P(Sigma_hat_xy)
                             (paper Fig. 5).
  mobility.png               the mobility Kt|xi|/(mu f_n) of load-bearing contacts
                             on log bins, one panel per N: the fraction of all
                             contacts in each bin (open symbols, sticking
                             contacts) and the fraction that slide, on the
                             Coulomb cone at mobility 1 (filled symbols, drawn at
                             1 apart from the bins). Paper Fig. 9.
  gamma_J_vs_phi_t.png       <gamma_J> against <phi_t> for the shear groups, one
                             line per (N, mu), error bars the standard error
                             (paper Fig. 3); only when shear groups are present.
"""
import argparse
import math

import numpy as np

import jamode_plot as jp


def group_label(g):
    style = jp.protocol_style(g["protocol"])
    return f"{style['label']}, N = {int(g['N'])}"


def fits_by_group(fits, path):
    """{group: {(fit, parameter): value, (fit, 'n'): n}}."""
    out = {}
    for r in fits:
        d = out.setdefault(int(r["group"]), {})
        d[(r["fit"], r["parameter"])] = jp.number(r, "value", path, "sigma_hat_xy_fits")
        d[(r["fit"], "n")] = r["n"]
    return out


def gaussian_pdf(x, mean, sd):
    return np.exp(-0.5 * ((x - mean) / sd) ** 2) / (sd * math.sqrt(2.0 * math.pi))


def weibull_pdf(x, scale, shape):
    """Weibull density, 0 for x <= 0."""
    y = np.zeros_like(x)
    pos = x > 0
    u = x[pos] / scale
    y[pos] = (shape / scale) * u ** (shape - 1.0) * np.exp(-(u ** shape))
    return y


def fit_curves(fit, x):
    """(gaussian, weibull) densities on x from one group's fits; None where absent
    or degenerate (sd 0, fewer than two values)."""
    gauss = weib = None
    mean, sd = fit.get(("gaussian", "mean")), fit.get(("gaussian", "sd"))
    if mean is not None and sd is not None and sd > 0:
        gauss = gaussian_pdf(x, mean, sd)
    scale, shape = fit.get(("weibull", "lambda")), fit.get(("weibull", "k"))
    n_all, n_pos = fit.get(("gaussian", "n")), fit.get(("weibull", "n"))
    if scale is not None and shape is not None and scale > 0 and shape > 0 and n_all:
        weib = weibull_pdf(x, scale, shape) * (n_pos / n_all)
    return gauss, weib


def plot_sigma_groups(groups, hist, fits, out_dir, path):
    for g in groups:
        gid = int(g["group"])
        rows = [r for r in hist if int(r["group"]) == gid]
        if not rows:
            continue
        style = jp.protocol_style(g["protocol"])
        lo = np.array([r["bin_lo"] for r in rows])
        hi = np.array([r["bin_hi"] for r in rows])
        density = np.array([r["density"] for r in rows])
        centre = 0.5 * (lo + hi)
        fig, ax = jp.new_figure()
        ax.stairs(density, np.append(lo, hi[-1]), color=style["colour"], alpha=0.35, fill=True,
                  label=f"DEM, {int(sum(r['count'] for r in rows))} packings")
        shown = density > 0
        ax.plot(centre[shown], density[shown], linestyle="none", marker=style["marker"],
                fillstyle=style["fillstyle"], color=style["colour"])
        fit = fits.get(gid, {})
        span = hi[-1] - lo[0] if hi[-1] > lo[0] else 1.0
        x = np.linspace(lo[0] - 0.3 * span, hi[-1] + 0.3 * span, 400)
        gauss, weib = fit_curves(fit, x)
        if gauss is not None:
            ax.plot(x, gauss, "k--", lw=1.2,
                    label=f"Gaussian: mean {fit[('gaussian', 'mean')]:.3g}, "
                          f"sd {fit[('gaussian', 'sd')]:.3g}")
        if weib is not None:
            ax.plot(x, weib, "k-", lw=1.2,
                    label=rf"Weibull: $\lambda$ = {fit[('weibull', 'lambda')]:.3g}, "
                          f"k = {fit[('weibull', 'k')]:.3g}")
        peak = max([density.max()] + [c.max() for c in (gauss, weib) if c is not None])
        ax.set_xlabel(jp.SIGMA_HAT)
        ax.set_ylabel(rf"$P$({jp.SIGMA_HAT})")
        ax.set_ylim(0, 1.45 * peak)  # room for the legend above the data
        ax.set_title(f"{group_label(g)}, $\\mu$ = {g['mu']:g}", fontsize=10)
        ax.legend(fontsize=7, loc="upper left")
        jp.save_figure(fig, out_dir, f"sigma_hat_xy_group{gid}",
                       [dict(group=gid, bin_lo=r["bin_lo"], bin_hi=r["bin_hi"], count=r["count"],
                             density=r["density"], gaussian_density=r["gaussian_density"],
                             weibull_density=r["weibull_density"]) for r in rows])


def panels_by_n(groups):
    sizes = sorted({int(g["N"]) for g in groups})
    fig, axes = jp.plt.subplots(1, len(sizes), figsize=(4.4 * len(sizes), 3.4),
                                constrained_layout=True, squeeze=False)
    return sizes, fig, dict(zip(sizes, axes[0]))


def plot_sigma_overlay(groups, hist, fits, out_dir):
    sizes, fig, axes = panels_by_n(groups)
    lo = min(r["bin_lo"] for r in hist)
    hi = max(r["bin_hi"] for r in hist)
    x_lo, x_hi = lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo)
    out = []
    for g in groups:
        gid = int(g["group"])
        rows = [r for r in hist if int(r["group"]) == gid]
        if not rows:
            continue
        ax = axes[int(g["N"])]
        style = jp.protocol_style(g["protocol"])
        centre = np.array([0.5 * (r["bin_lo"] + r["bin_hi"]) for r in rows])
        density = np.array([r["density"] for r in rows])
        shown = density > 0  # empty bins would crowd the axis
        ax.plot(centre[shown], density[shown], marker=style["marker"],
                fillstyle=style["fillstyle"], color=style["colour"], linestyle="none",
                label=style["label"])
        x = np.linspace(x_lo, x_hi, 600)
        gauss, weib = fit_curves(fits.get(gid, {}), x)
        # Compression-made ensembles are Gaussian about 0, shear-made ones Weibull
        # (paper Fig. 4); protocol A rejams by compression but keeps SJ's stress.
        curve, ls = (weib, "-") if g["protocol"] in ("shear", "A") else (gauss, "--")
        if curve is not None:
            ax.plot(x, curve, color=style["colour"], linestyle=ls, lw=1)
        out += [dict(group=gid, protocol=g["protocol"], N=int(g["N"]), mu=g["mu"],
                     sigma_hat_xy=c, density=d) for c, d in zip(centre, density)]
    for n, ax in axes.items():
        ax.set_xlabel(jp.SIGMA_HAT)
        ax.set_ylabel(rf"$P$({jp.SIGMA_HAT})")
        ax.set_ylim(bottom=0)
        ax.set_title(f"N = {n}  (dashed: Gaussian fit, solid: Weibull fit)", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    jp.save_figure(fig, out_dir, "sigma_hat_xy", out)


def plot_sigma_mean(groups, quantities, out_dir):
    fig, ax = jp.new_figure()
    out = []
    series = {}
    for g in groups:
        q = [r for r in quantities
             if int(r["group"]) == int(g["group"]) and r["quantity"] == "Sigma_hat_xy"]
        if not q or not q[0]["n"] > 0:
            continue
        series.setdefault((g["protocol"], int(g["N"])), []).append((g["mu"], q[0]["mean"],
                                                                   q[0]["sd"], q[0]["n"]))
    mus = sorted({p[0] for pts in series.values() for p in pts})
    # One mu only (the usual trial run): the ensembles side by side instead of
    # stacked on one abscissa.
    categorical = len(mus) == 1
    for k, ((protocol, n), points) in enumerate(series.items()):
        points.sort()
        style = jp.protocol_style(protocol)
        mu, mean, sd, count = (np.array(v) for v in zip(*points))
        x = np.full_like(mu, k) if categorical else mu
        # A group of one packing has no sd (NaN): no bar, not a failed plot.
        ax.errorbar(x, mean, yerr=np.nan_to_num(sd), marker=style["marker"], fillstyle=style["fillstyle"],
                    color=style["colour"], capsize=3, label=f"{style['label']}, N = {n}")
        out += [dict(protocol=protocol, N=n, mu=a, mean_sigma_hat_xy=b, sd=c, n=int(d))
                for a, b, c, d in points]
    ax.axhline(0.0, color="0.6", lw=0.8)
    if categorical:
        ax.set_xticks(range(len(series)))
        ax.set_xticklabels([f"{p}\nN={n}" for p, n in series], fontsize=8)
        ax.set_xlim(-0.5, len(series) - 0.5)
        ax.set_xlabel(f"ensemble ($\\mu$ = {mus[0]:g})")
    else:
        if mus[0] > 0:
            ax.set_xscale("log")
        ax.set_xlabel(r"friction coefficient $\mu$")
    ax.set_ylabel(rf"$\langle${jp.SIGMA_HAT}$\rangle$ (bars: sd)")
    if not categorical:  # the tick labels name the ensembles otherwise
        ax.legend(fontsize=7)
    jp.save_figure(fig, out_dir, "sigma_hat_xy_mean", out)


def plot_mobility(groups, summary, hist, out_dir):
    sizes, fig, axes = panels_by_n(groups)
    out = []
    for g in groups:
        gid = int(g["group"])
        s = [r for r in summary if int(r["group"]) == gid]
        rows = [r for r in hist if int(r["group"]) == gid]
        if not s or not s[0]["contacts"] > 0:
            continue
        total = s[0]["contacts"]
        ax = axes[int(g["N"])]
        style = jp.protocol_style(g["protocol"])
        centre = jp.log_bin_centres(rows)
        fraction = [r["count"] / total for r in rows]
        shown = [(c, f) for c, f in zip(centre, fraction) if f > 0]
        if shown:
            ax.plot(*zip(*shown), marker=style["marker"], fillstyle="none",
                    color=style["colour"], lw=0.8,
                    label=f"{style['label']} ({int(total)} contacts)")
        sliding = s[0]["sliding"] / total
        if sliding > 0:
            ax.plot([1.0], [sliding], marker=style["marker"], fillstyle="full",
                    color=style["colour"], markersize=8, linestyle="none")
        out += [dict(group=gid, protocol=g["protocol"], N=int(g["N"]), bin_lo=r["bin_lo"],
                     bin_hi=r["bin_hi"], count=int(r["count"]), fraction=f)
                for r, f in zip(rows, fraction)]
        out.append(dict(group=gid, protocol=g["protocol"], N=int(g["N"]), bin_lo=1.0, bin_hi=1.0,
                        count=int(s[0]["sliding"]), fraction=sliding, sliding=1))
    for n, ax in axes.items():
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axvline(1.0, color="0.7", lw=0.8, linestyle=":")
        ax.set_xlabel(f"mobility {jp.MOBILITY}")
        ax.set_ylabel("fraction of contacts per bin")
        ax.set_title(f"N = {n}  (filled at 1: sliding contacts)", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    jp.save_figure(fig, out_dir, "mobility", out)


def plot_gamma_j(rows, out_dir):
    fig, ax = jp.new_figure()
    series = {}
    for r in rows:
        series.setdefault((int(r["N"]), r["mu"]), []).append(r)
    markers = ["^", "o", "s", "*", "D", "v"]
    out = []
    for k, ((n, mu), pts) in enumerate(sorted(series.items())):
        pts.sort(key=lambda r: r["mean_phi_t"])
        ax.errorbar([r["mean_phi_t"] for r in pts], [r["mean_gamma_J"] for r in pts],
                    yerr=[r["se"] if math.isfinite(r["se"]) else 0.0 for r in pts], marker=markers[k % len(markers)], capsize=3,
                    label=f"N = {n}, $\\mu$ = {mu:g}")
        out += [dict(N=n, mu=mu, phi_t=r["phi_t"], mean_phi_t=r["mean_phi_t"], n=int(r["n"]),
                     mean_gamma_J=r["mean_gamma_J"], sd=r["sd"], se=r["se"]) for r in pts]
    ax.set_xlabel(r"packing fraction before shear $\langle\phi_t\rangle$")
    ax.set_ylabel(r"$\langle\gamma_J\rangle$ (bars: standard error)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    jp.save_figure(fig, out_dir, "gamma_J_vs_phi_t", out)


def main():
    parser = argparse.ArgumentParser(
        description="Figures from `jamode analyze` output: P(Sigma_hat_xy) with Gaussian and "
                    "Weibull fits (paper Figs. 4-7), <Sigma_hat_xy> (Fig. 5), mobility on log "
                    "bins (Fig. 9), <gamma_J>(phi_t) (Fig. 3).",
        epilog="INPUT is the output of `jamode analyze ... --json` or the directory of "
               "`jamode analyze ... --csv DIR`.")
    parser.add_argument("input", help="analyze JSON file or CSV directory")
    parser.add_argument("out_dir", help="directory for the PNG and CSV files (created)")
    args = parser.parse_args()

    path = args.input
    tables = jp.load_tables(path)
    groups = jp.require(tables, path, "groups", ["group", "protocol", "N", "mu", "phi_t"],
                        text=("protocol", "phi_t"))
    hist = jp.require(tables, path, "sigma_hat_xy_histogram",
                      ["group", "bin_lo", "bin_hi", "count", "density", "gaussian_density",
                       "weibull_density"])
    fits = fits_by_group(jp.require(tables, path, "sigma_hat_xy_fits",
                                    ["group", "fit", "n", "parameter", "value"],
                                    text=("fit", "parameter")), path)
    quantities = jp.require(tables, path, "quantities", ["group", "quantity", "n", "mean", "sd"],
                            text=("quantity",))
    mobility = jp.require(tables, path, "mobility", ["group", "contacts", "sliding"])
    mobility_hist = jp.require(tables, path, "mobility_histogram",
                               ["group", "bin_lo", "bin_hi", "count"])
    gamma_j = tables.get("gamma_J_vs_phi_t", [])
    if not groups or not hist:
        raise jp.InputError(f"'{path}': no groups or no Sigma_hat_xy histogram (analyze found "
                            "no jammed packings)")
    # Paper order: CJ, B (its shear rejamming), SJ, A (its compression rejamming).
    order = {"compress": 0, "B": 1, "shear": 2, "A": 3}
    groups = sorted(groups, key=lambda g: (order.get(g["protocol"], 4), g["N"], g["mu"]))

    jp.make_output_dir(args.out_dir)
    plot_sigma_groups(groups, hist, fits, args.out_dir, path)
    plot_sigma_overlay(groups, hist, fits, args.out_dir)
    plot_sigma_mean(groups, quantities, args.out_dir)
    plot_mobility(groups, mobility, mobility_hist, args.out_dir)
    if gamma_j:
        jp.require(tables, path, "gamma_J_vs_phi_t",
                   ["N", "mu", "phi_t", "mean_phi_t", "n", "mean_gamma_J", "sd", "se"],
                   text=("phi_t",))
        plot_gamma_j(gamma_j, args.out_dir)
    else:
        print("no shear groups: gamma_J_vs_phi_t.png not drawn")


if __name__ == "__main__":
    jp.run_main(main)
