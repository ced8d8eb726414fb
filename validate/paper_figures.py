#!/usr/bin/python3
"""The paper, reproduced: every figure of Xiong et al. that jamode can make.

Usage: /usr/bin/python3 validate/paper_figures.py JAMODE WORK_DIR OUT_DIR
                        [--scale smoke|quick|medium|full|fire128|fire64] [--jobs J] [--report-only]
                        [--no-carry]

Runs the ensembles each figure needs (ordinary jamode runs in WORK_DIR, so
rerunning the command resumes them and --report-only analyses what is
there), takes every number from `jamode analyze --json`, `jamode compare
--json` and `jamode nullspace --json`, and writes into OUT_DIR:
  fig2_z_phi.png          <z_J> and <phi_J> against mu for compression (CJ,
                          open) and shear (SJ, filled); SJ pooled over the
                          targets phi_t = phi_J^i - D of Fig. 3, as the paper
                          averages phi_alpha^i over i and alpha (error bars:
                          standard errors)
  fig2_isostatic_margin.csv
                          the same packings against generalized
                          isostaticity: per mu > 0 and protocol, <z>, the
                          sliding fraction, n_m and the margin <z> - 3 - n_m
  fig2_paired.csv         SJ against the CJ packings of the same seeds (the
                          paired difference, the part of the pooled one
                          that the choice of seeds jammed in shear makes,
                          and the seed-to-seed correlation r), per SJ file
                          of every N
  fig3_gamma_J.png        <gamma_J> against <phi_t>: (a) per mu at one N,
                          (b) per N at one mu, with CJ's <phi_J> dashed
  fig4_sigma_hat_xy.png   P(Sigma_hat_xy) per mu: CJ with its Gaussian fit,
                          SJ (each offset) with its Weibull fit
  fig5_sigma_mean.png     <Sigma_hat_xy> against mu, CJ and SJ (bars: sd)
  ab_mu<mu>/              Table 1 and Figs. 6-9 for protocols A (on the SJ
                          packings) and B (on the CJ packings) at N = 16, by
                          validate/plot_analysis.py and plot_compare.py
  nullspace/              Figs. 10-11 by validate/plot_nullspace.py (the
                          Fig. 10 packing: the CJ packing with a B partner
                          whose Sigma_hat_xy is nearest the paper's 0.12)
  paper_vs_jamode.md      the paper's stated numbers beside jamode's (value,
                          standard error, n; the N and counts of each side)
  timings.csv             per ensemble: packings by status, mean wall
                          seconds per packing from the records, and this
                          invocation's wall time for it
  json/                   the analyze, compare and nullspace outputs used
  partial/                the unfinished ensembles' files (see below)
Every PNG has a CSV of the plotted numbers beside it.

An earlier report in OUT_DIR is carried forward: an ensemble whose file is
absent from WORK_DIR (the HDF5 files are not committed, and a fresh machine
has none) or holds fewer packings than json/analysis.json says it had keeps
that earlier analysis, so a long study can be run a few ensembles at a time
on different machines. Reruns of one command give the same bits, so the
larger of the two is a superset of the smaller. Each carried ensemble is
named in paper_vs_jamode.md and marked in timings.csv. A run (not
--report-only) does not make again an ensemble that is complete in that
analysis and absent from WORK_DIR, unless protocol A or B or the null-space
study needs its file. --no-carry uses WORK_DIR's files only; use it after
a change to the engine, since a carried analysis does not record which
jamode made it.

An analysis cannot be resumed, so a file that holds some but not all of its
packings when the report is made (a run stopped or killed part way) is also
kept, xz-compressed, as OUT_DIR/partial/<file>.xz, with jamode's checkpoints
of the packings in progress (<file>.checkpoints/, so a stopped run loses at
most a minute of each) as OUT_DIR/partial/<file>.checkpoints/<id>.ckpt.xz.
The next invocation on a machine whose WORK_DIR lacks the file unpacks both
there first, and the run resumes it, going on with those packings where they
stood; the kept copy is dropped once the file is complete. --no-carry
restores nothing.

The runs: CJ is `jamode --protocol compress --quiet --N N --mu MU --count M
--jobs J --out cj<N>_mu<MU>_strict.h5` (validate/false_jamming.py's command
and file name: a file made by either script serves both); SJ is
`jamode --protocol shear --phi-t-offset D` (the seed's own CJ phi_J minus D,
SPEC 6.2; the paper's Fig. 3 protocol) into sj<N>_mu<MU>_off<D>.h5, with
`--phi-J-from cj<N>_mu<MU>_strict.h5` when that file exists (each seed's
phi_J from it: the same packings without the SJ run's own compression past
phi_J - D, and a failed compression's record at once); A is
`jamode --protocol A --input sj...` and B `jamode --protocol B --input cj...
--delta-gamma 1e-10` (100x SPEC's 1e-12 unjamming increment, as every
committed B result: the same loop with 100x fewer minimizations). SPEC's
protocol otherwise (dphi = dgamma = 1e-4, gamma_max = 1, strict rule).
Every run is made inside WORK_DIR as `jamode ...` with relative file names,
so a file's command_line header (and the partial files kept from it) holds
no path of the machine it was made on.

Scales (seeds 1..M; the counts are per (N, mu) and per offset D):
  smoke   N = 16, mu = 0.1, seed 2 only, SJ at D = 0.005, dphi = dgamma =
          1e-3, files smoke_*: checks the pipeline, not the physics
  quick   N = 16, SPEC's protocol: mu = 0.1 and 1 (CJ 3, SJ 2 at D = 0.002
          and 0.005) and mu = 0 (CJ 2, SJ 2 at D = 0.005); A on every SJ
          file at mu = 0.1 and 0, B on those CJ files
  medium  N = 16: mu = 0.01, 0.1, 1 (CJ 20, SJ 10 at D = 0.002 and 0.005,
          and at mu = 0.1 also at D = 0.01 and 0.02) and mu = 0 (CJ 10, SJ 10
          at D = 0.005), and N = 32 at mu = 0.1 (CJ 20, SJ 20 at D = 0.01) for
          Fig. 3(b); A on every N = 16 SJ file at mu = 0.1 and 0, B on those
          CJ files
  full    the paper's: Fig. 2 at N = 128 over 10 mu (CJ 50, SJ 50 at D =
          0.0025, 0.005, 0.01, 0.02), Fig. 3 at N = 32 (mu = 0, 0.1, 1) and
          N = 16-128 at mu = 0.1 (50 each, D up to 0.04), Figs. 4-5 at
          N = 64 with 1000 per protocol, Table 1 at N = 16 with 2000 CJ and
          2000 SJ seeds at 5 offsets (the paper: 1987 CJ, 8925 jammed SJ)
          and 500 at mu = 0; far beyond a small machine (the estimate
          printed before starting says how far)
  fire128 Figs. 2-5 at the paper's N = 128 and 10 mu with --integrator fire
          (CJ 50, SJ 50 at D = 0.0025 and 0.005 per mu, pooled; 60 at
          mu = 3 and 10; files fire_*), and Fig. 3(b)
          at mu = 0.1 over N = 16 (the medium scale's counts and offsets),
          32 (CJ 20, SJ 20 at D = 0.005, 0.01 as validate/results/
          ensemble_n32, and 0.02), 64 (CJ 50, SJ 50 at D = 0.005 and 0.01)
          and 128 (D = 0.0025, 0.005 and 0.01): SPEC's labelled fast
          mode, certified under the strict rule, but a different (inertial)
          path to each frictional packing than the default's; no A/B or
          null space (those are N = 16 studies)
  fire64  what fire128 leaves at other N, at the paper's N and counts with
          --integrator fire: Fig. 3(a) at N = 32 (mu = 0, 0.1, 1; CJ 50,
          SJ 50 at D = 0.0025, 0.005, 0.01, 0.02, 0.04) and Figs. 4-5 at
          N = 64 (the same mu; CJ 1000, SJ 1000 at D = 0.005); Fig. 2 of the
          N = 64 packings, Fig. 3(b) at N = 32 and 64. Files fire_*, as
          fire128's (whose N = 32 and 64 files at mu = 0.1 are these
          files' first 20 and 50 seeds)
Every scale runs all its CJ ensembles first, then the SJ ones, then A and B.
Before running, the script prints an estimate of the wall time from the
mean wall seconds per packing of the ensembles already in WORK_DIR (else of
the built-in table measured on a 2-core machine, TIME_PER_PACKING). Exits 1
if a jamode run fails to start or exits non-zero, 2 on bad arguments.
"""
import argparse
import csv
import io
import json
import lzma
import math
import os
import shutil
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from jamode_plot import (InputError, SIGMA_HAT, make_output_dir, plt,  # noqa: E402
                         protocol_style, run_main, save_figure)
from false_jamming import BusyFile, mu_text, read_ensemble, run_ensemble, run_in  # noqa: E402
from plot_analysis import gaussian_pdf, weibull_pdf  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

DELTA_GAMMA_B = "1e-10"
JAMMED = ("jammed_certified", "jammed_uncertified")


def scale(prefix, cj_extra, sj_extra, ensembles, fig2, fig3a, fig3b, fig4, fig5, ab, nullspace,
          seed=1):
    """ensembles: {(N, mu): (cj_count, {offset: sj_count})}; fig2/fig4/fig5: (N, [mu]);
    fig3a: (N, [mu]); fig3b: (mu, [N]); ab: [(N, mu, offset)]; nullspace: (N, mu)."""
    return dict(prefix=prefix, cj_extra=cj_extra, sj_extra=sj_extra, ensembles=ensembles,
                fig2=fig2, fig3a=fig3a, fig3b=fig3b, fig4=fig4, fig5=fig5, ab=ab,
                nullspace=nullspace, seed=seed)


FULL_MU = [0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0]
FULL_OFFSETS = [0.0025, 0.005, 0.01, 0.02]
FIG4_MU = [0.0, 0.1, 1.0]


def _full():
    ens = {}

    def add(n, mu, cj, offsets, sj):
        old_cj, old_sj = ens.get((n, mu), (0, {}))
        merged = dict(old_sj)
        for d in offsets:
            merged[d] = max(merged.get(d, 0), sj)
        ens[(n, mu)] = (max(old_cj, cj), merged)

    for mu in FULL_MU:                      # Fig. 2 (and 5): N = 128, > 50 per mu
        add(128, mu, 50, FULL_OFFSETS, 50)
    for mu in (0.0, 0.1, 1.0):              # Fig. 3(a): N = 32
        add(32, mu, 50, FULL_OFFSETS + [0.04], 50)
    for n in (16, 32, 64, 128):             # Fig. 3(b): mu = 0.1
        add(n, 0.1, 50, FULL_OFFSETS + [0.04], 50)
    for mu in (0.0, 0.1, 1.0):              # Fig. 4: N = 64, > 1e3 packings
        add(64, mu, 1000, [0.005], 1000)
    add(16, 0.1, 2000, FULL_OFFSETS + [0.04], 2000)  # Table 1: 1987 CJ, 8925 SJ
    add(16, 0.0, 500, [0.01], 500)          # A at mu = 0
    return scale("", [], [], ens, fig2=(128, FULL_MU), fig3a=(32, [0.0, 0.1, 1.0]),
                 fig3b=(0.1, [16, 32, 64, 128]), fig4=(64, [0.0, 0.1, 1.0]),
                 fig5=(128, FULL_MU), ab=[(16, 0.1, FULL_OFFSETS + [0.04]), (16, 0.0, [0.01])],
                 nullspace=(16, 0.1))


