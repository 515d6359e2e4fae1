#!/usr/bin/python3
"""Lock-step runs of the real processes over the real wire: deterministic, the free clocks'
slips as two clocks would take them, the recorded error, identification's accuracy."""
import filecmp
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

sys.path.insert(0, os.path.join(rig.ROOT, "scripts"))
import summarize  # noqa: E402


class LockstepRuns(rig.RigTestCase):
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

    def test_lockstep_models_free_clocks_with_drift(self):
        # Lock-step takes the samples two free clocks would (rig::LockstepClocks), the same every
        # run: with the controller 1000 ppm slow its instants slip a plant period each second,
        # so in 6 s it misses six plant samples (two heartbeat edges between reads look like
        # none, but its clock says two beats passed: it acts on the newer sample) and its 6 s
        # span 6.006 s of the plant's; 1000 ppm fast, it reads six samples twice (and holds).
        runs = {}
        for tag, ppm in (("slow", 1000), ("slow2", 1000), ("fast", -1000)):
            out = self.out("drift_ls_" + tag)
            r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "6"],
                            sets=[f"rig.instance=\"{rig.instance('dl' + tag)}\"", f"wire.clock_error_ppm={ppm}"])
            self.assertEqual(r.returncode, 0, r.stderr)
            runs[tag] = out
        for f in ("plant.csv", "controller.csv"):
            self.assertTrue(filecmp.cmp(os.path.join(runs["slow"], f), os.path.join(runs["slow2"], f),
                                        shallow=False), f + " differs between equal runs")
        for tag, step in (("slow", 2), ("fast", 0)):
            rows = summarize.load_csv(os.path.join(runs[tag], "controller.csv"))
            steps = np.diff(rows["sensor_seq"])
            c = rig.load_json(os.path.join(runs[tag], "controller_summary.json"))
            span_s = (rows["stamp_ns"][-1] - rows["stamp_ns"][0]) / 1e9
            own_s = rows["t_s"][-1] - rows["t_s"][0]
            print(f"lock-step {tag}: {int(np.sum(steps == step))} slips, {c['held_samples']} held, "
                  f"span {span_s:.4f} s for {own_s:.4f} s of its own")
            # Six slips in 6 s (the first after 0.5 s, as the phase of half a period slips a
            # half); every other read takes the next plant sample. A sample read twice is
            # held; one after a missed one is acted on.
            self.assertEqual(int(np.sum(steps == step)), 6, tag)
            self.assertEqual(int(np.sum(steps == 1)), len(steps) - 6, tag)
            self.assertEqual(c["held_samples"], 6 if tag == "fast" else 0, tag)
            self.assertAlmostEqual(span_s / own_s, 1.001 if tag == "slow" else 0.999, delta=1e-5)
            # The compensation knows the rate error: tracking as without it (0 ppm: steady rms
            # 0.0018 mm in lock-step; measured 0.0018 mm at +-100 ppm over 20 s).
            s = rig.load_json(os.path.join(runs[tag], "summary.json"))
            self.assertLess(s["tracking"]["steady_rms_error_m"], 0.003e-3, tag)

    def test_the_recorded_error_is_of_one_instant(self):
        """controller.csv's error_measured_m: x_d at the measurement's sample instant minus the
        measured x1. Its RMS from 4 s is the true steady RMS with the position ADC's noise added
        (1 LSB rms and the quantisation's LSB/sqrt(12), of a 0.5 m span in 16 bits), nothing
        more: measured 0.0084 mm against sqrt(0.0018^2 + 0.0079^2) = 0.0081 mm (1.03x); the
        column used to subtract the measurement from the reference of another instant (0.056
        mm, 6.9x). Bound 1.1x, and above the noise alone."""
        out = self.out("err")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep"],
                        sets=[f"rig.instance=\"{rig.instance('err')}\""])
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        rows = summarize.load_csv(os.path.join(out, "controller.csv"))
        e = rows["error_measured_m"][rows["t_s"] >= 4.0]
        recorded = float(np.sqrt(np.mean(e ** 2)))
        lsb = 0.5 / 65536
        noise = lsb * np.sqrt(1.0 + 1.0 / 12.0)
        expected = float(np.hypot(s["tracking"]["steady_rms_error_m"], noise))
        print(f"recorded error rms {recorded * 1e3:.4f} mm, true steady rms "
              f"{s['tracking']['steady_rms_error_m'] * 1e3:.4f} mm with the ADC's noise {expected * 1e3:.4f} mm")
        self.assertLess(recorded, 1.1 * expected)
        self.assertGreater(recorded, 0.9 * noise)

    def test_lockstep_identification_accuracy(self):
        out = self.out("ident")
        r = rig.run_hil("identification", out, extra=["--lockstep"],
                        sets=[f"rig.instance=\"{rig.instance('ident')}\""])
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        e = s["theta_rel_error"]
        for k in ("theta21", "theta23", "theta24", "theta41", "theta42"):
            self.assertLess(abs(e[k]), 0.005, k)
        self.assertLess(abs(e["theta22"]), 0.02)
        for k in ("theta31_over_theta33_rel_error", "theta32_over_theta33_rel_error"):
            self.assertLess(abs(s["theta_ratios"][k]), 0.005, k)
        # The speed is a benchmark figure (scripts/lockstep_speed.sh, docs/benchmarks.md), not
        # asserted on a shared machine: reported only.
        loop_s = rig.loop_wall_time_s(out, "plant")
        print(f"20 s lock-step identification: loop {loop_s:.3f} s wall, {20.0 / loop_s:.0f}x real time")


if __name__ == "__main__":
    rig.main()
