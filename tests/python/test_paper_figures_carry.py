#!/usr/bin/python3
"""Unit tests of validate/paper_figures.py's carry-forward of an earlier report:
which groups of an earlier analysis replace the present ones, how they are
renumbered, and which ensembles a run need not make again. Synthetic analyses;
no jamode run.

Usage: /usr/bin/python3 tests/python/test_paper_figures_carry.py [-v]
"""
import os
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


class CompleteElsewhere(unittest.TestCase):
    def setUp(self):
        self.sc = pf.SCALES["fire128"]
        self.runs = pf.plan(self.sc)
        self.cj = pf.cj_name(self.sc, 128, 0.1)
        self.sj = pf.sj_name(self.sc, 128, 0.1, 0.005)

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


if __name__ == "__main__":
    unittest.main()