def _fire128():
    """Figs. 2-5 at the paper's N = 128 over its 10 mu with FIRE (SPEC 4's labelled
    fast mode: every packing certified under the strict rule, but FIRE's inertial
    path is not the overdamped one, so its frictional packings are other packings
    than the faithful default's; validate/fire_vs_default.py compares the two on
    the seeds both ran, N = 16-128)."""
    # N = 16 and 32 at mu = 0.1 repeat the medium scale's and ensemble_n32's
    # seeds, counts and offsets, so FIRE can be set beside the faithful default
    # on the same starts; N = 64 fills in Fig. 3(b).
    ens = {(16, 0.1): (20, {0.002: 10, 0.005: 10, 0.01: 10, 0.02: 10}),
           (32, 0.1): (20, {0.005: 20, 0.01: 20, 0.02: 20}),
           (64, 0.1): (50, {0.005: 50, 0.01: 50})}
    # SJ at two offsets per seed, pooled in Fig. 2 as the paper pools its series
    # phi_alpha: at one offset only 20-78% of the seeds jam by gamma = 1, short
    # of the paper's "more than 50 MS packings at each mu".
    ens.update({(128, mu): (50, {0.0025: 50, 0.005: 50}) for mu in FULL_MU})
    ens[(128, 0.1)] = (50, {0.0025: 50, 0.005: 50, 0.01: 50})  # and Fig. 3(b) at N = 128
    # At mu = 3 and 10, 3 of the first 50 compressions end at the step cap and
    # a few creep towards jamming for days (SPEC 6.1's step only halves), so
    # 60 seeds give Fig. 2 at least 50 jammed CJ packings per mu.
    for mu in (3.0, 10.0):
        ens[(128, mu)] = (60, {0.0025: 60, 0.005: 60})
    fire = ["--integrator", "fire"]
    return scale("fire_", fire, fire, ens, fig2=(128, FULL_MU), fig3a=(128, FULL_MU),
                 fig3b=(0.1, [16, 32, 64, 128]), fig4=(128, [0.0, 0.1, 1.0]),
                 fig5=(128, FULL_MU), ab=[], nullspace=None)


def _fire64():
    """The figures fire128 leaves at other N, at the paper's N and counts with
    FIRE: Fig. 3(a) at N = 32 (mu = 0, 0.1, 1; CJ 50, SJ 50 at each of the full
    scale's offsets) and Figs. 4-5 at N = 64 (the same mu; CJ 1000 and SJ 1000 at
    D = 0.005). Same labelled fast mode and file names as fire128: a file of one
    serves the other, a superset by its seeds."""
    ens = {(32, mu): (50, {d: 50 for d in FULL_OFFSETS + [0.04]}) for mu in FIG4_MU}
    ens.update({(64, mu): (1000, {0.005: 1000}) for mu in FIG4_MU})
    fire = ["--integrator", "fire"]
    return scale("fire_", fire, fire, ens, fig2=(64, FIG4_MU), fig3a=(32, FIG4_MU),
                 fig3b=(0.1, [32, 64]), fig4=(64, FIG4_MU), fig5=(64, FIG4_MU), ab=[],
                 nullspace=None)


SCALES = {
    "smoke": scale("smoke_", ["--dphi", "1e-3"], ["--dphi", "1e-3", "--dgamma", "1e-3"],
                   {(16, 0.1): (1, {0.005: 1})}, fig2=(16, [0.1]), fig3a=(16, [0.1]),
                   fig3b=(0.1, [16]), fig4=(16, [0.1]), fig5=(16, [0.1]),
                   ab=[(16, 0.1, [0.005])], nullspace=(16, 0.1), seed=2),
    "quick": scale("", [], [], {(16, 0.1): (3, {0.002: 2, 0.005: 2}),
                                (16, 1.0): (3, {0.002: 2, 0.005: 2}),
                                (16, 0.0): (2, {0.005: 2})},
                   fig2=(16, [0.0, 0.1, 1.0]), fig3a=(16, [0.0, 0.1, 1.0]), fig3b=(0.1, [16]),
                   fig4=(16, [0.0, 0.1, 1.0]), fig5=(16, [0.0, 0.1, 1.0]),
                   ab=[(16, 0.1, [0.002, 0.005]), (16, 0.0, [0.005])], nullspace=(16, 0.1)),
    "medium": scale("", [], [], {(16, 0.01): (20, {0.002: 10, 0.005: 10}),
                                 (16, 0.1): (20, {0.002: 10, 0.005: 10, 0.01: 10, 0.02: 10}),
                                 (16, 1.0): (20, {0.002: 10, 0.005: 10}),
                                 (16, 0.0): (10, {0.005: 10}),
                                 (32, 0.1): (20, {0.01: 20})},
                    fig2=(16, [0.0, 0.01, 0.1, 1.0]), fig3a=(16, [0.0, 0.01, 0.1, 1.0]),
                    fig3b=(0.1, [16, 32]), fig4=(16, [0.0, 0.1, 1.0]),
                    fig5=(16, [0.0, 0.01, 0.1, 1.0]),
                    ab=[(16, 0.1, [0.002, 0.005, 0.01, 0.02]), (16, 0.0, [0.005])],
                    nullspace=(16, 0.1)),
    "full": _full(),
    "fire128": _fire128(),
    "fire64": _fire64(),
}

# Mean wall seconds per packing on one core of the 2-core development machine
# (shared with other jobs, load average 6-10, so upper bounds), for the estimate
# when WORK_DIR holds no finished packing of that kind yet. CJ: the strict-rule
# ensembles of validate/false_jamming.py's full scale (N = 16: 20 seeds at each of
# mu = 0.01, 0.1, 1, 14-21 s; N = 32: 10 seeds, 73 s; N = 64: 6 seeds, 323 s, all
# at mu = 0.1); N = 128 extrapolated by the N = 32 -> 64 ratio (5.2x; no N = 128
# compression has finished on this machine). SJ: the CJ time times SJ_FACTOR[D]
# (SJ compresses to phi_J^i first, then shears; a run that reaches gamma_max = 1
# unjammed takes 1e4 strain steps and 10-20x a CJ run): 4.2-10.4x, 6.5x on average,
# at N = 16, D = 0.002 and 0.005 by this script's medium scale (20-40% of those runs
# unjammed); D >= 0.01 guessed upwards from there, as more runs reach gamma_max
# (validate/results/ensemble_n32: N = 32, D = 0.01, 4.8x with half unjammed). A: a
# fraction of a second. B (delta_gamma 1e-10): N = 16 measured by the medium
# scale (validate/results/paper_figures: 201 s per packing at mu = 0.1, two of
# the 20 running the 1e5 increments to the strain cap for ~1200 s each; 0.65 s
# at mu = 0), N = 32 from ensemble_n32 (105 s, no run at the cap), larger N
# scaled by the CJ ratios.
TIME_PER_PACKING = {
    "cj": {16: 17.0, 32: 73.0, 64: 323.0, 128: 1700.0},
    "A": {16: 0.05, 32: 0.1, 64: 0.3, 128: 1.0},
    "B": {16: 200.0, 32: 105.0, 64: 460.0, 128: 2400.0},
}
SJ_FACTOR = {0.002: 6.5, 0.005: 6.5, 0.01: 8.0, 0.02: 12.0, 0.04: 14.0}


# The same for --integrator fire (validate/results/bench_protocol/run_v7: one seed
# per N at mu = 0.1, CJ; an N = 128 SJ run at D = 0.01 that reached gamma_max = 1
# unjammed took 50 s, 7x its CJ, within SJ_FACTOR's range).
FIRE_TIME_PER_PACKING = {"cj": {16: 1.1, 32: 1.5, 64: 5.1, 128: 9.3}}


def table_seconds(kind, n, fire=False):
    table = (FIRE_TIME_PER_PACKING if fire and kind in FIRE_TIME_PER_PACKING
             else TIME_PER_PACKING)[kind]
    near = min(table, key=lambda k: abs(math.log(k / n)))
    return table[near] * (n / near) ** 2.3


def sj_factor(d):
    return SJ_FACTOR[min(SJ_FACTOR, key=lambda k: abs(math.log(k / d)))]


# ---- file names and runs ----------------------------------------------------

def cj_name(sc, n, mu):
    return f"{sc['prefix']}cj{n}_mu{mu_text(mu)}_strict.h5"


def sj_name(sc, n, mu, d):
    return f"{sc['prefix']}sj{n}_mu{mu_text(mu)}_off{d:g}.h5"


def a_name(sc, n, mu, d):
    return f"{sc['prefix']}A_on_sj{n}_mu{mu_text(mu)}_off{d:g}.h5"


def b_name(sc, n, mu):
    return f"{sc['prefix']}B_on_cj{n}_mu{mu_text(mu)}_dg{DELTA_GAMMA_B}.h5"


def plan(sc):
    """Every run of the scale in order: dicts of kind, N, mu, offset, count, file,
    source (A, B)."""
    runs = []
    for (n, mu), (cj, sj) in sc["ensembles"].items():
        runs.append(dict(kind="cj", N=n, mu=mu, offset=None, count=cj, file=cj_name(sc, n, mu)))
    for (n, mu), (cj, sj) in sc["ensembles"].items():
        for d, count in sj.items():
            runs.append(dict(kind="sj", N=n, mu=mu, offset=d, count=count,
                             file=sj_name(sc, n, mu, d)))
    fire = "fire" in sc["cj_extra"]
    for r in runs:
        r["fire"] = fire
    for n, mu, offsets in sc["ab"]:
        for d in offsets:
            runs.append(dict(kind="A", N=n, mu=mu, offset=d,
                             count=sc["ensembles"][(n, mu)][1][d], file=a_name(sc, n, mu, d),
                             source=sj_name(sc, n, mu, d)))
        runs.append(dict(kind="B", N=n, mu=mu, offset=None, count=sc["ensembles"][(n, mu)][0],
                         file=b_name(sc, n, mu), source=cj_name(sc, n, mu)))
    return runs


