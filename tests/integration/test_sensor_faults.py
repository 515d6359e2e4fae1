#!/usr/bin/python3
"""Sensor faults in lock-step: NaN, frozen and saturated channels drive the safe state and
freeze the estimator; a fault seen late leaves theta as it was before it; dropped updates."""
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402



class SensorFaults(rig.RigTestCase):
    def run_lockstep_fault(self, tag, sets, duration=4):
        out = self.out(tag)
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", str(duration)],
                        sets=[f'rig.instance="{rig.instance(tag)}"'] + sets)
        self.assertEqual(r.returncode, 0, r.stderr)
        return out, rig.load_json(os.path.join(out, "summary.json"))

    def assert_safe_and_estimator_frozen(self, tag, channel, fault, event):
        """Identification (open loop) with a sensor fault from 2.0 s until 3.5 s: the controller
        goes safe (0 mA) and theta does not move while the fault lasts; afterwards control and
        identification resume."""
        sets = [f"wire.sensors.{channel}.faults.{fault}=2.0", f"wire.sensors.{channel}.faults.until_s=3.5"]
        out = self.out(tag)
        r = rig.run_hil("identification", out, extra=["--lockstep", "--duration", "6"],
                        sets=[f'rig.instance="{rig.instance(tag)}"'] + sets)
        self.assertEqual(r.returncode, 0, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertEqual(s["safe_state_events"]["controller"], 1)
        log = "\n".join(rig.log_lines(out, "controller"))
        for text in (event, "estimator frozen", "estimator resumed", "valid sensor data: control resumed"):
            self.assertIn(text, log)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        safe = [r for r in rows if r["phase"] == str(rig.PHASE["safe"])]
        self.assertTrue(safe)
        t_safe = [float(r["t_s"]) for r in safe]
        # The whole window is safe (a frozen channel is recognised after frozen_samples = 200).
        lag = 0.21 if fault == "freeze_from_s" else 0.0
        self.assertGreaterEqual(min(t_safe), 2.0)
        self.assertLessEqual(min(t_safe), 2.0 + lag + 0.002)
        self.assertAlmostEqual(max(t_safe), 3.499, delta=0.002)
        self.assertTrue(all(float(r["u_ma"]) == 0.0 for r in safe))
        theta = [[r[k] for k in rig.THETA] for r in rows]
        first = rows.index(safe[0])
        last = rows.index(safe[-1])
        frozen = theta[first]
        # Unchanged (to the printed digit) while the fault lasts and until learning resumes:
        # resume_after_s = 0.1 of healthy data, then the filters' warm-up of 8/30 s.
        resume = next(i for i in range(last, len(rows)) if theta[i] != frozen)
        self.assertTrue(all(theta[i] == frozen for i in range(first, resume)))
        t_resume = float(rows[resume]["t_s"])
        self.assertGreater(t_resume, 3.5 + 0.1 + 0.26, t_resume)
        self.assertLess(t_resume, 3.5 + 0.1 + 0.28, t_resume)
        self.assertNotEqual(theta[-1], frozen)  # identification goes on to the end
        return s

    def test_sensor_nan_goes_safe_and_freezes_the_estimator(self):
        # The fault window is [2.0, 3.5) s: exactly 1500 samples at 1 kHz in lock-step (it
        # used to run to the end of the 4 s run, 2000; it ends now so that resumption is seen).
        s = self.assert_safe_and_estimator_frozen("nan", "load_pressure", "nan_from_s", "sensor NaN")
        self.assertEqual(s["wire"]["controller_side"]["channels"]["load_pressure"]["nan"], 1500)

    def test_sensor_frozen_goes_safe_and_freezes_the_estimator(self):
        # Exactly the 1500 samples of the window, as for NaN.
        s = self.assert_safe_and_estimator_frozen("frozen", "position", "freeze_from_s", "sensor frozen")
        self.assertEqual(s["wire"]["controller_side"]["channels"]["position"]["frozen"], 1500)

    def test_sensor_saturated_goes_safe_and_freezes_the_estimator(self):
        # 1500 forced end codes in the window, plus any the signal itself reaches.
        s = self.assert_safe_and_estimator_frozen("sat", "velocity", "saturate_from_s", "sensor saturated")
        self.assertGreaterEqual(s["wire"]["controller_side"]["channels"]["velocity"]["saturated"], 1500)

    def test_a_fault_seen_late_leaves_theta_as_it_was_before_it(self):
        """The adaptive loop with a fault on one sensor from 8.0 s to the end (12 s): from 7.999
        s on no theta moves more than 1 % beyond what it moves in the fault-free run. A frozen
        channel is declared only after frozen_samples (200) repeated codes; what the estimator
        learned from them used to stay (velocity: theta31 -99.7 %, load pressure: theta22
        +2495 %). Measured now: no theta beyond the fault-free run's movement (0.00 %) on
        any channel, for freeze and saturate; bound 1 %."""
        names = rig.THETA

        def theta_move(out):
            rows = rig.load_csv(os.path.join(out, "controller.csv"))
            before = max(i for i, r in enumerate(rows) if float(r["t_s"]) <= 7.999 + 1e-9)
            return {n: abs(float(rows[-1][n]) / float(rows[before][n]) - 1.0) for n in names}

        def run(tag, sets):
            out = self.out(tag)
            r = rig.run_hil("adaptive", out, extra=["--lockstep", "--duration", "12"],
                            sets=[f'rig.instance="{rig.instance(tag)}"'] + sets)
            self.assertEqual(r.returncode, 0, r.stderr)
            return out

        base = theta_move(run("clean", []))
        for channel in ("position", "velocity", "load_pressure", "spool_position", "load_force"):
            for fault in ("freeze_from_s", "saturate_from_s"):
                out = run(f"{channel[:4]}{fault[:3]}", [f"wire.sensors.{channel}.faults.{fault}=8.0"])
                moved = theta_move(out)
                worst = max(names, key=lambda n: moved[n] - base[n])
                beyond = moved[worst] - base[worst]
                most = max(names, key=lambda n: moved[n])
                print(f"{channel} {fault}: most beyond the fault-free run {worst} "
                      f"{beyond * 100:+.2f} %; most moved {most} {moved[most] * 100:.2f} % "
                      f"(fault-free {base[most] * 100:.2f} %)")
                self.assertLess(beyond, 0.01, f"{channel} {fault}: {worst}")
                log = "\n".join(rig.log_lines(out, "controller"))
                self.assertIn("estimator frozen", log, f"{channel} {fault}")

    def test_five_percent_dropped_updates_survived_and_counted(self):
        sets = [f"wire.sensors.{c}.faults.drop_probability=0.05"
                for c in ("position", "velocity", "load_pressure", "spool_position", "load_force")]
        _, s = self.run_lockstep_fault("drop", sets, duration=6)
        ch = s["wire"]["controller_side"]["channels"]
        for c in ("position", "load_pressure"):
            self.assertGreater(ch[c]["dropped"], 0.04 * 6000, c)
            self.assertLess(ch[c]["dropped"], 0.06 * 6000, c)
        self.assertEqual(s["safe_state_events"]["controller"], 0)
        # Lock-step, seed 42: measured steady RMS 0.0083 mm (0.0017 mm without drops), steady
        # max 0.039 mm; bounds 0.012 mm and 0.05 mm (about 1.4x).
        t = s["tracking"]
        print(f"5 % drops: steady rms {t['steady_rms_error_m'] * 1e3:.4f} mm, "
              f"max {t['steady_max_abs_error_m'] * 1e3:.4f} mm")
        self.assertLess(t["steady_rms_error_m"], 0.012e-3)
        self.assertLess(t["steady_max_abs_error_m"], 0.05e-3)


if __name__ == "__main__":
    rig.main()
