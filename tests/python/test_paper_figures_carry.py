#!/usr/bin/python3
"""Unit tests of validate/paper_figures.py's carry-forward of an earlier report:
which groups of an earlier analysis replace the present ones, how they are
renumbered, which ensembles a run need not make again, and how an unfinished
ensemble's file is kept in OUT_DIR and restored on another machine. Synthetic
analyses and files; no jamode run.

Usage: /usr/bin/python3 tests/python/test_paper_figures_carry.py [-v]
"""
import os
import statistics
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "validate"))
import paper_figures as pf  # noqa: E402


def analysis(groups):
    """An analyze-shaped document: groups given as (id, files, packings, mean z)."""
    doc = {t: [] for t in pf.GROUP_TABLES}
    doc["notes"] = {"groups": ["a note"]}
    for gid, files, packings, z in groups:
        doc["groups"].append(dict(group=gid, protocol="compress", N=16, mu=0.1, phi_t="-",
                                  packings=packings, included=packings, files=files))
        doc["quantities"].append(dict(group=gid, quantity="z", n=packings, mean=z, sd=0.1,
                                      se=0.1, min=z, max=z))
        doc["status_counts"].append(dict(group=gid, status="jammed_certified",
                                         count=packings))
    return doc


def z_of(doc, name):
    g = pf.Analysis(doc).group_of(name)
    return pf.Analysis(doc).quantity(g["group"], "z")["mean"]


class CarryOver(unittest.TestCase):
    def test_no_earlier_report_changes_nothing(self):
        now = analysis([(1, "a.h5", 5, 3.5)])
        merged, carried = pf.carry_over(now, None, {"a.h5"})
        self.assertIs(merged, now)
        self.assertEqual(carried, [])

    def test_absent_file_is_carried_and_renumbered(self):
        now = analysis([(1, "a.h5", 5, 3.5)])
        earlier = analysis([(1, "a.h5", 5, 3.0), (2, "b.h5", 7, 3.7)])
        merged, carried = pf.carry_over(now, earlier, {"a.h5", "b.h5"})
        self.assertEqual(carried, ["b.h5"])
        self.assertEqual(z_of(merged, "a.h5"), 3.5)  # the present one stays
        self.assertEqual(z_of(merged, "b.h5"), 3.7)
        ids = [g["group"] for g in merged["groups"]]
        self.assertEqual(len(ids), len(set(ids)))
        b = pf.Analysis(merged).group_of("b.h5")["group"]
        self.assertEqual(pf.Analysis(merged).statuses(b), {"jammed_certified": 7})
        self.assertIn("carried", merged["notes"])
        self.assertIn("groups", merged["notes"])  # analyze's own notes are kept

    def test_fewer_packings_now_is_replaced(self):
        now = analysis([(1, "a.h5", 3, 3.5), (2, "b.h5", 4, 3.6)])
        earlier = analysis([(1, "a.h5", 10, 3.1)])
        merged, carried = pf.carry_over(now, earlier, {"a.h5", "b.h5"})
        self.assertEqual(carried, ["a.h5"])
        self.assertEqual(z_of(merged, "a.h5"), 3.1)
        self.assertEqual(z_of(merged, "b.h5"), 3.6)
        self.assertEqual(sum(1 for g in merged["groups"] if g["files"] == "a.h5"), 1)
        self.assertEqual(sum(1 for r in merged["quantities"]
                             if r["group"] == pf.Analysis(merged).group_of("a.h5")["group"]), 1)

    def test_as_many_packings_now_wins(self):
        now = analysis([(1, "a.h5", 10, 3.5)])
        earlier = analysis([(1, "a.h5", 10, 3.1)])
        merged, carried = pf.carry_over(now, earlier, {"a.h5"})
        self.assertEqual(carried, [])
        self.assertEqual(z_of(merged, "a.h5"), 3.5)

    def test_files_of_another_scale_are_not_carried(self):
        now = analysis([(1, "a.h5", 5, 3.5)])
        earlier = analysis([(1, "other.h5", 50, 3.0)])
        merged, carried = pf.carry_over(now, earlier, {"a.h5"})
        self.assertEqual(carried, [])
        self.assertIsNone(pf.Analysis(merged).group_of("other.h5"))

    def test_regrouped_files_are_not_carried(self):
        now = analysis([(1, "a.h5 b.h5", 5, 3.5)])
        earlier = analysis([(1, "a.h5", 50, 3.0)])
        merged, carried = pf.carry_over(now, earlier, {"a.h5", "b.h5"})
        self.assertEqual(carried, [])

    def test_merged_analysis_survives_a_json_round_trip(self):
        now = analysis([(1, "a.h5", 5, float("nan"))])
        earlier = analysis([(1, "b.h5", 7, 3.7)])
        merged, _ = pf.carry_over(now, earlier, {"a.h5", "b.h5"})
        with tempfile.TemporaryDirectory() as d:
            os.makedirs(os.path.join(d, "json"))
            with open(os.path.join(d, "json", "analysis.json"), "w") as f:
                pf.json.dump(pf.nan_to_null(merged), f, allow_nan=False)
            back, timings = pf.read_previous(d)
        self.assertEqual(timings, {})
        self.assertEqual(z_of(back, "b.h5"), 3.7)
        self.assertNotEqual(z_of(back, "a.h5"), z_of(back, "a.h5"))  # NaN again