def read_records(path):
    """[(status, wall_seconds, protocol)] of a jamode file, [] if absent."""
    if not os.path.exists(path):
        return []
    out = []
    with h5py.File(path, "r") as f:
        if "packings" not in f:
            return []
        for key in sorted(f["packings"].keys()):
            a = f["packings"][key].attrs
            s = a.get("status", b"")
            p = a.get("protocol", b"")
            out.append((s.decode() if isinstance(s, bytes) else str(s),
                        float(a.get("wall_seconds", math.nan)),
                        p.decode() if isinstance(p, bytes) else str(p)))
    return out


def expected_packings(run, work_dir):
    """How many records the run will hold: its count for CJ and SJ; for A the
    jammed SJ sources, for B the jammed CJ sources (what exists now, else the
    source's count as an upper bound)."""
    if run["kind"] in ("cj", "sj"):
        return run["count"]
    src = read_records(os.path.join(work_dir, run["source"]))
    if not src:
        return run["count"]
    jammed = sum(s in JAMMED for s, _, _ in src)
    return jammed + max(0, run["count"] - len(src))


def mean_wall(path):
    walls = [w for _, w, _ in read_records(path) if math.isfinite(w)]
    return (float(np.mean(walls)), len(walls)) if walls else (math.nan, 0)


def timing_wall(row):
    """wall_per_packing of a timings.csv row, NaN when it has none."""
    try:
        return float(row.get("wall_per_packing", "nan"))
    except ValueError:
        return math.nan


def per_packing_seconds(run, work_dir, runs, prior=None):
    """Measured mean wall seconds per packing: this file's; else the earlier
    report's for this file (prior: its timings rows by file), or for the same
    kind and N at the nearest smaller mu (the cost grows with mu at mu >= 0.3 in
    every measured ensemble, so that is a low guess); else that of the other
    files of the same kind and N (and offset, for SJ) in WORK_DIR; for SJ else the
    CJ time (measured or tabled) times SJ_FACTOR; else the built-in table."""
    own, k = mean_wall(os.path.join(work_dir, run["file"]))
    if k:
        return own, "this file"
    prior = prior or {}
    earlier = timing_wall(prior.get(run["file"], {}))
    if math.isfinite(earlier):
        return earlier, "the earlier report's timings.csv"
    below = []  # the same kind and N at the nearest smaller mu, in the earlier report
    for row in prior.values():
        try:
            same = row["kind"] == run["kind"] and int(row["N"]) == run["N"]
            mu = float(row["mu"])
        except (KeyError, ValueError):
            continue
        if same and mu < run["mu"] and math.isfinite(timing_wall(row)):
            below.append((mu, timing_wall(row)))
    if below:
        mu, wall = max(below)
        return wall, f"the earlier report's at mu = {mu_text(mu)}"

    def measured(select):
        walls = [mean_wall(os.path.join(work_dir, r["file"])) for r in runs
                 if r is not run and select(r)]
        walls = [(m, c) for m, c in walls if c]
        total = sum(c for _, c in walls)
        return (sum(m * c for m, c in walls) / total, total) if total else (math.nan, 0)

    same, c = measured(lambda r: r["kind"] == run["kind"] and r["N"] == run["N"]
                       and r["offset"] == run["offset"])
    if c:
        return same, f"{c} packings of other {run['kind']} files"
    if run["kind"] == "sj":
        f = sj_factor(run["offset"])
        cj, c = measured(lambda r: r["kind"] == "cj" and r["N"] == run["N"])
        if c:
            return cj * f, f"{c} CJ packings here x {f:g}"
        return table_seconds("cj", run["N"], run.get("fire", False)) * f, \
            f"built-in CJ time x {f:g}"
    return table_seconds(run["kind"], run["N"], run.get("fire", False)), "built-in table"


def estimate(runs, work_dir, jobs, skip=(), prior=None):
    print("estimate (wall time at --jobs %d, from mean wall seconds per packing):" % jobs)
    total = 0.0
    for r in runs:
        if r["file"] in skip:
            continue
        done = len(read_records(os.path.join(work_dir, r["file"])))
        todo = max(0, expected_packings(r, work_dir) - done)
        sec, source = per_packing_seconds(r, work_dir, runs, prior)
        t = todo * sec / (jobs if r["kind"] in ("cj", "sj", "B") else 1)
        total += t
        if todo:
            print(f"  {r['file']:40s} {todo:6d} to run x {sec:8.1f} s ({source}) = "
                  f"{t / 3600:8.2f} h")
    print(f"  total: {total / 60:.0f} min = {total / 3600:.2f} h = {total / 86400:.1f} days "
          f"at --jobs {jobs}", flush=True)
    return total


def run_jamode(jamode, args, cwd):
    print("running: jamode", " ".join(args), flush=True)
    done = run_in(jamode, args, cwd)
    if done.returncode != 0:
        raise RuntimeError(f"jamode {' '.join(args)} exited with {done.returncode}")


def execute(run, sc, jamode, work_dir, jobs):
    seed = [] if sc["seed"] == 1 else ["--seed", str(sc["seed"])]
    if run["kind"] == "cj":
        # false_jamming.py's exact command and name, so either script resumes the file.
        run_ensemble(jamode, os.path.join(work_dir, run["file"]), run["N"], run["mu"],
                     run["count"], seed, sc["cj_extra"], jobs)
    elif run["kind"] == "sj":
        # The CJ ensemble of the same N and mu (made first, with the same
        # compression options) gives each seed's phi_J: the SJ run's packings
        # are the same, without its own compression to phi_J (README).
        cj = cj_name(sc, run["N"], run["mu"])
        known = ["--phi-J-from", cj] if os.path.exists(os.path.join(work_dir, cj)) else []
        run_jamode(jamode, ["--protocol", "shear", "--quiet", "--N", str(run["N"]),
                            "--mu", mu_text(run["mu"]), "--phi-t-offset", f"{run['offset']:g}",
                            "--count", str(run["count"]), "--jobs", str(jobs),
                            "--out", run["file"]] + known + seed + sc["sj_extra"], work_dir)
    elif run["kind"] == "A":
        run_jamode(jamode, ["--protocol", "A", "--quiet", "--input", run["source"],
                            "--out", run["file"]], work_dir)
    else:
        run_jamode(jamode, ["--protocol", "B", "--quiet", "--input", run["source"],
                            "--delta-gamma", DELTA_GAMMA_B, "--jobs", str(jobs),
                            "--out", run["file"]], work_dir)


def jamode_json(jamode, args, cwd, save=None):
    done = run_in(jamode, args + ["--json"], cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"jamode {' '.join(args)}: exit {done.returncode}: "
                           f"{done.stderr.strip()}")
    if save:
        with open(save, "w") as f:
            f.write(done.stdout)
    return nulls_to_nan(json.loads(done.stdout))


def nan_to_null(doc):
    """The inverse of nulls_to_nan, so that the JSON written is standard JSON."""
    if isinstance(doc, float) and not math.isfinite(doc):
        return None
    if isinstance(doc, list):
        return [nan_to_null(v) for v in doc]
    if isinstance(doc, dict):
        return {k: nan_to_null(v) for k, v in doc.items()}
    return doc


def nulls_to_nan(doc):
    """JSON null (a number jamode could not compute) as NaN, recursively."""
    if doc is None:
        return math.nan
    if isinstance(doc, list):
        return [nulls_to_nan(v) for v in doc]
    if isinstance(doc, dict):
        return {k: nulls_to_nan(v) for k, v in doc.items()}
    return doc


# ---- carrying an earlier report's analysis --------------------------------------

GROUP_TABLES = ("groups", "status_counts", "quantities", "sigma_hat_xy_fits",
                "sigma_hat_xy_histogram", "mobility", "mobility_histogram", "gamma_J_vs_phi_t")


def read_previous(out_dir):
    """The analysis and the timings rows an earlier report left in OUT_DIR, or
    (None, {}) when there is none."""
    doc, timings = None, {}
    path = os.path.join(out_dir, "json", "analysis.json")
    if os.path.exists(path):
        with open(path) as f:
            doc = nulls_to_nan(json.load(f))
        if not isinstance(doc, dict) or not isinstance(doc.get("groups"), list):
            raise InputError(f"{path} is not an analysis written by this script")
    path = os.path.join(out_dir, "timings.csv")
    if os.path.exists(path):
        with open(path, newline="") as f:
            timings = {r["file"]: r for r in csv.DictReader(f)}
    return doc, timings


def group_files(g):
    return tuple(sorted(str(g["files"]).split(" ")))


def complete_elsewhere(runs, work_dir, previous, sc):
    """The CJ and SJ files of the plan that need not run again: absent from
    WORK_DIR, complete (count packings) in the earlier report's analysis, and
    the source of no A or B run and of no null-space study, which need the file
    itself."""
    if not previous:
        return set()
    counts = {}
    for g in previous["groups"]:
        files = group_files(g)
        if len(files) == 1:
            counts[files[0]] = int(g["packings"])
    needed = {r["source"] for r in runs if r["kind"] in ("A", "B")}
    if sc["nullspace"] is not None:
        needed.add(cj_name(sc, *sc["nullspace"]))
    return {r["file"] for r in runs
            if r["kind"] in ("cj", "sj") and r["file"] not in needed
            and not os.path.exists(os.path.join(work_dir, r["file"]))
            and counts.get(r["file"], 0) >= r["count"]}


def carry_over(doc, previous, wanted):
    """doc with every group of the earlier analysis `previous` whose files are all
    among `wanted` (this scale's CJ and SJ files) and that holds more packings
    than the same files give now (absent: none), in place of the present one.
    Files made again from the same seeds by the same command give the same bits,
    so a group with more packings is a superset of one with fewer. Returns the
    merged analysis and the carried file names."""
    if not previous:
        return doc, []
    now = {group_files(g): g for g in doc.get("groups", [])}
    in_now = {f for g in doc.get("groups", []) for f in group_files(g)}
    carry, carried = [], []
    for g in previous["groups"]:
        files = group_files(g)
        if not all(f in wanted for f in files):
            continue
        same = now.get(files)
        if same is None and any(f in in_now for f in files):
            # the files are grouped differently now: neither side is a superset
            print(f"earlier analysis of {' '.join(files)}: grouped otherwise now; "
                  "not carried", file=sys.stderr)
            continue
        if same is not None and int(same["packings"]) >= int(g["packings"]):
            continue
        carry.append(g)
        carried += files
    if not carry:
        return doc, []
    drop = {int(now[group_files(g)]["group"]) for g in carry if group_files(g) in now}
    merged = {k: v for k, v in doc.items() if k not in GROUP_TABLES}
    for t in GROUP_TABLES:
        merged[t] = [r for r in doc.get(t, []) if int(r["group"]) not in drop]
    next_id = max([int(g["group"]) for g in merged["groups"]] + [0]) + 1
    for g in carry:
        old_id = int(g["group"])
        for t in GROUP_TABLES:
            for r in previous.get(t, []):
                if int(r["group"]) == old_id:
                    merged[t].append(dict(r, group=next_id))
        next_id += 1
    notes = dict(merged.get("notes", previous.get("notes", {})))
    notes["carried"] = [f"groups of {', '.join(sorted(carried))} carried from an earlier "
                        "report's analysis (their files were absent or held fewer packings)"]
    merged["notes"] = notes
    return merged, sorted(carried)


