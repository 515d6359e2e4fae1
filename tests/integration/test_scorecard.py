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
            worst = max(abs(m - l) for (f, m, _), l in zip(fr, lin) if f <= 30)
            print(f"PID: bandwidth {card['bandwidth_hz']:.2f} Hz; |measured - linear| up to "
                  f"30 Hz: {worst:.2f} dB at most")
            # Measured 0.4 dB at most (lock-step); bound 1.5 dB.
            self.assertLess(worst, 1.5)
            # Measured 11.0 Hz; the linear closed loop's crossing is within a few per cent.
            self.assertGreater(card["bandwidth_hz"], 8.0)
            self.assertLess(card["bandwidth_hz"], 14.0)


if __name__ == "__main__":
    rig.main()