class Fire128(unittest.TestCase):
    """The fire128 scale's plan, and a CJ and an SJ file of it."""
    cj_at = (128, 0.1)
    sj_at = (128, 0.1, 0.005)

    def setUp(self):
        self.sc = pf.SCALES["fire128"]
        self.runs = pf.plan(self.sc)
        self.cj = pf.cj_name(self.sc, *self.cj_at)
        self.sj = pf.sj_name(self.sc, *self.sj_at)


class CompleteElsewhere(Fire128):

    def test_complete_absent_files_are_skipped(self):
        earlier = analysis([(1, self.cj, 50, 3.6), (2, self.sj, 49, 3.5)])
        with tempfile.TemporaryDirectory() as work:
            skip = pf.complete_elsewhere(self.runs, work, earlier, self.sc)
            self.assertEqual(skip, {self.cj})  # the SJ one lacks a packing
            open(os.path.join(work, self.cj), "w").close()
            self.assertEqual(pf.complete_elsewhere(self.runs, work, earlier, self.sc), set())

    def test_sources_of_a_b_and_null_space_are_not_skipped(self):
        sc = pf.SCALES["quick"]
        runs = pf.plan(sc)
        cj = pf.cj_name(sc, 16, 0.1)
        sj = pf.sj_name(sc, 16, 1.0, 0.002)  # no A at mu = 1 in the quick scale
        earlier = analysis([(1, cj, 3, 3.6), (2, sj, 2, 3.5)])
        with tempfile.TemporaryDirectory() as work:
            self.assertEqual(pf.complete_elsewhere(runs, work, earlier, sc), {sj})

    def test_no_earlier_report_skips_nothing(self):
        with tempfile.TemporaryDirectory() as work:
            self.assertEqual(pf.complete_elsewhere(self.runs, work, None, self.sc), set())


class Fire64(unittest.TestCase):
    def test_plan_is_figs_3a_4_5_at_the_papers_n_and_counts(self):
        sc = pf.SCALES["fire64"]
        runs = pf.plan(sc)
        mus, offsets = (0.0, 0.1, 1.0), (0.0025, 0.005, 0.01, 0.02, 0.04)
        self.assertEqual([(r["kind"], r["N"], r["mu"], r["offset"], r["count"]) for r in runs],
                         [("cj", 32, mu, None, 50) for mu in mus]
                         + [("cj", 64, mu, None, 1000) for mu in mus]
                         + [("sj", 32, mu, d, 50) for mu in mus for d in offsets]
                         + [("sj", 64, mu, 0.005, 1000) for mu in mus])
        self.assertTrue(all(r["fire"] for r in runs))
        self.assertEqual((sc["fig3a"], sc["fig4"], sc["fig5"]),
                         ((32, list(mus)), (64, list(mus)), (64, list(mus))))

    def test_files_are_fire128s_at_n_64(self):
        big, small = pf.SCALES["fire64"], pf.SCALES["fire128"]
        self.assertEqual(pf.cj_name(big, 64, 0.1), pf.cj_name(small, 64, 0.1))
        self.assertEqual(pf.sj_name(big, 64, 0.1, 0.005), pf.sj_name(small, 64, 0.1, 0.005))
        self.assertEqual(pf.cj_name(big, 64, 0.0), "fire_cj64_mu0_strict.h5")


