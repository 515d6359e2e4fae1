#!/usr/bin/python3
"""The scorecard: PID's, run twice from nothing, is the same file byte for byte, has a row for
every case, and its measured frequency response matches PID's closed loop on the linearised
plant (PID is linear: at 1 mm the rig's nonlinear plant is nearly the linear one), which checks
the stepped-sine measurement itself."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402


class Scorecard(unittest.TestCase):
    def test_pid_scorecard(self):
        with tempfile.TemporaryDirectory(prefix="hil_score_") as tmp:
            texts = []
            for i in range(2):
                out = os.path.join(tmp, f"pid{i}")
                r = subprocess.run([rig.PY, os.path.join(rig.ROOT, "scripts", "scorecard.py"), "pid",
                                    "--out", out, "--no-baselines"],
                                   capture_output=True, text=True, timeout=280)
                self.assertEqual(r.returncode, 0, r.stderr[-3000:])
                print(r.stdout.strip())
                with open(os.path.join(out, "scorecard.md")) as f:
                    texts.append(f.read())
                self.assertTrue(os.path.exists(os.path.join(out, "bode.png")))
            self.assertEqual(texts[0], texts[1])
            card = rig.load_json(os.path.join(tmp, "pid0", "scorecard.json"))
            self.assertEqual(len(card["cases"]), 12)
            self.assertTrue(all(c["status"] == "ok" for c in card["cases"]), card["cases"])
            step = [c for c in card["cases"] if c["params"]["name"] == "rate-limited step"][0]
            self.assertIsNotNone(step["figures"]["settling_s"])
            fr, lin = card["frequency_response"], card["linear_db"]["pid_closed_loop"]
            # PID's command stays in the linear range at 1 mm everywhere (measured peak 3.6 mA).
            self.assertTrue(all(p["linear"] and p["amplitude_mm"] == 1.0 for p in fr), fr)
            self.assertIsNone(card["saturation_limited_hz"])
            worst = max(abs(p["magnitude_db"] - l) for p, l in zip(fr, lin) if p["frequency_hz"] <= 30)
            print(f"PID: bandwidth {card['bandwidth_hz']:.2f} Hz; |measured - linear| up to "
                  f"30 Hz: {worst:.2f} dB at most")
            # Measured 0.4 dB at most (lock-step); bound 1.5 dB.
            self.assertLess(worst, 1.5)
            # Measured 11.0 Hz; the linear closed loop's crossing is within a few per cent.
            self.assertGreater(card["bandwidth_hz"], 8.0)
            self.assertLess(card["bandwidth_hz"], 14.0)

    def scorecard(self, args, timeout=280):
        return subprocess.run([rig.PY, os.path.join(rig.ROOT, "scripts", "scorecard.py")] + args,
                              capture_output=True, text=True, timeout=timeout)

    def test_a_model_based_law_is_measured_in_the_linear_range(self):
        """Backstepping drives the valve to its limit on the 1 mm sine from 20 Hz: each point is
        run again smaller until the command stays below 80 % of the limit, a point that cannot
        is marked and left out, and the saturation-limited frequency is a figure of its own."""
        with tempfile.TemporaryDirectory(prefix="hil_score_") as tmp:
            out = os.path.join(tmp, "bs")
            r = self.scorecard(["backstepping_table5", "--out", out, "--no-baselines"])
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            print(r.stdout.strip())
            card = rig.load_json(os.path.join(out, "scorecard.json"))
            fr = card["frequency_response"]
            # Measured: from 20 Hz; the first points at 1 mm stay at 0.3-5.2 mA up to 15 Hz.
            self.assertEqual(card["saturation_limited_hz"], 20.0)
            for p in fr:
                peak_limit = 0.8 * 10.0
                if p["linear"]:
                    self.assertLessEqual(p["peak_u_ma"], peak_limit, p)
                    # Measured at most 0.24 % in the linear points; bound 2 %.
                    self.assertLess(p["distortion"], 0.02, p)
                else:
                    self.assertGreater(p["peak_u_ma"], peak_limit, p)
                    self.assertEqual(p["amplitude_mm"], 0.05, p)  # the floor was reached
            smaller = [p for p in fr if p["amplitude_mm"] < 1.0]
            self.assertTrue(smaller and all(p["frequency_hz"] >= 20 for p in smaller), smaller)
            with open(os.path.join(out, "scorecard.md")) as f:
                md = f.read()
            self.assertIn("saturated: left out", md)
            self.assertIn("Saturation-limited: from 20 Hz", md)

    def test_a_law_by_its_name_and_a_scorecard_with_failed_cases(self):
        """A law without an experiment of its own, by its name (on backstepping_table5's
        experiment, whose file names its law by the older spelling): every case runs. The same
        law built to throw after 1 s: every case fails, the scorecard names each with its reason
        and exits non-zero."""
        with tempfile.TemporaryDirectory(prefix="hil_score_") as tmp:
            lib = os.path.join(os.path.dirname(rig.BIN), "lib", "test_laws", "libfaulty_none.so")
            out = os.path.join(tmp, "ok")
            r = self.scorecard(["faulty", "--set", f'controller.law_library="{lib}"', "--out", out,
                                "--no-baselines", "--no-plots"])
            self.assertEqual(r.returncode, 0, r.stderr[-3000:])
            card = rig.load_json(os.path.join(out, "scorecard.json"))
            self.assertEqual(card["failed"], [])
            self.assertTrue(all(c["status"] == "ok" for c in card["cases"]))
            lib = lib.replace("faulty_none", "faulty_throws")
            out = os.path.join(tmp, "throws")
            r = self.scorecard(["faulty", "--set", f'controller.law_library="{lib}"', "--out", out,
                                "--no-baselines", "--no-plots"])
            self.assertEqual(r.returncode, 1, r.stderr[-3000:])
            self.assertIn("scorecard: faulty: case 'sine (the experiment's)' failed: ", r.stderr)
            self.assertIn("the law threw at t = 1.000 s", r.stderr)
            card = rig.load_json(os.path.join(out, "scorecard.json"))
            self.assertEqual(len(card["failed"]), 12 + 16)
            with open(os.path.join(out, "scorecard.md")) as f:
                md = f.read()
            self.assertIn("## Failed cases", md)
            self.assertIn("| trapezoid | failed | plant_sim exited 0, controller exited 5: ", md)


if __name__ == "__main__":
    rig.main()
