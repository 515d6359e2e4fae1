#!/usr/bin/python3
"""The sweep tool on a small sweep (a few lock-step cases of 2 s): every case is recorded, an
interrupted sweep resumes without running the cases already done, the same sweep file gives the
same cases.csv, a case that fails is recorded and does not stop the sweep, and a bad sweep file
is refused naming the key."""
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

SWEEP = """
[sweep]
name = "itest"
experiment = "backstepping_table5"
duration_s = 2
figures = ["tracking.steady_rms_error_m", "command.steady_max_abs_ma", "command.max_abs_ma"]
set = ["experiment.steady_from_s=1.0"]
diverged_if = {{ "tracking.steady_rms_error_m" = 1.0e-3 }}
group_by = ["plant.load_mass_kg"]

[[vary]]
key = "experiment.seed"
range = {{ from = 1, to = 2 }}

[[vary]]
key = "plant.load_mass_kg"
factors = [{factors}]
"""


class Sweep(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="hil_sweep_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def write(self, text, name="s.toml"):
        p = os.path.join(self.tmp, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    def sweep(self, path, out, *extra):
        return subprocess.run([rig.PY, os.path.join(rig.ROOT, "scripts", "sweep.py"), path,
                               "--out", out, "--no-plots", *extra],
                              capture_output=True, text=True, timeout=300)

    def rows(self, out):
        with open(os.path.join(out, "cases.csv")) as f:
            return list(csv.DictReader(f))

    def test_resume_and_determinism(self):
        path = self.write(SWEEP.format(factors="0.5, 1.0"))
        out = os.path.join(self.tmp, "a")
        r = self.sweep(path, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("4 cases run", r.stdout)
        rows = self.rows(out)
        self.assertEqual([x["case"] for x in rows], ["0", "1", "2", "3"])
        self.assertEqual([x["status"] for x in rows], ["ok"] * 4)
        self.assertEqual(rows[1]["plant.load_mass_kg (x nominal)"], "1")
        for x in rows:  # backstepping tracked in every case: measured 0.0017-0.0075 mm (2 s)
            self.assertLess(float(x["tracking.steady_rms_error_m"]), 0.02e-3)
        with open(os.path.join(out, "cases.csv")) as f:
            first = f.read()
        report = open(os.path.join(out, "report.md")).read()
        self.assertIn("plant.load_mass_kg (x nominal) = 0.5", report)
        # Run again: nothing left to do.
        r = self.sweep(path, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("0 cases run", r.stdout)
        # An interrupted sweep: one case never finished (no case.json); only it runs again.
        os.unlink(os.path.join(out, "cases", "0002", "case.json"))
        r = self.sweep(path, out)
        self.assertIn("1 cases run", r.stdout)
        with open(os.path.join(out, "cases.csv")) as f:
            self.assertEqual(f.read(), first)
        # From scratch, in another folder: the same cases.csv, byte for byte.
        out2 = os.path.join(self.tmp, "b")
        r = self.sweep(path, out2, "--fresh")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out2, "cases.csv")) as f:
            self.assertEqual(f.read(), first)
        # A changed sweep file runs the cases whose parameters changed.
        path2 = self.write(SWEEP.format(factors="0.5, 1.5"), "s2.toml")
        r = self.sweep(path2, out)
        self.assertIn("2 cases run", r.stdout)

    def test_a_failing_case_is_recorded_not_fatal(self):
        # A negative mass is refused by the plant's configuration check: that case fails.
        path = self.write(SWEEP.format(factors="-1.0, 1.0"))
        out = os.path.join(self.tmp, "f")
        r = self.sweep(path, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = self.rows(out)
        self.assertEqual([x["status"] for x in rows], ["failed", "ok", "failed", "ok"])
        failed = open(os.path.join(out, "failed.txt")).read()
        self.assertIn("case 0000 failed", failed)
        self.assertIn("plant.load_mass_kg", failed)
        self.assertIn("failed or diverged", open(os.path.join(out, "report.md")).read())

    def test_bad_sweep_files(self):
        out = os.path.join(self.tmp, "x")
        for text, expect in (
                ("[sweep]\nname='a'\nexperiment='adaptive'\n", "at least one [[vary]]"),
                ("[sweep]\nname='a'\nexperiment='nope'\n[[vary]]\nkey='experiment.seed'\nvalues=[1]\n",
                 "experiment 'nope'"),
                ("[sweep]\nname='a'\nexperiment='adaptive'\ncolour=1\n[[vary]]\nkey='x'\nvalues=[1]\n",
                 "unknown key 'sweep.colour'"),
                ("[sweep]\nname='a'\nexperiment='adaptive'\n[[vary]]\nkey='plant.nothing'\nfactors=[1]\n",
                 "factors for 'plant.nothing'"),
                ("[sweep]\nname='a'\nexperiment='adaptive'\n[[vary]]\nkey='experiment.seed'\n"
                 "random={distribution='cauchy', count=3}\n", "distribution 'cauchy'"),
                ("[sweep\n", "s.toml")):
            r = self.sweep(self.write(text), out)
            self.assertEqual(r.returncode, 2, text)
            self.assertIn(expect, r.stderr, text)
        r = self.sweep(self.write(SWEEP.format(factors="1.0")), out, "--jobs", "64")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--jobs 64", r.stderr)


if __name__ == "__main__":
    rig.main()