class EstimateFromEarlierTimings(unittest.TestCase):
    def test_own_then_nearest_smaller_mu_then_table(self):
        sc = pf.SCALES["fire128"]
        runs = pf.plan(sc)
        cj = {r["mu"]: r for r in runs if r["kind"] == "cj" and r["N"] == 128}
        prior = {cj[3.0]["file"]: dict(file=cj[3.0]["file"], kind="cj", N="128", mu="3.0",
                                       wall_per_packing="200.0"),
                 cj[1.0]["file"]: dict(file=cj[1.0]["file"], kind="cj", N="128", mu="1.0",
                                       wall_per_packing="nan")}
        with tempfile.TemporaryDirectory() as work:
            sec, source = pf.per_packing_seconds(cj[3.0], work, runs, prior)
            self.assertEqual((sec, source), (200.0, "the earlier report's timings.csv"))
            sec, source = pf.per_packing_seconds(cj[10.0], work, runs, prior)
            self.assertEqual((sec, source), (200.0, "the earlier report's at mu = 3"))
            sec, source = pf.per_packing_seconds(cj[0.1], work, runs, prior)
            self.assertEqual(source, "built-in table")  # no smaller mu with a time


class IsostaticMargin(unittest.TestCase):
    def test_margin_counts_a_sliding_contact_as_one_constraint(self):
        sc = pf.SCALES["fire128"]
        runs = pf.plan(sc)
        cj = pf.cj_name(sc, 128, 0.1)
        sj = [pf.sj_name(sc, 128, 0.1, d) for d in (0.005, 0.01)]
        doc = analysis([(1, cj, 10, 3.6), (2, sj[0], 10, 3.5), (3, sj[1], 10, 3.5),
                        (4, pf.cj_name(sc, 128, 0.0), 10, 4.0)])
        for gid, contacts, sliding in ((1, 1000, 40), (2, 900, 90), (3, 100, 10),
                                       (4, 1000, 0)):
            doc["mobility"].append(dict(group=gid, contacts=contacts, sliding=sliding))
        rows = {(r["mu"], r["protocol"]): r for r in pf.isostatic_rows(sc, pf.Analysis(doc),
                                                                       runs)}
        self.assertEqual(set(rows), {(0.1, "cj"), (0.1, "sj")})  # mu = 0 has no cone
        c, s = rows[(0.1, "cj")], rows[(0.1, "sj")]
        self.assertAlmostEqual(c["n_m"], 0.04 * 3.6 / 2)
        self.assertAlmostEqual(c["margin"], 3.6 - 3 - 0.04 * 3.6 / 2)
        self.assertEqual((s["n"], s["contacts"], s["sliding"]), (20, 1000, 100))  # pooled
        self.assertAlmostEqual(s["margin"], 3.5 - 3 - 0.1 * 3.5 / 2)
        self.assertGreater(s["margin_se"], s["z_se"] * (1 - 0.05))


def fake_ensemble(path, n):
    """A file shaped like jamode's as far as the script reads it: n packings."""
    import h5py
    with h5py.File(path, "w") as f:
        g = f.create_group("packings")
        for i in range(1, n + 1):
            p = g.create_group(f"{i:06d}")
            p.attrs["status"] = "jammed_certified"
            p.attrs["wall_seconds"] = 1.0
            p.attrs["protocol"] = "compress"


