#!/usr/bin/python3
"""The rig under faults: processes killed and restarted, the launcher stopped, sensors that
return NaN, freeze or saturate, dropped updates."""
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

PHASE_SAFE = 3
PHASE_BACKSTEPPING = 2


class Faults(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="hil_ftest_")

    def tearDown(self):
        self.tmp.cleanup()

    def out(self, name):
        d = os.path.join(self.tmp.name, name)
        os.makedirs(d, exist_ok=True)
        return d

    def kill_and_restart(self, tag, victim, duration_s, kill_after_s):
        """Starts both processes, SIGKILLs `victim` after kill_after_s, restarts it a second later
        and waits for both to finish. Run folders: <tag>/plant1, <tag>/controller1, <tag>/<victim>2."""
        inst = rig.instance(tag)
        sets = [f'rig.instance="{inst}"', f"experiment.duration_s={duration_s}"]
        first = {role: rig.start(role, "backstepping_table5", self.out(f"{tag}/{role}1"), sets)
                 for role in ("plant", "controller")}
        time.sleep(kill_after_s)
        first[victim].send_signal(signal.SIGKILL)
        first[victim].wait()
        time.sleep(1.0)
        second = rig.start(victim, "backstepping_table5", self.out(f"{tag}/{victim}2"), sets)
        survivor = first["controller" if victim == "plant" else "plant"]
        self.assertEqual(second.wait(timeout=30), 0, second.stderr.read())
        self.assertEqual(survivor.wait(timeout=30), 0, survivor.stderr.read())
        return inst

    def test_controller_killed_plant_goes_safe_and_restart_resumes(self):
        inst = self.kill_and_restart("kc", "controller", duration_s=8, kill_after_s=2.5)
        log = rig.log_lines(self.out("kc/plant1"), "plant")
        silent = [l for l in log if "controller silent: safe state" in l]
        self.assertEqual(len(silent), 1, "\n".join(log))
        # The event carries the command age at the switch, ms: the watchdog of 20 periods, plus
        # at most a few periods of this VM's wake-up outliers.
        age_ms = float(silent[0].rsplit("(", 1)[1].rstrip(")"))
        self.assertLessEqual(age_ms, 25.0, silent[0])
        self.assertGreaterEqual(age_ms, 20.0, silent[0])
        self.assertTrue(any("controller commands resumed" in l for l in log[log.index(silent[0]):]))
        rows = rig.load_csv(os.path.join(self.out("kc/plant1"), "plant.csv"))
        safe = [r for r in rows if r["safe"] == "1" and float(r["t_s"]) > 1.0]
        self.assertGreater(len(safe), 500)  # the second the controller was away
        self.assertTrue(all(float(r["u_applied_ma"]) == 0.0 for r in safe))
        # Tracking resumed under the restarted controller.
        c2 = rig.load_csv(os.path.join(self.out("kc/controller2"), "controller.csv"))
        tail = [abs(float(r["error_m"])) for r in c2 if float(r["t_s"]) > 7.0]
        self.assertTrue(tail)
        self.assertLess(max(tail), 3e-3)
        self.assertLess((sum(e * e for e in tail) / len(tail)) ** 0.5, 0.3e-3)
        self.assertFalse(os.path.exists(rig.segment_path(inst)))

    def test_plant_killed_controller_outputs_zero_and_reattaches(self):
        self.kill_and_restart("kp", "plant", duration_s=6, kill_after_s=2.0)
        log = "\n".join(rig.log_lines(self.out("kp/controller1"), "controller"))
        for event in ("plant lost: output 0 mA and wait", "plant process dead",
                      "re-attached to a restarted plant", "valid sensor data: control resumed"):
            self.assertIn(event, log)
        rows = rig.load_csv(os.path.join(self.out("kp/controller1"), "controller.csv"))
        safe = [r for r in rows if r["phase"] == str(PHASE_SAFE)]
        self.assertGreater(len(safe), 500)
        self.assertTrue(all(float(r["u_ma"]) == 0.0 for r in safe))
        self.assertEqual(rows[-1]["phase"], str(PHASE_BACKSTEPPING))
        p2 = rig.load_csv(os.path.join(self.out("kp/plant2"), "plant.csv"))
        self.assertGreater(sum(1 for r in p2 if r["safe"] == "0"), 4000)

    def test_sigterm_to_launcher_stops_both_cleanly(self):
        inst = rig.instance("term")
        out = self.out("run")
        cmd = [os.path.join(rig.ROOT, "scripts", "run_hil.sh"), "backstepping_table5", "--out", out,
               "--no-build", "--no-plots", "--set", f'rig.instance="{inst}"']
        launcher = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertTrue(rig.wait_for(lambda: os.path.exists(rig.segment_path(inst)), 10))
        time.sleep(2.0)
        launcher.send_signal(signal.SIGTERM)
        launcher.wait(timeout=30)
        self.assertFalse(os.path.exists(rig.segment_path(inst)), "segment left behind")
        for role in ("plant", "controller"):
            s = rig.load_json(os.path.join(out, role + "_summary.json"))
            rows = rig.load_csv(os.path.join(out, role + ".csv"))
            self.assertEqual(len(rows), s["telemetry"]["records"], role)
            self.assertEqual(s["telemetry"]["lost"], 0)
            self.assertGreater(len(rows), 1500, role)
            self.assertLess(len(rows), 19000, role)  # stopped early, not run to the end
        self.assertTrue(os.path.exists(os.path.join(out, "summary.json")))

    def run_lockstep_fault(self, tag, sets, duration=4):
        out = self.out(tag)
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", str(duration)],
                        sets=[f'rig.instance="{rig.instance(tag)}"'] + sets)
        self.assertEqual(r.returncode, 0, r.stderr)
        return out, rig.load_json(os.path.join(out, "summary.json"))

    def assert_goes_safe(self, tag, sets, event):
        out, s = self.run_lockstep_fault(tag, sets)
        self.assertGreaterEqual(s["safe_state_events"]["controller"], 1)
        log = "\n".join(rig.log_lines(out, "controller"))
        self.assertIn(event, log)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        after = [r for r in rows if float(r["t_s"]) > 2.5]
        self.assertTrue(all(r["phase"] == str(PHASE_SAFE) and float(r["u_ma"]) == 0.0 for r in after))
        # The estimator is frozen: no update after the fault.
        return s

    def test_sensor_nan_goes_safe(self):
        s = self.assert_goes_safe("nan", ["wire.sensors.load_pressure.faults.nan_from_s=2.0"], "sensor NaN")
        self.assertEqual(s["wire"]["controller_side"]["channels"]["load_pressure"]["nan"], 2000)

    def test_sensor_frozen_goes_safe(self):
        s = self.assert_goes_safe("frozen", ["wire.sensors.position.faults.freeze_from_s=2.0"], "sensor frozen")
        self.assertEqual(s["wire"]["controller_side"]["channels"]["position"]["frozen"], 2000)

    def test_sensor_saturated_goes_safe(self):
        s = self.assert_goes_safe("sat", ["wire.sensors.velocity.faults.saturate_from_s=2.0"], "sensor saturated")
        self.assertGreaterEqual(s["wire"]["controller_side"]["channels"]["velocity"]["saturated"], 2000)

    def test_five_percent_dropped_updates_survived_and_counted(self):
        sets = [f"wire.sensors.{c}.faults.drop_probability=0.05"
                for c in ("position", "velocity", "load_pressure", "spool_position", "load_force")]
        _, s = self.run_lockstep_fault("drop", sets, duration=6)
        ch = s["wire"]["controller_side"]["channels"]
        for c in ("position", "load_pressure"):
            self.assertGreater(ch[c]["dropped"], 0.04 * 6000, c)
            self.assertLess(ch[c]["dropped"], 0.06 * 6000, c)
        self.assertEqual(s["safe_state_events"]["controller"], 0)
        self.assertLess(s["tracking"]["steady_max_abs_error_m"], 0.2e-3)


if __name__ == "__main__":
    unittest.main(verbosity=2)
