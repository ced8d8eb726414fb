#!/usr/bin/python3
"""Which contacts a rejamming protocol changes (protocols A and B against their sources).

Usage: /usr/bin/python3 validate/network_changes.py SOURCE.h5 REJAMMED.h5 [--resolution R] [--pairs]

Pairs each packing of REJAMMED (a `jamode --protocol A|B` file) with its
source in SOURCE by the `source_id` attribute, over the pairs whose rejammed
packing is jammed. For each, the contact networks are the contacts among
non-rattlers carrying f_n > R <f_n> (R = 1e-4, as `jamode compare`). Prints
the contacts lost (in the source, not in the rejammed packing) and gained,
with what they carried in the packing they were in: f_n / <f_n>, whether
the contact was sliding (on its Coulomb cone) and its mobility
Kt |xi| / (mu f_n); how often |Sigma_hat_xy| grew; and the recorded Delta r
against the rms stretch of the source's contacts, sqrt(<xi^2>): the
displacement that rebuilding zeroed stretches takes. With --pairs, one line
per pair. Bad or missing input: a message and exit code 2.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamode_plot import InputError, run_main  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402


def text(v):
    return v.decode() if isinstance(v, bytes) else v


def load(path, resolution):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: cannot open as HDF5 ({e})")
    with f:
        if text(f.attrs.get("format", "")) != "jamode" or "packings" not in f:
            raise InputError(f"{path}: not a jamode packing file")
        out = {}
        for key, g in f["packings"].items():
            a = {k: text(v) for k, v in g.attrs.items()}
            try:
                pairs = g["contacts/pairs"][()]
                fn = g["contacts/fn"][()]
                sliding = g["contacts/sliding"][()]
                mobility = g["contacts/mobility"][()]
                rattler = g["rattler"][()]
            except KeyError as e:
                raise InputError(f"{path}: packing {key} lacks a dataset ({e})")
            mean_fn = float(a.get("mean_fn", 0.0))
            xi = g["contacts/xi"][()] if "contacts/xi" in g else np.zeros(0)
            rms_xi = float(np.sqrt(np.mean(xi * xi))) if len(xi) else float("nan")
            network = {}
            for (i, j), f_n, s, m in zip(pairs, fn, sliding, mobility):
                if mean_fn > 0 and not rattler[i] and not rattler[j] and f_n > resolution * mean_fn:
                    network[(int(i), int(j))] = (float(f_n) / mean_fn, int(s), float(m))
            out[key] = dict(attrs=a, network=network, rms_xi=rms_xi)
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source")
    ap.add_argument("rejammed")
    ap.add_argument("--resolution", type=float, default=1e-4)
    ap.add_argument("--pairs", action="store_true")
    args = ap.parse_args()
    if not args.resolution >= 0:
        raise InputError("--resolution must be >= 0")
    sources = load(args.source, args.resolution)
    rejammed = load(args.rejammed, args.resolution)
    compared = same = grew = 0
    lost, gained, all_source, all_rejammed = [], [], [], []
    ratios = []
    for key, b in sorted(rejammed.items()):
        src = b["attrs"].get("source_id")
        a = sources.get(src)
        if a is None or not str(b["attrs"].get("status", "")).startswith("jammed"):
            continue
        compared += 1
        na, nb = a["network"], b["network"]
        my_lost = [na[c] for c in na if c not in nb]
        my_gained = [nb[c] for c in nb if c not in na]
        same += not my_lost and not my_gained
        lost += my_lost
        gained += my_gained
        all_source += list(na.values())
        all_rejammed += list(nb.values())
        s_a, s_b = float(a["attrs"]["sigma_hat_xy"]), float(b["attrs"]["sigma_hat_xy"])
        grew += abs(s_b) > abs(s_a)
        dr = float(b["attrs"].get("delta_r", np.nan))
        if np.isfinite(dr) and a["rms_xi"] > 0:
            ratios.append((dr, a["rms_xi"]))
        if args.pairs:
            print(f"{key} (source {src}): contacts {len(na)} -> {len(nb)}; lost f_n/<f_n> "
                  f"[{' '.join(f'{c[0]:.2g}' for c in sorted(my_lost))}] gained "
                  f"[{' '.join(f'{c[0]:.2g}' for c in sorted(my_gained))}]; Sigma_hat_xy "
                  f"{s_a:.4f} -> {s_b:.4f}; delta_gamma/delta_phi "
                  f"{float(b['attrs'].get('delta_gamma', b['attrs'].get('delta_phi', np.nan))):.3g}")
    if compared == 0:
        raise InputError(f"{args.rejammed}: no jammed packing with a source in {args.source}")

    def describe(contacts):
        if not contacts:
            return "none"
        f = np.array([c[0] for c in contacts])
        s = np.array([c[1] for c in contacts])
        m = np.array([c[2] for c in contacts])
        return (f"{len(contacts)}: f_n/<f_n> median {np.median(f):.3g} (min {f.min():.3g}, max "
                f"{f.max():.3g}); sliding {int(s.sum())} ({s.mean():.0%}); mobility median "
                f"{np.median(m):.3g}, {np.mean(m > 0.999):.0%} at >= 0.999")

    print(f"{args.rejammed} against {args.source}: {compared} jammed pairs, same network "
          f"{same} ({same / compared:.0%}), networks over f_n > {args.resolution:g} <f_n>")
    print(f"  contacts lost   {describe(lost)}")
    print(f"  contacts gained {describe(gained)}")
    print(f"  every source contact {describe(all_source)}")
    print(f"  every rejammed contact {describe(all_rejammed)}")
    print(f"  |Sigma_hat_xy| grew in {grew} of {compared} pairs ({grew / compared:.0%})")
    if ratios:
        dr = np.array([r[0] for r in ratios])
        xi = np.array([r[1] for r in ratios])
        q = dr / xi
        print(f"  Delta r median {np.median(dr):.3g} (min {dr.min():.3g}, max {dr.max():.3g}); "
              f"{int(np.sum(dr < 1e-10))} pairs below 1e-10; source rms xi median "
              f"{np.median(xi):.3g}; Delta r / rms xi median {np.median(q):.3g} "
              f"(min {q.min():.3g}, max {q.max():.3g})")


if __name__ == "__main__":
    run_main(main)
