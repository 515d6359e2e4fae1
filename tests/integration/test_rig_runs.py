#!/usr/bin/python3
"""Two-core integration: the real processes pinned to cores 0 and 1 over the real wire."""
import filecmp
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402


class RigRuns(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="hil_itest_")

    def tearDown(self):
        self.tmp.cleanup()

    def out(self, name):
        return os.path.join(self.tmp.name, name)

    def test_realtime_backstepping(self):
        out = self.out("rt")
        inst = rig.instance("rt")
        r = rig.run_hil("backstepping_table5", out, sets=[f"rig.instance=\"{inst}\""],
                        extra=["--duration", "5"])
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertEqual(s["mode"], "realtime")
        # Generous: asynchronous sampling on a shared, non-RT kernel, where a wake-up can be
        # milliseconds late (see docs/benchmarks.md); lock-step runs carry the tight bounds.
        self.assertLess(s["tracking"]["steady_rms_error_m"], 0.3e-3)
        self.assertLess(s["tracking"]["steady_max_abs_error_m"], 5e-3)
        self.assertLess(s["tracking"]["max_abs_error_m"], 5e-3)
        for role in ("plant", "controller"):
            t = s["timing"][role]
            self.assertGreater(t["cycles"], 4500, role)
            lat = t["wakeup_latency_us"]
            self.assertGreater(lat["p50"], 0)
            self.assertLessEqual(lat["p50"], lat["p99"])
            self.assertLessEqual(lat["p99"], lat["p999"])
            self.assertLessEqual(lat["p999"], lat["max"] + 1)
            self.assertEqual(s["telemetry"][role]["lost"], 0, role)
            self.assertTrue(s["realtime"][role]["pinned"], role)
        self.assertEqual(s["realtime"]["plant"]["core"], 1)
        self.assertEqual(s["realtime"]["controller"]["core"], 0)
        self.assertFalse(os.path.exists(rig.segment_path(inst)))
        for f in ("config.toml", "plant.csv", "controller.csv", "events.log", "summary.json"):
            self.assertTrue(os.path.exists(os.path.join(out, f)), f)

    def test_realtime_plant_faster_than_controller(self):
        out = self.out("fast")
        r = rig.run_hil("backstepping_table5", out, extra=["--duration", "5"],
                        sets=[f"rig.instance=\"{rig.instance('fast')}\"", "plant.period_s=0.0005"])
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        ratio = s["timing"]["plant"]["cycles"] / s["timing"]["controller"]["cycles"]
        self.assertAlmostEqual(ratio, 2.0, delta=0.1)
        self.assertLess(s["tracking"]["steady_rms_error_m"], 0.3e-3)

    def test_lockstep_is_deterministic(self):
        runs = []
        for tag, seed in (("a", 5), ("b", 5), ("c", 6)):
            out = self.out("ls" + tag)
            r = rig.run_hil("identification", out, extra=["--lockstep", "--duration", "3"],
                            sets=[f"rig.instance=\"{rig.instance('ls' + tag)}\"",
                                  f"experiment.seed={seed}"])
            self.assertEqual(r.returncode, 0, r.stderr)
            runs.append(out)
        for f in ("plant.csv", "controller.csv"):
            self.assertTrue(filecmp.cmp(os.path.join(runs[0], f), os.path.join(runs[1], f),
                                        shallow=False), f + " differs between equal seeds")
        self.assertFalse(filecmp.cmp(os.path.join(runs[0], "controller.csv"),
                                     os.path.join(runs[2], "controller.csv"), shallow=False),
                         "a different seed must give different noise")
        # The run folder's resolved configuration repeats the run exactly.
        again = self.out("ls_again")
        r = rig.run_hil(os.path.join(runs[0], "config.toml"), again,
                        sets=[f"rig.instance=\"{rig.instance('lsagain')}\""])
        self.assertEqual(r.returncode, 0, r.stderr)
        for f in ("plant.csv", "controller.csv"):
            self.assertTrue(filecmp.cmp(os.path.join(runs[0], f), os.path.join(again, f), shallow=False), f)

    def test_lockstep_identification_accuracy_and_speed(self):
        out = self.out("ident")
        import time
        t0 = time.monotonic()
        r = rig.run_hil("identification", out, extra=["--lockstep"],
                        sets=[f"rig.instance=\"{rig.instance('ident')}\""])
        wall = time.monotonic() - t0
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        e = s["theta_rel_error"]
        for k in ("theta21", "theta23", "theta24", "theta41", "theta42"):
            self.assertLess(abs(e[k]), 0.005, k)
        self.assertLess(abs(e["theta22"]), 0.02)
        for k in ("theta31_over_theta33_rel_error", "theta32_over_theta33_rel_error"):
            self.assertLess(abs(s["theta_ratios"][k]), 0.005, k)
        print(f"20 s lock-step identification took {wall:.2f} s wall (incl. summary)")


if __name__ == "__main__":
    unittest.main(verbosity=2)