class PartialFiles(Fire128):
    cj_at = (128, 1.0)  # 50 seeds (mu = 3 and 10 have 60)
    sj_at = (128, 1.0, 0.005)

    def setUp(self):
        super().setUp()
        self.tmp = tempfile.TemporaryDirectory()
        self.work = os.path.join(self.tmp.name, "work")
        self.out = os.path.join(self.tmp.name, "out")
        os.makedirs(self.work)
        os.makedirs(self.out)

    def tearDown(self):
        self.tmp.cleanup()

    def count(self, name):
        return len(pf.read_records(os.path.join(self.work, name)))

    def test_unfinished_file_round_trips_to_a_fresh_work_dir(self):
        fake_ensemble(os.path.join(self.work, self.cj), 16)
        fake_ensemble(os.path.join(self.work, self.sj), 50)  # complete: not kept
        kept, dropped = pf.save_partials(self.runs, self.work, self.out)
        self.assertEqual((kept, dropped), ([self.cj], []))
        self.assertTrue(os.path.exists(pf.partial_path(self.out, self.cj)))
        self.assertFalse(os.path.exists(pf.partial_path(self.out, self.sj)))
        fresh = os.path.join(self.tmp.name, "fresh")
        os.makedirs(fresh)
        self.assertEqual(pf.restore_partials(self.runs, fresh, self.out), [self.cj])
        with open(os.path.join(self.work, self.cj), "rb") as a, \
                open(os.path.join(fresh, self.cj), "rb") as b:
            self.assertEqual(a.read(), b.read())
        # a file already in WORK_DIR is never replaced
        self.assertEqual(pf.restore_partials(self.runs, fresh, self.out), [])

    def test_kept_copy_is_dropped_when_complete_and_never_shrinks(self):
        path = os.path.join(self.work, self.cj)
        fake_ensemble(path, 20)
        pf.save_partials(self.runs, self.work, self.out)
        fake_ensemble(path, 10)  # fewer than the kept copy: the copy stays
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([], []))
        fresh = os.path.join(self.tmp.name, "fresh")
        os.makedirs(fresh)
        pf.restore_partials(self.runs, fresh, self.out)
        self.assertEqual(len(pf.read_records(os.path.join(fresh, self.cj))), 20)
        fake_ensemble(path, 50)
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([], [self.cj]))
        self.assertFalse(os.path.exists(os.path.join(self.out, pf.PARTIAL_DIR)))

    def checkpoint(self, pid, blob):
        folder = os.path.join(self.work, self.cj + pf.CHECKPOINTS)
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, pid + ".ckpt"), "wb") as f:
            f.write(blob)

    def test_checkpoints_of_packings_in_progress_travel_with_the_file(self):
        fake_ensemble(os.path.join(self.work, self.cj), 16)
        self.checkpoint("000017", b"seventeen")
        self.checkpoint("000003", b"stale: its packing is in the file")
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([self.cj], []))
        self.assertEqual(sorted(pf.kept_checkpoints(self.out, self.cj)), ["000017"])
        fresh = os.path.join(self.tmp.name, "fresh")
        os.makedirs(fresh)
        self.assertEqual(pf.restore_partials(self.runs, fresh, self.out), [self.cj])
        folder = os.path.join(fresh, self.cj + pf.CHECKPOINTS)
        self.assertEqual(os.listdir(folder), ["000017.ckpt"])
        with open(os.path.join(folder, "000017.ckpt"), "rb") as f:
            self.assertEqual(f.read(), b"seventeen")
        # As many packings and later checkpoints: the checkpoints are replaced.
        self.checkpoint("000017", b"seventeen, further on")
        self.checkpoint("000018", b"eighteen")
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([self.cj], []))
        self.assertEqual(sorted(pf.kept_checkpoints(self.out, self.cj)), ["000017", "000018"])
        # Complete: the copy goes with its checkpoints.
        fake_ensemble(os.path.join(self.work, self.cj), 50)
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([], [self.cj]))
        self.assertFalse(os.path.exists(os.path.join(self.out, pf.PARTIAL_DIR)))

    def test_a_file_of_no_packings_is_kept_when_it_has_checkpoints(self):
        fake_ensemble(os.path.join(self.work, self.cj), 0)
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([], []))
        self.checkpoint("000001", b"one")
        self.assertEqual(pf.save_partials(self.runs, self.work, self.out), ([self.cj], []))
        self.assertEqual(sorted(pf.kept_checkpoints(self.out, self.cj)), ["000001"])


def ensemble_with(path, rows):
    """A jamode-shaped file with the attributes read_ensemble reads:
    rows of (seed, status, z, phi_J)."""
    import h5py
    with h5py.File(path, "w") as f:
        g = f.create_group("packings")
        for seed, status, z, phi in rows:
            a = g.create_group(f"{seed:06d}").attrs
            a.update(dict(seed=seed, status=status, z=z, phi_J=phi, sigma_hat_xy=0.1,
                          wall_seconds=1.0, protocol="x"))