# ---- partial ensembles kept in OUT_DIR between machines -----------------------

PARTIAL_DIR = "partial"


def partial_path(out_dir, name):
    return os.path.join(out_dir, PARTIAL_DIR, name + ".xz")


def count_packings(data):
    """Packings in a jamode file given as bytes."""
    with h5py.File(io.BytesIO(data), "r") as f:
        return len(f["packings"]) if "packings" in f else 0


# jamode keeps a checkpoint of each packing in progress in <file>.checkpoints/
# <id>.ckpt (docs/FORMAT.md), so a stopped run loses at most a minute of it;
# they are kept beside the partial file as partial/<file>.checkpoints/
# <id>.ckpt.xz and restored with it.
CHECKPOINTS = ".checkpoints"


def packing_ids(path):
    """Ids of the packings in a jamode file (empty if absent)."""
    if not os.path.exists(path):
        return set()
    with h5py.File(path, "r") as f:
        return set(f["packings"].keys()) if "packings" in f else set()


def work_checkpoints(work_dir, name, done):
    """{id: path} of WORK_DIR's checkpoints of `name` for packings not in `done`."""
    folder = os.path.join(work_dir, name + CHECKPOINTS)
    if not os.path.isdir(folder):
        return {}
    return {f[:-len(".ckpt")]: os.path.join(folder, f) for f in sorted(os.listdir(folder))
            if f.endswith(".ckpt") and f[:-len(".ckpt")] not in done}


def kept_checkpoints(out_dir, name):
    """{id: path} of the checkpoints kept with the partial copy of `name`."""
    folder = partial_path(out_dir, name)[:-len(".xz")] + CHECKPOINTS
    if not os.path.isdir(folder):
        return {}
    return {f[:-len(".ckpt.xz")]: os.path.join(folder, f) for f in sorted(os.listdir(folder))
            if f.endswith(".ckpt.xz")}


def restore_partials(runs, work_dir, out_dir):
    """Unpack OUT_DIR/partial/<file>.xz into WORK_DIR for every CJ and SJ file of
    the plan that WORK_DIR lacks, with the checkpoints kept beside it, so that
    the run resumes it (jamode checks that the file holds a run of the same
    parameters, and each checkpoint that it is of this run and packing).
    Returns the restored names."""
    restored = []
    for r in runs:
        src, dst = partial_path(out_dir, r["file"]), os.path.join(work_dir, r["file"])
        if r["kind"] not in ("cj", "sj") or not os.path.exists(src) or os.path.exists(dst):
            continue
        with lzma.open(src) as f:
            data = f.read()
        tmp = dst + ".partial-restore"
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, dst)
        checkpoints = kept_checkpoints(out_dir, r["file"])
        folder = dst + CHECKPOINTS
        if checkpoints and not os.path.exists(folder):
            os.makedirs(folder)
            for pid, path in checkpoints.items():
                with lzma.open(path) as f:
                    blob = f.read()
                target = os.path.join(folder, pid + ".ckpt")
                with open(target + ".partial-restore", "wb") as f:
                    f.write(blob)
                os.replace(target + ".partial-restore", target)
        restored.append(r["file"])
        with_ck = f", {len(checkpoints)} in progress from checkpoints" if checkpoints else ""
        print(f"{r['file']}: restored from {os.path.relpath(src, out_dir)} "
              f"({count_packings(data)} of {r['count']} packings{with_ck}); a run resumes it",
              file=sys.stderr)
    return restored


def write_xz(path, data):
    make_output_dir(os.path.dirname(path))
    with lzma.open(path + ".partial-write", "wb", preset=9) as f:
        f.write(data)
    os.replace(path + ".partial-write", path)


def save_partials(runs, work_dir, out_dir):
    """Keep every CJ and SJ file of WORK_DIR that holds some but not all of its
    packings, or none but checkpoints of packings in progress, as
    OUT_DIR/partial/<file>.xz with those checkpoints beside it (a killed or
    stopped run's work, which the analysis alone cannot resume), and drop the
    kept copy of a file that is now complete. A kept copy is never replaced
    by one with fewer packings; with as many, its checkpoints are replaced by
    WORK_DIR's when it has any (they are the later ones). Returns (kept,
    dropped) names."""
    kept, dropped = [], []
    for r in runs:
        path, keep = os.path.join(work_dir, r["file"]), partial_path(out_dir, r["file"])
        keep_ck = keep[:-len(".xz")] + CHECKPOINTS
        if r["kind"] not in ("cj", "sj") or not os.path.exists(path):
            continue
        try:
            done = packing_ids(path)
        except OSError:  # being written; its kept copy (if any) stays
            continue
        n = len(done)
        if n >= r["count"]:
            if os.path.exists(keep):
                os.remove(keep)
                shutil.rmtree(keep_ck, ignore_errors=True)
                dropped.append(r["file"])
            continue
        checkpoints = work_checkpoints(work_dir, r["file"], done)
        if n == 0 and not checkpoints:
            continue
        with open(path, "rb") as f:
            data = f.read()
        kept_n = -1
        if os.path.exists(keep):
            with lzma.open(keep) as f:
                kept_n = count_packings(f.read())
        if kept_n > n or (kept_n == n and not checkpoints):
            continue
        if kept_n < n:
            write_xz(keep, data)
        shutil.rmtree(keep_ck, ignore_errors=True)
        for pid, ck in checkpoints.items():
            with open(ck, "rb") as f:
                write_xz(os.path.join(keep_ck, pid + ".ckpt.xz"), f.read())
        kept.append(r["file"])
        with_ck = f", with {len(checkpoints)} checkpoint{'' if len(checkpoints) == 1 else 's'} of packings in progress" \
            if checkpoints else ""
        print(f"{r['file']}: {n} of {r['count']} packings kept as "
              f"{os.path.relpath(keep, out_dir)}{with_ck}", file=sys.stderr)
    if os.path.isdir(os.path.join(out_dir, PARTIAL_DIR)) and not os.listdir(
            os.path.join(out_dir, PARTIAL_DIR)):
        os.rmdir(os.path.join(out_dir, PARTIAL_DIR))
    return kept, dropped


# ---- statistics from analyze's tables ----------------------------------------

class Analysis:
    """`jamode analyze --json` of a set of files, looked up by file name."""

    def __init__(self, doc):
        self.doc = doc
        self.groups = doc.get("groups", [])

    def group_of(self, name):
        for g in self.groups:
            if name in str(g["files"]).split(" "):
                return g
        return None

    def rows(self, table, gid):
        return [r for r in self.doc.get(table, []) if int(r["group"]) == int(gid)]

    def quantity(self, gid, q):
        for r in self.rows("quantities", gid):
            if r["quantity"] == q:
                return r
        return None

    def statuses(self, gid):
        return {r["status"]: int(r["count"]) for r in self.rows("status_counts", gid)}

    def fits(self, gid):
        out = {}
        for r in self.rows("sigma_hat_xy_fits", gid):
            out[(r["fit"], r["parameter"])] = (r["value"], r.get("se"))
            out[(r["fit"], "n")] = (r["n"], None)
            out[(r["fit"], "excluded")] = (r.get("excluded", 0), None)
        return out


def num(x):
    return math.nan if x is None else float(x)


def pooled(rows):
    """Mean, sd, se and n of the union of groups given as analyze quantity rows
    (n, mean, sd): exact, from the group sums of values and squares."""
    rows = [r for r in rows if r and r["n"] > 0]
    n = sum(int(r["n"]) for r in rows)
    if n == 0:
        return dict(n=0, mean=math.nan, sd=math.nan, se=math.nan)
    mean = sum(r["n"] * num(r["mean"]) for r in rows) / n
    ss = sum((r["n"] - 1) * (num(r["sd"]) ** 2 if r["n"] > 1 else 0.0)
             + r["n"] * (num(r["mean"]) - mean) ** 2 for r in rows)
    sd = math.sqrt(ss / (n - 1)) if n > 1 else math.nan
    return dict(n=n, mean=mean, sd=sd, se=sd / math.sqrt(n) if n > 1 else math.nan)


def single(row):
    if not row or not row["n"] > 0:
        return dict(n=0, mean=math.nan, sd=math.nan, se=math.nan)
    return dict(n=int(row["n"]), mean=num(row["mean"]), sd=num(row["sd"]), se=num(row["se"]))


