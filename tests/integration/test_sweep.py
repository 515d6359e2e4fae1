#!/usr/bin/python3
"""The sweep tool on a small sweep (a few lock-step cases of 2 s): every case is recorded, an
interrupted sweep resumes without running the cases already done, the same sweep file gives the
same cases.csv, a case that fails is recorded and does not stop the sweep, the cases a worker
pair runs back to back are the runs run_hil.sh makes of each alone (after a diverged case and a
crashed one too), and a bad sweep file is refused naming the key."""
import csv
import json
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


TEST_LAWS = os.path.join(os.path.dirname(rig.BIN), "lib", "test_laws")
ZIPPED = f"""
[sweep]
name = "alone"
experiment = "backstepping_table5"
duration_s = 2
zip = true
figures = ["tracking.steady_rms_error_m", "command.steady_max_abs_ma"]
set = ["experiment.steady_from_s=1.0"]
diverged_if = {{ "tracking.steady_rms_error_m" = 0.02e-3 }}

[[vary]]
key = "experiment.seed"
values = [1, 2, 3, 4, 5]

[[vary]]
key = "plant.load_mass_kg"
factors = [1.0, 40.0, 1.0, 1.0, 1.0]

[[vary]]
key = "controller.mode"
values = ["backstepping", "backstepping", "backstepping", "faulty", "backstepping"]

[[vary]]
key = "controller.law_library"
values = ["", "", "", "{os.path.join(TEST_LAWS, 'libfaulty_crashes.so')}", ""]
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

    def test_cases_are_the_cases_run_one_at_a_time(self):
        # Worker pairs run case after case; each case must be the run run_hil.sh makes of it
        # alone, also right after a case that diverged (the heavy load: its steady rms is
        # beyond diverged_if) and after one whose law crashed the controller's worker.
        path = self.write(ZIPPED)
        out = os.path.join(self.tmp, "w")
        r = self.sweep(path, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = self.rows(out)
        self.assertEqual([x["status"] for x in rows], ["ok", "diverged", "ok", "failed", "ok"])
        with open(os.path.join(out, "failed.txt")) as f:
            self.assertIn("controller died (SIGSEGV)", f.read())
        with open(os.path.join(out, "cases", "0003", "case.json")) as f:
            crashed = json.load(f)
        self.assertEqual(crashed["cause"], "case")  # after its first sample: the law's own
        # An ok case keeps only its case.json; a failed or diverged one its run, to be read.
        self.assertEqual(os.listdir(os.path.join(out, "cases", "0000")), ["case.json"])
        self.assertIn("controller.log", os.listdir(os.path.join(out, "cases", "0001")))
        sys.path.insert(0, os.path.join(rig.ROOT, "scripts"))
        import sweep_plan
        import sweep_report
        import sweep_run
        sw = sweep_plan.load_sweep(path)
        keys, kinds, cases = sweep_plan.plan_cases(sw)
        results = []
        for c in cases:
            run = os.path.join(self.tmp, "alone", str(c["case"]))
            cmd = [os.path.join(rig.ROOT, "scripts", "run_hil.sh"), c["experiment_file"],
                   "--lockstep", "--no-build", "--no-plots", "--out", run,
                   "--set", f'rig.instance="alone-{os.getpid()}"']
            for s in c["sets"]:
                cmd += ["--set", s]
            subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            with open(os.path.join(run, "summary.json")) as f:
                summary = json.load(f)
            figs = {k: sweep_run.figure(summary, k) for k in sw["figures"]}
            bad = summary["exit_codes"]["controller"] != 0
            over = any(abs(figs[k]) > lim for k, lim in sw["diverged_if"].items()
                       if figs[k] is not None)
            results.append({"case": c["case"], "params": c["params"], "status":
                            "failed" if bad else "diverged" if over else "ok",
                            "why": "", "figures": figs})
        alone = os.path.join(self.tmp, "alone")
        sweep_report.write_cases_csv(alone, keys, kinds, sw["figures"], results)
        with open(os.path.join(alone, "cases.csv")) as f, open(os.path.join(out, "cases.csv")) as g:
            self.assertEqual(g.read(), f.read())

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