class PairedBySeed(unittest.TestCase):
    def test_paired_difference_and_selection_then_carried(self):
        sc = pf.SCALES["fire128"]
        runs = pf.plan(sc)
        cj = pf.cj_name(sc, 128, 0.1)
        sj = pf.sj_name(sc, 128, 0.1, 0.005)
        with tempfile.TemporaryDirectory() as tmp:
            work, out = os.path.join(tmp, "w"), os.path.join(tmp, "o")
            os.makedirs(work)
            os.makedirs(out)
            ensemble_with(os.path.join(work, cj), [(1, "jammed_certified", 3.6, 0.81),
                                                   (2, "jammed_certified", 3.7, 0.82),
                                                   (3, "jammed_certified", 3.5, 0.80),
                                                   (4, "jammed_certified", 3.4, 0.79)])
            ensemble_with(os.path.join(work, sj), [(1, "jammed_certified", 3.5, 0.80),
                                                   (2, "jammed_certified", 3.7, 0.815),
                                                   (3, "unjammed", 3.0, 0.79),
                                                   (4, "jammed_certified", 3.3, 0.785)])
            rows = [r for r in pf.paired_rows(sc, runs, work, out) if r["file"] == sj]
            z = {r["quantity"]: r for r in rows}["z"]
            self.assertEqual(z["n_pairs"], 3)  # seed 3 did not jam in shear
            self.assertAlmostEqual(z["paired_diff"], (-0.1 + 0.0 - 0.1) / 3)
            self.assertAlmostEqual(z["cj_same_seeds_mean"], (3.6 + 3.7 + 3.4) / 3)
            self.assertAlmostEqual(z["selection"], (3.6 + 3.7 + 3.4) / 3 - 3.55)
            self.assertAlmostEqual(z["pooled_diff"], (3.5 + 3.7 + 3.3) / 3 - 3.55)
            self.assertAlmostEqual(z["pooled_diff"], z["paired_diff"] + z["selection"])
            self.assertAlmostEqual(z["r_seed"], statistics.correlation([3.6, 3.7, 3.4],
                                                                       [3.5, 3.7, 3.3]))
            self.assertEqual(z["source"], "this report")
            pf.write_csv(os.path.join(out, pf.PAIRED_CSV), rows)
            os.remove(os.path.join(work, sj))  # a fresh machine: the earlier row is kept
            again = [r for r in pf.paired_rows(sc, runs, work, out) if r["file"] == sj]
            self.assertEqual([r["source"] for r in again], ["carried", "carried"])
            self.assertEqual(float({r["quantity"]: r for r in again}["z"]["paired_diff"]),
                             z["paired_diff"])

    def test_every_sj_file_is_paired_not_only_fig2s_n(self):
        # fire64: Fig. 3's series of offsets at N = 32 is paired too.
        sc = pf.SCALES["fire64"]
        runs = pf.plan(sc)
        small = [r for r in runs if r["kind"] == "sj" and r["N"] != sc["fig2"][0]]
        self.assertTrue(small)
        r = small[0]
        with tempfile.TemporaryDirectory() as tmp:
            work, out = os.path.join(tmp, "w"), os.path.join(tmp, "o")
            os.makedirs(work)
            os.makedirs(out)
            seeds = [(1, 3.6), (2, 3.7), (3, 3.5)]
            ensemble_with(os.path.join(work, pf.cj_name(sc, r["N"], r["mu"])),
                          [(k, "jammed_certified", z, 0.8) for k, z in seeds])
            ensemble_with(os.path.join(work, r["file"]),
                          [(k, "jammed_certified", z - 0.05, 0.79) for k, z in seeds])
            rows = [x for x in pf.paired_rows(sc, runs, work, out) if x["file"] == r["file"]]
            z = {x["quantity"]: x for x in rows}["z"]
            self.assertEqual(z["N"], r["N"])
            self.assertAlmostEqual(z["paired_diff"], -0.05)
            self.assertAlmostEqual(z["r_seed"], 1.0)


if __name__ == "__main__":
    unittest.main()