def fmt(v, digits=3):
    """digits significant digits; scientific below 1e-2 and from 1e4."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if v != 0 and (abs(v) < 1e-2 or abs(v) >= 1e4):
        return f"{v:.{max(digits - 1, 0)}e}"
    return f"{v:#.{digits}g}".rstrip(".")


def pm(s, digits=4):
    """'mean +- se (n)'."""
    if not s or s["n"] == 0:
        return "n/a (n = 0)"
    se = "" if not math.isfinite(s["se"]) else f" ± {fmt(s['se'], 2)}"
    return f"{fmt(s['mean'], digits)}{se} (n = {s['n']})"


# ---- the figures ------------------------------------------------------------

def mu_axis(ax, mus):
    if any(m == 0 for m in mus):
        positive = [m for m in mus if m > 0]
        ax.set_xscale("symlog", linthresh=min(positive) if positive else 1.0)
        # No negative friction: the axis starts at mu = 0 (symlog's automatic
        # limits reached -1e-2 with mu = 0 and 1e-3 as the smallest values).
        ax.set_xlim(left=-0.02 * min(positive) if positive else -0.05)
    elif len(mus) > 1:
        ax.set_xscale("log")
    ax.set_xlabel(r"friction coefficient $\mu$")


def fig2_rows(sc, an, runs):
    n, mus = sc["fig2"]
    rows = []
    for mu in mus:
        cj = an.group_of(cj_name(sc, n, mu))
        sjs = [an.group_of(r["file"]) for r in runs
               if r["kind"] == "sj" and r["N"] == n and r["mu"] == mu]
        sjs = [g for g in sjs if g]
        for q in ("z", "phi_J"):
            c = single(an.quantity(cj["group"], q)) if cj else single(None)
            s = pooled([an.quantity(g["group"], q) for g in sjs])
            rel = (s["mean"] - c["mean"]) / c["mean"] if c["n"] and s["n"] else math.nan
            rel_se = (math.sqrt(c["se"] ** 2 + s["se"] ** 2) / c["mean"]
                      if c["n"] > 1 and s["n"] > 1 else math.nan)
            rows.append(dict(N=n, mu=mu, quantity=q, cj_n=c["n"], cj_mean=c["mean"],
                             cj_sd=c["sd"], cj_se=c["se"], sj_n=s["n"], sj_mean=s["mean"],
                             sj_sd=s["sd"], sj_se=s["se"],
                             sj_offsets=" ".join(f"{float(str(g['phi_t'])[6:]):g}"
                                                 for g in sjs),
                             rel_dev=rel, rel_dev_se=rel_se))
    return rows


def isostatic_rows(sc, an, runs):
    """Fig. 2's packings against generalized isostaticity (Shundyak, van Hecke
    and van Saarloos, PRE 75, 010301 (2007)): a frictional disk has 3 degrees
    of freedom, a sticking contact imposes 2 constraints and a sliding one
    (fully mobilized, |f_t| = mu f_n) 1, so a stable packing has z >= 3 + n_m,
    n_m the sliding contacts per non-rattler disk. Per mu > 0 and protocol
    (SJ pooled over its offsets): <z>, the sliding fraction f_s of the
    load-bearing contacts z counts, n_m = f_s <z>/2 (N' = 2 N_c/<z>, to second
    order in z's spread) and the margin <z> - 3 - n_m. margin_se: z's se times
    (1 - f_s/2) with a Poisson count on the sliding contacts, in quadrature;
    contacts within one packing are not independent, so it is a lower bound."""
    n, mus = sc["fig2"]
    rows = []
    for mu in mus:
        if mu <= 0:
            continue
        cj = an.group_of(cj_name(sc, n, mu))
        sjs = [g for g in (an.group_of(r["file"]) for r in runs
                           if r["kind"] == "sj" and r["N"] == n and r["mu"] == mu) if g]
        for side, groups in (("cj", [cj] if cj else []), ("sj", sjs)):
            z = pooled([an.quantity(g["group"], "z") for g in groups])
            contacts = sliding = 0
            for g in groups:
                m = an.rows("mobility", g["group"])
                if m:
                    contacts += int(m[0]["contacts"])
                    sliding += int(m[0]["sliding"])
            if z["n"] == 0 or contacts == 0:
                continue
            f = sliding / contacts
            n_m = f * z["mean"] / 2
            zse = z["se"] if math.isfinite(z["se"]) else 0.0
            se = math.hypot(zse * (1 - f / 2), n_m / math.sqrt(sliding) if sliding else 0.0)
            rows.append(dict(N=n, mu=mu, protocol=side, n=z["n"], z=z["mean"], z_se=z["se"],
                             contacts=contacts, sliding=sliding, sliding_fraction=f, n_m=n_m,
                             margin=z["mean"] - 3 - n_m, margin_se=se))
    return rows


PAIRED_CSV = "fig2_paired.csv"


def paired_rows(sc, runs, work_dir, out_dir):
    """SJ packings against the CJ packings of the same seeds. At one offset
    only some seeds jam in shear, and if they are not a fair sample of the
    CJ ensemble the pooled (SJ - CJ)/CJ mixes that selection with the
    protocol's own effect. Per SJ file (Fig. 2's N, and Fig. 3's series of
    offsets at smaller N) whose CJ file is in WORK_DIR, for z and phi_J over
    the seeds jammed in both: the SJ mean, the CJ mean over those seeds and
    over all jammed CJ seeds, the paired difference (mean and se of SJ - CJ
    seed by seed), the selection (CJ over those seeds minus CJ over all),
    the pooled difference (SJ over those seeds minus CJ over all: paired
    plus selection, se from the two means' se) and r, the correlation of a
    seed's SJ and CJ values (near 0, pairing gains nothing and the paired
    difference carries the selection in full). A file absent now keeps the
    row of the earlier report's fig2_paired.csv, marked carried."""
    earlier = {}
    path = os.path.join(out_dir, PAIRED_CSV)
    if os.path.exists(path):
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                earlier.setdefault(r["file"], []).append(dict(r, source="carried"))
    rows = []
    for r in runs:
        if r["kind"] != "sj":
            continue
        n = r["N"]
        cj_file = cj_name(sc, n, r["mu"])
        try:
            sj = read_ensemble(os.path.join(work_dir, r["file"]))
            cj = read_ensemble(os.path.join(work_dir, cj_file))
        except (BusyFile, OSError, KeyError):
            rows += earlier.get(r["file"], [])
            continue
        cj_jammed = {c["seed"]: c for c in cj if c["status"] in JAMMED}
        sj_jammed = {s["seed"]: s for s in sj if s["status"] in JAMMED}
        seeds = sorted(set(cj_jammed) & set(sj_jammed))
        for q in ("z", "phi_J"):
            d = np.array([sj_jammed[s][q] - cj_jammed[s][q] for s in seeds])
            same = np.array([cj_jammed[s][q] for s in seeds])
            every = np.array([c[q] for c in cj_jammed.values()])
            if len(seeds) < 3 or len(every) < 2:
                continue
            sj_values = np.array([sj_jammed[s][q] for s in seeds])
            # phi_J's paired difference is -D exactly (r = 1 but for rounding).
            spread = sj_values.std() > 0 and same.std() > 0
            r_seed = float(np.corrcoef(same, sj_values)[0, 1]) if spread else float("nan")
            rows.append(dict(file=r["file"], N=n, mu=r["mu"], offset=r["offset"], quantity=q,
                             n_pairs=len(seeds), sj_mean=float(sj_values.mean()),
                             cj_same_seeds_mean=float(same.mean()),
                             cj_all_mean=float(every.mean()), cj_all_n=len(every),
                             paired_diff=float(d.mean()),
                             paired_diff_se=float(d.std(ddof=1) / math.sqrt(len(d))),
                             selection=float(same.mean() - every.mean()),
                             pooled_diff=float(sj_values.mean() - every.mean()),
                             pooled_diff_se=float(math.hypot(
                                 sj_values.std(ddof=1) / math.sqrt(len(seeds)),
                                 every.std(ddof=1) / math.sqrt(len(every)))),
                             r_seed=r_seed, source="this report"))
    return rows


def plot_fig2(rows, out_dir):
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    mus = sorted({r["mu"] for r in rows})
    for ax, q, label, refs in ((axes[0], "z", r"$\langle z_J\rangle$", (4.0, 3.0)),
                               (axes[1], "phi_J", r"$\langle\phi_J\rangle$", (0.835, 0.765))):
        sel = sorted((r for r in rows if r["quantity"] == q), key=lambda r: r["mu"])
        for side, proto, ls in (("cj", "compress", "-"), ("sj", "shear", ":")):
            st = protocol_style(proto)
            pts = [r for r in sel if r[f"{side}_n"] > 0]
            ax.errorbar([r["mu"] for r in pts], [r[f"{side}_mean"] for r in pts],
                        yerr=[r[f"{side}_se"] if math.isfinite(r[f"{side}_se"]) else 0
                              for r in pts],
                        marker=st["marker"], fillstyle=st["fillstyle"], color=st["colour"],
                        linestyle=ls, capsize=3, label=st["label"])
        for y in refs:
            ax.axhline(y, color="0.6", lw=0.8, linestyle="--")
        ax.axvline(0.1, color="0.8", lw=0.8)
        mu_axis(ax, mus)
        ax.set_ylabel(label + " (bars: standard error)")
        ax.legend(fontsize=7)
    n = rows[0]["N"] if rows else 0
    axes[0].set_title(f"(a) N = {n}; dashed: paper's limits 4 and 3", fontsize=9)
    axes[1].set_title("(b) dashed: paper's 0.835 and 0.765; SJ pooled over D", fontsize=9)
    save_figure(fig, out_dir, "fig2_z_phi", rows)


def gamma_rows(an, files, n, mu, cj_file):
    out = []
    cjg = an.group_of(cj_file)
    cj_phi = single(an.quantity(cjg["group"], "phi_J")) if cjg else single(None)
    for name in files:
        g = an.group_of(name)
        if not g:
            continue
        st = an.statuses(g["group"])
        for r in an.doc.get("gamma_J_vs_phi_t", []):
            if int(r["group"]) == int(g["group"]):
                out.append(dict(N=n, mu=mu, phi_t=r["phi_t"], mean_phi_t=r["mean_phi_t"],
                                n_jammed=int(r["n"]), packings=int(g["packings"]),
                                unjammed=st.get("unjammed", 0),
                                mean_gamma_J=r["mean_gamma_J"], sd=r["sd"], se=r["se"],
                                cj_mean_phi_J=cj_phi["mean"]))
    return sorted(out, key=lambda r: r["mean_phi_t"])


def plot_fig3(sc, an, runs, out_dir):
    (na, mus_a), (mub, ns_b) = sc["fig3a"], sc["fig3b"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    markers = ["^", "o", "s", "*", "D", "v", "P", "X", "<", ">"]
    all_rows = []
    for panel, ax, series in (("a", axes[0], [(na, mu) for mu in mus_a]),
                              ("b", axes[1], [(n, mub) for n in ns_b])):
        for k, (n, mu) in enumerate(series):
            files = [r["file"] for r in runs if r["kind"] == "sj" and r["N"] == n
                     and r["mu"] == mu]
            rows = gamma_rows(an, files, n, mu, cj_name(sc, n, mu))
            if not rows:
                continue
            label = f"$\\mu$ = {mu_text(mu)}" if panel == "a" else f"N = {n}"
            line = ax.errorbar([r["mean_phi_t"] for r in rows], [r["mean_gamma_J"] for r in rows],
                               yerr=[r["se"] if math.isfinite(r["se"]) else 0 for r in rows],
                               marker=markers[k % len(markers)], capsize=3, label=label)
            if math.isfinite(rows[0]["cj_mean_phi_J"]):
                ax.axvline(rows[0]["cj_mean_phi_J"], color=line[0].get_color(), lw=0.8,
                           linestyle="--")
            all_rows += [dict(panel=panel, **r) for r in rows]
        ax.set_xlabel(r"$\langle\phi_t\rangle$ (over the jammed packings)")
        ax.set_ylabel(r"$\langle\gamma_J\rangle$ (bars: standard error)")
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)
    axes[0].set_title(f"(a) N = {na}; dashed: CJ " + r"$\langle\phi_J\rangle$", fontsize=9)
    axes[1].set_title(f"(b) $\\mu$ = {mu_text(mub)}", fontsize=9)
    save_figure(fig, out_dir, "fig3_gamma_J", all_rows)
    return all_rows


def plot_fig4(sc, an, runs, out_dir):
    n, mus = sc["fig4"]
    fig, axes = plt.subplots(1, len(mus), figsize=(3.8 * len(mus), 3.4),
                             constrained_layout=True, squeeze=False)
    out, fit_rows = [], []
    sj_colours = ["tab:red", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:purple"]
    for ax, mu in zip(axes[0], mus):
        peak = 0.0
        k_sj = 0
        files = [cj_name(sc, n, mu)] + [r["file"] for r in runs if r["kind"] == "sj"
                                        and r["N"] == n and r["mu"] == mu]
        for name in files:
            g = an.group_of(name)
            if not g:
                continue
            gid = g["group"]
            proto = g["protocol"]
            st = protocol_style(proto)
            hist = an.rows("sigma_hat_xy_histogram", gid)
            if not hist:
                continue
            centre = np.array([0.5 * (h["bin_lo"] + h["bin_hi"]) for h in hist])
            density = np.array([h["density"] for h in hist])
            label = st["label"] if proto == "compress" else f"SJ, D = {str(g['phi_t'])[6:]}"
            shown = density > 0
            colour = st["colour"]
            if proto == "shear":
                colour = sj_colours[k_sj % len(sj_colours)]
                k_sj += 1
            line = ax.plot(centre[shown], density[shown], marker=st["marker"],
                           fillstyle=st["fillstyle"], linestyle="none", color=colour,
                           label=label)
            peak = max(peak, float(density.max()))
            f = an.fits(gid)
            x = np.linspace(-0.6, 0.8, 500)
            if proto == "compress" and ("gaussian", "sd") in f and f[("gaussian", "sd")][0] > 0:
                ax.plot(x, gaussian_pdf(x, f[("gaussian", "mean")][0], f[("gaussian", "sd")][0]),
                        "--", color=line[0].get_color(), lw=1)
            if proto == "shear" and ("weibull", "lambda") in f and f[("weibull", "k")][0] > 0:
                frac = f[("weibull", "n")][0] / f[("gaussian", "n")][0]
                ax.plot(x, frac * weibull_pdf(x, f[("weibull", "lambda")][0],
                                              f[("weibull", "k")][0]),
                        "-", color=line[0].get_color(), lw=1)
            out += [dict(N=n, mu=mu, protocol=proto, phi_t=g["phi_t"], bin_lo=h["bin_lo"],
                         bin_hi=h["bin_hi"], count=int(h["count"]), density=h["density"],
                         gaussian_density=h["gaussian_density"],
                         weibull_density=h["weibull_density"]) for h in hist]
            fit_rows.append(dict(N=n, mu=mu, protocol=proto, phi_t=g["phi_t"], file=name, fits=f,
                                 **{f"{a}_{b}": v[0] for (a, b), v in f.items()},
                                 **{f"{a}_{b}_se": v[1] for (a, b), v in f.items()
                                    if v[1] is not None}))
        ax.set_xlabel(SIGMA_HAT)
        ax.set_ylabel(rf"$P$({SIGMA_HAT})")
        ax.set_xlim(-0.6, 0.8)
        # The histograms set the scale; a fit to a handful of values can be far taller.
        ax.set_ylim(0, 1.35 * peak if peak > 0 else 1.0)
        ax.set_title(f"N = {n}, $\\mu$ = {mu_text(mu)} (dashed Gaussian, solid Weibull)",
                     fontsize=8)
        ax.legend(fontsize=6, loc="upper left")
    save_figure(fig, out_dir, "fig4_sigma_hat_xy", out)
    return fit_rows


def fig5_rows(sc, an, runs):
    n, mus = sc["fig5"]
    rows = []
    for mu in mus:
        cj = an.group_of(cj_name(sc, n, mu))
        sjs = [an.group_of(r["file"]) for r in runs
               if r["kind"] == "sj" and r["N"] == n and r["mu"] == mu]
        c = single(an.quantity(cj["group"], "Sigma_hat_xy")) if cj else single(None)
        s = pooled([an.quantity(g["group"], "Sigma_hat_xy") for g in sjs if g])
        rows.append(dict(N=n, mu=mu, cj_n=c["n"], cj_mean=c["mean"], cj_sd=c["sd"],
                         cj_se=c["se"], sj_n=s["n"], sj_mean=s["mean"], sj_sd=s["sd"],
                         sj_se=s["se"]))
    return rows


def plot_fig5(rows, out_dir):
    fig, ax = plt.subplots(figsize=(4.8, 3.6), constrained_layout=True)
    for side, proto in (("sj", "shear"), ("cj", "compress")):
        st = protocol_style(proto)
        pts = [r for r in rows if r[f"{side}_n"] > 0]
        ax.errorbar([r["mu"] for r in pts], [r[f"{side}_mean"] for r in pts],
                    yerr=[r[f"{side}_sd"] if math.isfinite(r[f"{side}_sd"]) else 0 for r in pts],
                    marker=st["marker"], fillstyle=st["fillstyle"], color=st["colour"],
                    capsize=3, label=st["label"])
    for y in (0.13, 0.25):
        ax.axhline(y, color="0.6", lw=0.8, linestyle="--")
    ax.axhline(0, color="0.8", lw=0.8)
    mu_axis(ax, sorted({r["mu"] for r in rows}))
    ax.set_ylabel(rf"$\langle${SIGMA_HAT}$\rangle$ (bars: sd of P)")
    ax.set_title(f"N = {rows[0]['N'] if rows else 0}; dashed: paper's SJ 0.13 and 0.25",
                 fontsize=9)
    ax.legend(fontsize=7)
    save_figure(fig, out_dir, "fig5_sigma_mean", rows)


def run_plot_tool(script, args):
    """Runs validate/<script> in this process (as `script args...` would), saving
    a matplotlib start-up per figure set."""
    module = __import__(script[:-3])
    saved = sys.argv
    sys.argv = [script] + args
    try:
        module.main()
    finally:
        sys.argv = saved


def write_csv(path, rows):
    if not rows:
        return
    columns = []
    for r in rows:
        columns += [k for k in r if k not in columns]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    print("wrote", path)


# ---- protocols A and B, null space --------------------------------------------

def mobility_summary(an, gids):
    """Over the groups gids together: load-bearing contacts, the sliding fraction,
    the mean mobility of the sticking contacts, and the fraction of all contacts
    below mobility 1e-2 (sticking_zero included), from analyze's mobility tables."""
    contacts = sliding = sticking = low = 0
    sticking_sum = 0.0
    for gid in gids:
        m = an.rows("mobility", gid)
        if not m or not m[0]["contacts"] > 0:
            continue
        m = m[0]
        contacts += int(m["contacts"])
        sliding += int(m["sliding"])
        sticking += int(m["sticking"])
        sticking_sum += m["sticking"] * m["sticking_mean"]
        low += m["sticking_zero"] + sum(h["count"] for h in an.rows("mobility_histogram", gid)
                                        if h["bin_hi"] <= 1.0001e-2)
    if contacts == 0:
        return dict(contacts=0, sliding_fraction=math.nan, sticking_mean=math.nan,
                    below_1e2=math.nan)
    return dict(contacts=contacts, sliding_fraction=sliding / contacts,
                sticking_mean=sticking_sum / sticking if sticking else math.nan,
                below_1e2=low / contacts)


def delta_rows(docs, quantity):
    """analyze-style (n, mean, sd) rows of one compare delta over all pairs, per doc."""
    return [dict(n=int(r["n"]), mean=num(r["mean"]), sd=num(r["sd"]))
            for doc in docs for r in doc.get("deltas", [])
            if r["quantity"] == quantity and r["pairs"] == "all"]


def table1_counts(docs):
    out = {}
    for doc in docs:
        for r in doc.get("table1", []):
            out[r["category"]] = out.get(r["category"], 0) + int(r["count"])
    return out


def do_ab(sc, jamode, work_dir, out_dir, json_dir):
    """Table 1 and Figs. 6-9 per (N, mu) of the scale: A on the SJ file of every
    offset listed, B on the CJ file; analyze (A's files form one group), compare
    per file pair, and the existing plot tools. One summary dict per (N, mu)."""
    results = []
    for n, mu, offsets in sc["ab"]:
        cj, b = cj_name(sc, n, mu), b_name(sc, n, mu)
        pairs = [(d, sj_name(sc, n, mu, d), a_name(sc, n, mu, d)) for d in offsets]
        needed = [cj, b] + [f for _, s_, a in pairs for f in (s_, a)]
        missing = [f for f in needed if not os.path.exists(os.path.join(work_dir, f))]
        if missing:
            print(f"A/B at N {n} mu {mu_text(mu)}: missing {', '.join(missing)} (skipped)",
                  file=sys.stderr)
            continue
        tag = f"ab_mu{mu_text(mu)}"
        an_path = os.path.join(json_dir, f"{tag}_analysis.json")
        an = Analysis(jamode_json(jamode, ["analyze"] + needed, work_dir, an_path))
        sa_paths, sa_docs = [], []
        for d, sj, a in pairs:
            path = os.path.join(json_dir, f"{tag}_sj_off{d:g}_A.json")
            sa_docs.append(jamode_json(jamode, ["compare", sj, a], work_dir, path))
            sa_paths.append(path)
        cb_path = os.path.join(json_dir, f"{tag}_cj_B.json")
        cb = jamode_json(jamode, ["compare", cj, b], work_dir, cb_path)
        fig_dir = os.path.join(out_dir, tag)
        make_output_dir(fig_dir)
        if an.groups:
            run_plot_tool("plot_analysis.py", [an_path, fig_dir])
        docs = [(p, f"SJ (D = {d:g}) / A") for p, (d, _, _) in zip(sa_paths, pairs)]
        docs.append((cb_path, "CJ / B"))
        docs = [(p, label) for p, label in docs
                if any(r["count"] > 0 for r in json.load(open(p)).get("table1", []))]
        if docs:
            run_plot_tool("plot_compare.py", [p for p, _ in docs] + [fig_dir] +
                          [x for _, label in docs for x in ("--label", label)])

        def groups(names):
            return [g for g in (an.group_of(f) for f in names) if g]

        def summary(names):
            gs = groups(names)
            return dict(groups=gs, fits=[(g, an.fits(g["group"])) for g in gs],
                        sigma=pooled([an.quantity(g["group"], "Sigma_hat_xy") for g in gs]),
                        mobility=mobility_summary(an, [g["group"] for g in gs]),
                        packings=sum(int(g["packings"]) for g in gs))

        res = dict(N=n, mu=mu, offsets=offsets, sj_A=sa_docs, cj_B=cb, cb_path=cb_path,
                   cj=summary([cj]), B=summary([b]), sj=summary([s_ for _, s_, _ in pairs]),
                   A=summary([a for _, _, a in pairs]))
        results.append(res)
    return results


def do_nullspace(sc, jamode, work_dir, out_dir, json_dir, ab):
    if sc["nullspace"] is None:
        return None
    n, mu = sc["nullspace"]
    cj = cj_name(sc, n, mu)
    if not os.path.exists(os.path.join(work_dir, cj)):
        return None
    ns_path = os.path.join(json_dir, "nullspace.json")
    rows = [r for r in jamode_json(jamode, ["nullspace", cj], work_dir, ns_path)
            if r["status"] in JAMMED]
    sampled = [r for r in rows if r["nullspace_status"] == "sampled"]
    partner = next((r for r in ab if r["N"] == n and r["mu"] == mu), None)
    deltas = {}
    if partner:
        deltas = {p["a_id"]: p["delta_sigma_hat_xy"] for p in partner["cj_B"].get("pairs", [])
                  if isinstance(p.get("delta_sigma_hat_xy"), float)
                  and math.isfinite(p["delta_sigma_hat_xy"])}
    candidates = [r for r in sampled if r["id"] in deltas] or sampled
    if not candidates:
        return dict(rows=rows, sampled=[], chosen=None)
    chosen = min(candidates, key=lambda r: abs(r["dem_sigma_hat_xy"] - 0.12))
    fig_dir = os.path.join(out_dir, "nullspace")
    make_output_dir(fig_dir)
    args = [ns_path, fig_dir, "--id", chosen["id"]]
    if partner and deltas:
        args += ["--compare", partner["cb_path"]]
    run_plot_tool("plot_nullspace.py", args)
    return dict(rows=rows, sampled=sampled, chosen=chosen, delta=deltas.get(chosen["id"]),
                N=n, mu=mu)


# ---- the side-by-side table --------------------------------------------------

def crossover(rows, q="z"):
    """mu where CJ <q> crosses the midpoint of its values at the smallest and
    largest mu (log-linear interpolation); NaN with fewer than 3 positive mu."""
    pts = sorted((r["mu"], r["cj_mean"]) for r in rows if r["quantity"] == q and r["mu"] > 0
                 and r["cj_n"] > 0)
    if len(pts) < 3:
        return math.nan
    mid = 0.5 * (pts[0][1] + pts[-1][1])
    for (m0, y0), (m1, y1) in zip(pts, pts[1:]):
        if (y0 - mid) * (y1 - mid) <= 0 and y0 != y1:
            t = (mid - y0) / (y1 - y0)
            return math.exp(math.log(m0) + t * (math.log(m1) - math.log(m0)))
    return math.nan


def fit_text(f, fit):
    if fit == "weibull":
        if ("weibull", "lambda") not in f:
            return "n/a"
        lam, lse = f[("weibull", "lambda")]
        k, kse = f[("weibull", "k")]
        excl = int(f.get(("weibull", "excluded"), (0, None))[0])
        return (f"λ = {fmt(lam, 3)} ± {fmt(lse, 2)}, k = {fmt(k, 3)} ± {fmt(kse, 2)} "
                f"(n = {int(f[('weibull', 'n')][0])}, {excl} ≤ 0 left out)")
    if ("gaussian", "mean") not in f:
        return "n/a"
    mean, mse = f[("gaussian", "mean")]
    sd, sse = f[("gaussian", "sd")]
    return (f"mean {fmt(mean, 3)} ± {fmt(mse, 2)}, sd {fmt(sd, 3)} ± {fmt(sse, 2)} "
            f"(n = {int(f[('gaussian', 'n')][0])})")


def paper_table(sc, scale_name, f2, f3, f4fits, f5, ab, ns, carried=()):
    lines = []

    def row(fig, quantity, paper, paper_n, jamode, jamode_n):
        lines.append(f"| {fig} | {quantity} | {paper} | {paper_n} | {jamode} | {jamode_n} |")

    n2, mus2 = sc["fig2"]
    by = {(r["mu"], r["quantity"]): r for r in f2}

    def side(mu, q, s):
        r = by.get((mu, q))
        if not r:
            return single(None)
        return dict(n=r[f"{s}_n"], mean=r[f"{s}_mean"], sd=r[f"{s}_sd"], se=r[f"{s}_se"])

    lo, hi = min(mus2), max(mus2)
    counts = f"N = {n2}; seeds 1-{max(sc['ensembles'][(n2, m)][0] for m in mus2)}, n jammed"
    for q, name, small, large in (("z", "<z_J>", "≈ 4", "≈ 3"),
                                  ("phi_J", "<phi_J>", "≈ 0.835", "≈ 0.765 (0.76 in Sec. 4)")):
        for mu, lim, paper in ((lo, "small-mu limit", small), (hi, "large-mu limit", large)):
            row("2", f"{name}, {lim}", paper, "N = 128, > 50 per mu",
                f"mu = {mu_text(mu)}: CJ {pm(side(mu, q, 'cj'))}; SJ {pm(side(mu, q, 'sj'))}",
                counts)
    row("2", "crossover mu_c (CJ <z_J> halfway between its end values)", "≈ 0.1",
        "N = 128", fmt(crossover(f2), 2) + (" (needs ≥ 3 mu > 0)" if len(
            [m for m in mus2 if m > 0]) < 3 else ""), f"N = {n2}, mu {', '.join(map(mu_text, mus2))}")
    for mu in mus2:
        parts = []
        for q, name in (("z", "z"), ("phi_J", "phi")):
            r = by.get((mu, q))
            if r and math.isfinite(r["rel_dev"]):
                se = (f" ± {100 * r['rel_dev_se']:.2f}%" if math.isfinite(r["rel_dev_se"])
                      else "")
                parts.append(f"{name}: {100 * r['rel_dev']:+.2f}%{se}")
        r = by.get((mu, "z"))
        row("2", f"(SJ - CJ)/CJ at mu = {mu_text(mu)}", "< 0.5% (SJ phi slightly lower)",
            "N = 128", "; ".join(parts) or "n/a",
            f"CJ n = {r['cj_n']}, SJ n = {r['sj_n']}"
            + (f" (pooled over D = {r['sj_offsets']})" if r["sj_offsets"] else "")
            if r else "n/a")
    series = {}
    for r in f3:  # panels (a) and (b) share the (N, mu) of both
        rows = series.setdefault((r["N"], r["mu"]), [])
        if all(x["phi_t"] != r["phi_t"] for x in rows):
            rows.append(r)
    for (n, mu), rows in sorted(series.items()):
        pts = "; ".join(f"<phi_t> {r['mean_phi_t']:.4f}: {fmt(r['mean_gamma_J'], 3)} ± "
                        f"{fmt(r['se'], 2)} ({r['n_jammed']} of {r['packings']} jammed)"
                        for r in rows)
        row("3", f"<gamma_J> against phi_t, N = {n}, mu = {mu_text(mu)}",
            "rises as phi falls; range moves to lower phi as mu grows", "N = 32 (a); 16-128 (b)",
            pts, f"N = {n}, offsets D = " + ", ".join(str(r["phi_t"])[6:] for r in rows))
    mub, nsb = sc["fig3b"]
    cjb = [r for r in f2 if r["mu"] == mub and r["quantity"] == "phi_J" and r["N"] == n2]
    row("3", f"CJ <phi_J> where <gamma_J> turns vertical (mu = {mu_text(mub)})",
        "≈ 0.82 (large N)", "N = 64 line", pm(side(mub, "phi_J", "cj")) if cjb else "see Fig. 2",
        f"N = {n2}")
    if len(nsb) < 2:
        row("3", "slope d<gamma_J>/d<phi> grows with N", "yes", "N = 16-128",
            "not measured at this scale", f"N = {nsb[0]} only")
    n4, _ = sc["fig4"]
    paper_weibull = {0.0: "λ ≈ 0.17, k ≈ 3.0", 0.1: "λ ≈ 0.21, k ≈ 3.5", 1.0: "λ ≈ 0.27, k ≈ 3.9"}
    for fr in f4fits:
        if fr["protocol"] == "compress":
            f = fr["fits"]
            row("4", f"CJ P(Sigma_hat_xy), mu = {mu_text(fr['mu'])}: Gaussian",
                "zero mean, sd ≈ 0.1", "N = 64, > 1e3", fit_text(f, "gaussian"), f"N = {n4}")
    for fr in f4fits:
        if fr["protocol"] == "shear":
            f = fr["fits"]
            row("4", f"SJ P(Sigma_hat_xy), mu = {mu_text(fr['mu'])}, D = {str(fr['phi_t'])[6:]}: "
                "Weibull", paper_weibull.get(fr["mu"], "(mu not in the paper's Fig. 4)") +
                "; every Sigma_hat > 0", "N = 64, > 1e3", fit_text(f, "weibull"), f"N = {n4}")
    n5, _ = sc["fig5"]
    for r in f5:
        row("5", f"<Sigma_hat_xy>, mu = {mu_text(r['mu'])}",
            "SJ ≈ 0.13 (mu → 0) rising to ≈ 0.25 (large mu); CJ 0", "N = 128",
            f"SJ {pm(dict(n=r['sj_n'], mean=r['sj_mean'], se=r['sj_se'], sd=r['sj_sd']))}, "
            f"sd {fmt(r['sj_sd'], 3)}; CJ {pm(dict(n=r['cj_n'], mean=r['cj_mean'], se=r['cj_se'], sd=r['cj_sd']))}, "
            f"sd {fmt(r['cj_sd'], 3)}", f"N = {n5}; SJ pooled over D")
    def fits_text(summary, fit):
        return "; ".join((f"D = {str(g['phi_t'])[6:]}: " if g["protocol"] == "shear" else "")
                         + fit_text(f, fit) for g, f in summary["fits"]) or "n/a"

    for res in ab:
        mu, n = res["mu"], res["N"]
        where = f"N = {n}, mu = {mu_text(mu)}"
        ds = ", ".join(f"{d:g}" for d in res["offsets"])
        if mu == 0.1:
            row("6", "P(Sigma_hat_xy) of SJ and of A: Weibull", "λ ≈ 0.27, k ≈ 2.5",
                "N = 16, mu = 0.1", "SJ " + fits_text(res["sj"], "weibull") + "; A (all D) " +
                fits_text(res["A"], "weibull"), where + f", SJ at D = {ds}")
            row("7", "P(Sigma_hat_xy) of CJ and of B: Gaussian", "zero mean, sd Δ ≈ 0.2",
                "N = 16, mu = 0.1", "CJ " + fits_text(res["cj"], "gaussian") + "; B " +
                fits_text(res["B"], "gaussian"), where)
        for label, docs, src, paper_counts in (
                ("A on SJ", res["sj_A"], res["sj"], "8875 / 50 / 0 of 8925 (99.4% / 0.6% / 0)"),
                ("B on CJ", [res["cj_B"]], res["cj"], "1899 / 88 / 0 of 1987 (95.6% / 4.4% / 0)")):
            c = table1_counts(docs)
            total = sum(c.values())
            pct = (" (" + " / ".join(f"{100 * c.get(k, 0) / total:.0f}%" for k in
                                      ("same_network", "different_network", "unjammed")) + ")"
                   if total else "")
            src_text = (f"SJ at D = {ds}: " if label.startswith("A") else "") + \
                f"{src['packings']} source packings, {total} jammed ones rejammed and compared"
            row("Table 1", f"{label}: same / different network / unjammed, mu = {mu_text(mu)}",
                paper_counts if mu == 0.1 else "(not given for mu = 0)",
                "N = 16, mu = 0.1" if mu == 0.1 else "N = 16",
                f"{c.get('same_network', 0)} / {c.get('different_network', 0)} / "
                f"{c.get('unjammed', 0)} of {total}{pct}", f"{where}; {src_text}")
            dr = pooled(delta_rows(docs, "delta_r"))
            dsig = pooled(delta_rows(docs, "delta_sigma_hat_xy"))
            if mu == 0.1:
                paper_ds = "~ 10^-2.5 = 3.2e-3" if label.startswith("A") else "~ 10^-3.5 = 3.2e-4"
                paper_dr = "~ 2e-12"
            else:
                paper_ds = "~ 1e-7" if label.startswith("A") else "(not given)"
                paper_dr = "< 1e-12" if label.startswith("A") else "(not given)"
            row("8", f"{label}: <Delta r>, mu = {mu_text(mu)}", paper_dr, "N = 16", pm(dr, 3),
                f"{where}; pairs compared")
            row("8", f"{label}: <Delta Sigma_hat_xy>, mu = {mu_text(mu)}", paper_ds, "N = 16",
                pm(dsig, 3), f"{where}; pairs compared")
        if mu > 0:
            paper = {"sj": "many near ξ ~ 1, fewer at ~ 1e-3",
                     "A": "essentially no sliding; most ~ 1e-3",
                     "cj": "small fraction sliding; many ~ 1e-3",
                     "B": "like CJ"}
            for k, name in (("sj", "SJ"), ("A", "A"), ("cj", "CJ"), ("B", "B")):
                m = res[k]["mobility"]
                row("9", f"mobility ξ of {name}, mu = {mu_text(mu)}", paper[k], "N = 16, mu = 0.1",
                    f"sliding {fmt(m['sliding_fraction'], 3)}, mean of sticking "
                    f"{fmt(m['sticking_mean'], 3)}, below 1e-2 {fmt(m['below_1e2'], 3)}",
                    f"{where}; {m['contacts']} load-bearing contacts")
    if ns and ns.get("chosen"):
        c = ns["chosen"]
        row("10", "one CJ packing: DEM Sigma_hat_xy; null-space sd; DEM spread (CJ vs B)",
            "DEM ≈ 0.12; null-space width ≫ band 5e-3", "N = 16, mu = 0.1",
            f"packing {c['id']}: DEM {fmt(c['dem_sigma_hat_xy'], 3)}, null-space mean "
            f"{fmt(c['mean_sigma_hat_xy'], 3)}, sd {fmt(c['sd_sigma_hat_xy'], 3)}, DEM at "
            f"percentile {fmt(c['dem_percentile'], 3)}; |Delta Sigma_hat_xy| to B "
            f"{fmt(ns.get('delta'), 3)}",
            f"N = {ns['N']}, mu = {mu_text(ns['mu'])}; dimension {c['dimension']}, "
            f"{int(c['samples'])} samples")
        sds = np.array([r["sd_sigma_hat_xy"] for r in ns["sampled"]])
        dem = np.array([r["dem_sigma_hat_xy"] for r in ns["rows"]])
        q1, med, q3 = np.percentile(sds, [25, 50, 75])
        edges = 10 ** np.arange(-5, 0.01, 0.25)
        counts, _ = np.histogram(sds, bins=edges)
        k = int(np.argmax(counts))
        row("11", "peak of p(sd of the null-space Sigma_hat_xy) over CJ packings", "≈ 1e-2",
            "N = 16, mu = 0.1 (all CJ)",
            f"median {fmt(med, 3)} (quartiles {fmt(q1, 3)} to {fmt(q3, 3)}); modal log bin "
            f"{fmt(edges[k], 2)}-{fmt(edges[k + 1], 2)}",
            f"{len(sds)} of {len(ns['rows'])} jammed CJ packings sampled")
        row("11", "null-space sd against the DEM spread over packings", "comparable",
            "N = 16, mu = 0.1", f"median sd {fmt(med, 3)}; sd of DEM Sigma_hat_xy over packings "
            f"{fmt(float(np.std(dem, ddof=1)) if len(dem) > 1 else math.nan, 3)}",
            f"{len(dem)} packings")
    head = [f"# The paper's numbers beside jamode's (scale {scale_name})", "",
            "jamode: mean ± standard error (n = packings or pairs used); fits: maximum "
            "likelihood with asymptotic standard errors (`jamode analyze`). The paper gives "
            "no error bars; its N and counts are in the fourth column. SJ: phi_t = phi_J^i - D "
            "(the seed's own CJ phi_J minus D); Fig. 2 pools SJ over every D, as the paper "
            "averages phi_alpha over i and alpha.", ""]
    if carried:
        head += ["Carried from an earlier report's analysis (json/analysis.json; their files "
                 "were not in the work folder, or held fewer packings): "
                 + ", ".join(carried) + ".", ""]
    head += ["| Fig. | quantity | paper | paper's N, count | jamode | jamode's N, count |",
            "|---|---|---|---|---|---|"]
    return "\n".join(head + lines) + "\n"


# ---- main ---------------------------------------------------------------------

def timings_rows(runs, work_dir, elapsed, carried=(), previous_timings=None):
    """A row per run from its file's records; a carried file's row is the earlier
    report's, marked so."""
    rows = []
    for r in runs:
        if r["file"] in carried and previous_timings and r["file"] in previous_timings:
            rows.append(dict(previous_timings[r["file"]], this_run_seconds=0.0,
                             analysis="carried from an earlier report"))
            continue
        try:
            rec, note = read_records(os.path.join(work_dir, r["file"])), None
        except OSError:  # a run still writing it (HDF5's file lock), left out above
            rec, note = [], "left out: being written"
        walls = [w for _, w, _ in rec if math.isfinite(w)]
        st = {}
        for s, _, _ in rec:
            st[s] = st.get(s, 0) + 1
        rows.append(dict(file=r["file"], kind=r["kind"], N=r["N"], mu=r["mu"],
                         offset="" if r["offset"] is None else r["offset"], count=r["count"],
                         packings="" if note else len(rec),
                         statuses=" ".join(f"{k}:{v}" for k, v in sorted(st.items())),
                         wall_per_packing=float(np.mean(walls)) if walls else math.nan,
                         wall_sum=float(np.sum(walls)) if walls else math.nan,
                         this_run_seconds=elapsed.get(r["file"], 0.0),
                         analysis=note or ("this run" if rec else "")))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jamode")
    ap.add_argument("work_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--scale", choices=list(SCALES), default="quick")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--report-only", action="store_true",
                    help="analyse the ensembles already in WORK_DIR; run nothing")
    ap.add_argument("--no-carry", action="store_true",
                    help="use only WORK_DIR's files, not the analysis an earlier report "
                         "left in OUT_DIR")
    args = ap.parse_args()
    if args.jobs < 1:
        raise InputError(f"--jobs must be >= 1 (got {args.jobs})")
    jamode = os.path.abspath(args.jamode)
    work_dir, out_dir = os.path.abspath(args.work_dir), os.path.abspath(args.out_dir)
    os.makedirs(work_dir, exist_ok=True)
    make_output_dir(out_dir)
    json_dir = os.path.join(out_dir, "json")
    make_output_dir(json_dir)
    previous, previous_timings = (None, {}) if args.no_carry else read_previous(out_dir)
    sc = SCALES[args.scale]
    runs = plan(sc)
    if not args.no_carry:
        restore_partials(runs, work_dir, out_dir)
    elapsed = {}
    start = time.monotonic()
    if not args.report_only:
        done_elsewhere = complete_elsewhere(runs, work_dir, previous, sc)
        for name in sorted(done_elsewhere):
            print(f"{name}: complete in the earlier report's analysis; not run again "
                  "(--no-carry runs it)")
        estimate(runs, work_dir, args.jobs, done_elsewhere, previous_timings)
        for r in runs:
            if r["file"] in done_elsewhere:
                continue
            t0 = time.monotonic()
            execute(r, sc, jamode, work_dir, args.jobs)
            elapsed[r["file"]] = time.monotonic() - t0
            print(f"  {r['file']}: {elapsed[r['file']]:.0f} s", flush=True)
    run_seconds = time.monotonic() - start

    present = []
    for r in runs:
        path = os.path.join(work_dir, r["file"])
        if r["kind"] not in ("cj", "sj") or not os.path.exists(path):
            continue
        try:
            finished = len(read_records(path))
        except OSError as e:  # a run still writing it (HDF5's file lock)
            print(f"{r['file']}: cannot be read now ({e}); left out", file=sys.stderr)
            continue
        if finished:  # a run that has only begun holds no packing yet
            present.append(r["file"])
    doc = (jamode_json(jamode, ["analyze"] + present, work_dir) if present
           else {t: [] for t in GROUP_TABLES})
    wanted = {r["file"] for r in runs if r["kind"] in ("cj", "sj")}
    if args.no_carry:
        carried = []
    else:
        doc, carried = carry_over(doc, previous, wanted)
    for name in carried:
        print(f"{name}: the earlier report's analysis is used (the file is absent or "
              "holds fewer packings)", file=sys.stderr)
    if not doc["groups"]:
        raise RuntimeError(f"no CJ or SJ ensembles in {work_dir}")
    with open(os.path.join(json_dir, "analysis.json"), "w") as f:
        json.dump(nan_to_null(doc), f, indent=1)
    an = Analysis(doc)
    f2 = fig2_rows(sc, an, runs)
    write_csv(os.path.join(out_dir, "fig2_isostatic_margin.csv"), isostatic_rows(sc, an, runs))
    write_csv(os.path.join(out_dir, PAIRED_CSV), paired_rows(sc, runs, work_dir, out_dir))
    plot_fig2(f2, out_dir)
    f3 = plot_fig3(sc, an, runs, out_dir)
    f4 = plot_fig4(sc, an, runs, out_dir)
    write_csv(os.path.join(out_dir, "fig4_fits.csv"),
              [{k: v for k, v in r.items() if k != "fits"} for r in f4])
    f5 = fig5_rows(sc, an, runs)
    plot_fig5(f5, out_dir)
    ab = do_ab(sc, jamode, work_dir, out_dir, json_dir)
    ns = do_nullspace(sc, jamode, work_dir, out_dir, json_dir, ab)
    table = paper_table(sc, args.scale, f2, f3, f4, f5, ab, ns, carried)
    with open(os.path.join(out_dir, "paper_vs_jamode.md"), "w") as f:
        f.write(table)
    print("wrote", os.path.join(out_dir, "paper_vs_jamode.md"))
    write_csv(os.path.join(out_dir, "timings.csv"),
              timings_rows(runs, work_dir, elapsed, carried, previous_timings))
    save_partials(runs, work_dir, out_dir)
    total = time.monotonic() - start
    print(f"wall time: {run_seconds:.0f} s running ensembles, {total - run_seconds:.0f} s "
          f"analysing and drawing, {total:.0f} s in all")
    print(table)


if __name__ == "__main__":
    run_main(main)
