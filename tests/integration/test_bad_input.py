#!/usr/bin/python3
"""Bad input: malformed configs, a foreign or corrupted segment with the rig's name, a segment
of the wrong layout version, an unwritable run folder. Each gives a clear message naming the
problem and a non-zero exit, and a running rig is not disturbed."""
import json
import os
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

MALFORMED = [
    # (--set overrides, text the error must contain)
    (["controller.pid.kp=\"high\""], "controller.pid.kp': expected a number"),
    (["experiment.period_s=0"], "experiment.period_s': 0 is out of range"),
    (["experiment.duration_s=-5"], "experiment.duration_s"),
    (["controller.pid.kpp=1"], "unknown key 'controller.pid.kpp'"),
    (["plant.load_mass_kg=-100"], "plant.load_mass_kg"),
    (["plant.total_volume_m3=0"], "plant.total_volume_m3"),
    (["rig.controller_core=1"], "different cores"),
    (["controller.mode=\"fuzzy\""], "'fuzzy' is not one of"),
    (["wire.kind=\"usb\""], "wire.kind"),
    (["controller.backstepping.k=[80, 80]"], "controller.backstepping.k"),
    (["controller.pid.kp"], "expected section.key=value"),
    (["wire.sensors.position.eng_max=-1"], "eng_max"),
    (["experiment.plant_file=/tmp"], "key 'experiment.plant_file': /tmp is not a regular file"),
    (["rig.plant_core=7"], "key 'rig.plant_core': core 7 does not exist or is not available"),
    (["rig.controller_core=4096"], "key 'rig.controller_core': core 4096"),
    (["wire.sensors.position.faults.until_s=-3"], "wire.sensors.position.faults.until_s"),
]


class BadInput(rig.RigTestCase):
    def run_exe(self, role, sets, exp="backstepping_table5", out=None):
        exe = os.path.join(rig.BIN, "plant_sim" if role == "plant" else "controller")
        cmd = [exe, "--config", rig.experiment(exp), "--out", out or os.path.join(self.tmp.name, "o")]
        for s in sets:
            cmd += ["--set", s]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=30)

    def test_malformed_configs(self):
        for sets, expect in MALFORMED:
            for role in ("plant", "controller"):
                r = self.run_exe(role, sets)
                self.assertNotEqual(r.returncode, 0, sets)
                self.assertLess(r.returncode, 128, f"crashed: {sets}")
                self.assertIn(expect, r.stderr, sets)

    def test_a_refused_start_leaves_its_reason_in_the_run_folder(self):
        """The launcher's run folder of a refused start: the reason the console printed, the
        mode that was asked for and the experiment's name; the controller says that it was
        stopped while it waited for a plant that never came, not that it timed out."""
        lib = os.path.join(self.tmp.name, "no_such_law.so")
        out = os.path.join(self.tmp.name, "refused")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep"],
                        sets=['controller.law="mine"', f'controller.law_library="{lib}"'])
        self.assertEqual(r.returncode, 1, r.stderr)
        reason = f"controller.law_library '{lib}': no such file"
        self.assertIn(reason, r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertEqual(s["experiment"], "backstepping_table5")
        self.assertEqual(s["mode"], "lockstep")
        self.assertFalse(s["complete"])
        # The law is the controller's alone (the plant's process does not load it): the
        # controller refuses, and the launcher stops the plant that waited for it.
        self.assertIn(reason, s["crash"]["controller"]["error"])
        self.assertNotIn(reason, json.dumps(s["crash"].get("plant", {})))
        with open(os.path.join(out, "events.log")) as f:
            self.assertIn(reason, f.read())
        # A plant that never opens the wire (refused in its own stage): the launcher stops the
        # controller after its grace; the controller says so, with the time it waited.
        out = os.path.join(self.tmp.name, "no_plant")
        c = rig.start("controller", "backstepping_table5", out,
                      sets=[f'rig.instance="{rig.instance("noplant")}"'], extra=["--lockstep"])
        time.sleep(0.7)
        rc = rig.stop(c)
        err = c.stderr.read()
        self.assertEqual(rc, 2, err)
        self.assertIn("stopped after waiting", err)
        self.assertIn("the plant never opened the wire", err)
        self.assertNotIn("waited 10", err)

    def test_unavailable_core_names_the_cores_available(self):
        r = self.run_exe("plant", ["rig.plant_core=7"])
        self.assertEqual(r.returncode, 2)
        self.assertRegex(r.stderr, r"available: [0-9][0-9,\-]*; -1: not pinned")

    def test_plant_file_must_hold_plant_and_a_quoted_absolute_path_stays_absolute(self):
        empty = os.path.join(self.tmp.name, "empty.toml")
        with open(empty, "w") as f:
            f.write("# no [plant] here\n")
        r = self.run_exe("plant", [f"experiment.plant_file={empty}"])
        self.assertEqual(r.returncode, 2)
        self.assertIn("no [plant] table", r.stderr)
        plant = os.path.join(self.tmp.name, "p.toml")
        with open(os.path.join(rig.ROOT, "config", "plant", "table1.toml")) as src, open(plant, "w") as f:
            f.write(src.read().replace("load_mass_kg = 100.0", "load_mass_kg = 120.0"))
        out = os.path.join(self.tmp.name, "quoted")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "0.2"],
                        sets=[f'experiment.plant_file="{plant}"', f'rig.instance="{rig.instance("quoted")}"'])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "config.toml")) as f:
            text = f.read()
        self.assertIn(f"plant_file = '{plant}'", text)
        # The experiment file's own [plant] keys win over the plant file; mass is not among them.
        self.assertIn("load_mass_kg = 120.0", text)

    def test_syntax_error_names_file_and_line(self):
        bad = os.path.join(self.tmp.name, "bad.toml")
        with open(rig.experiment("pid")) as f:
            text = f.read().replace("[controller.pid]", "[controller.pid", 1)
        with open(bad, "w") as f:
            f.write(text.replace("../plant/table1.toml", os.path.join(rig.ROOT, "config/plant/table1.toml")))
        r = subprocess.run([os.path.join(rig.BIN, "plant_sim"), "--config", bad, "--out", self.tmp.name],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn(bad + ":", r.stderr)
        self.assertIn("TOML syntax error", r.stderr)

    def test_unknown_option_and_missing_config(self):
        r = subprocess.run([os.path.join(rig.BIN, "controller"), "--bogus"], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        r = subprocess.run([os.path.join(rig.BIN, "controller"), "--config", "/nonexistent.toml"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no such experiment file", r.stderr)

    def test_an_unstable_integration_step_is_refused_with_the_substeps_that_are_stable(self):
        # A 1 kg actuator: RK4 at 1 ms, one substep, is outside its stability region (the run used
        # to end with NaN and exit 0). The launcher prints each process's own reason, once.
        out = os.path.join(self.tmp.name, "stiff")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "2"],
                        sets=[f'rig.instance="{rig.instance("stiff")}"', "plant.load_mass_kg=1.0"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("plant_sim exited 2: plant.substeps = 1", r.stderr)
        self.assertIn("the smallest stable value is 2", r.stderr)
        self.assertEqual(r.stderr.count("run_hil.sh: plant_sim exited"), 1, r.stderr)
        self.assertNotIn("None", r.stdout)
        r = rig.run_hil("backstepping_table5", os.path.join(self.tmp.name, "stiff2"),
                        extra=["--lockstep", "--duration", "2"],
                        sets=[f'rig.instance="{rig.instance("stiff2")}"', "plant.load_mass_kg=1.0",
                              "plant.substeps=2"])
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_unwritable_run_folder(self):
        r = self.run_exe("plant", [], out="/proc/ehs-hil-cannot-write-here")
        self.assertEqual(r.returncode, 2)
        self.assertIn("run folder /proc/ehs-hil-cannot-write-here", r.stderr)

    def test_foreign_segment_with_the_rigs_name(self):
        inst = rig.instance("foreign")
        path = rig.segment_path(inst)
        with open(path, "wb") as f:
            f.write(b"somebody else's data" * 100)
        try:
            os.chmod(path, 0o600)
            for role, expect in (("plant", "not an ehs-hil segment"), ("controller", "bad magic")):
                r = self.run_exe(role, [f'rig.instance="{inst}"', "rig.attach_timeout_s=1"])
                self.assertEqual(r.returncode, 2, role)
                self.assertIn(expect, r.stderr + self.log(role), role)
            self.assertTrue(os.path.exists(path), "a foreign segment must not be deleted")
        finally:
            os.unlink(path)

    def log(self, role):
        p = os.path.join(self.tmp.name, "o", role + ".log")
        return open(p).read() if os.path.exists(p) else ""

    def test_wrong_layout_version_and_live_rig_undisturbed(self):
        # The live rig's tracking needs a steady window the machine did not stall through: a
        # run that left less than 20 % of it outside stall windows is run again, at most
        # twice (every check but the tracking is made in each), and the tracking is skipped,
        # saying so, if the machine stays that way.
        measured = False
        for attempt in range(3):
            s = self.live_rig_beside_bad_starts(f"live{attempt}")
            tr = s["tracking"]
            frac = tr["steady_stall_free_fraction"] or 0.0
            if frac < 0.2:
                print(f"live rig: only {frac * 100:.0f} % of the steady window outside stall "
                      f"windows ({tr['steady_stalls']} stalls): run again")
                continue
            # It ran to the end and tracked. The processes started beside it are done within
            # the first 0.1 s; the steady window (4-6 s) holds only the VM's own noise, and in
            # 2 s one burst of sub-period late wake-ups moves the RMS (measured 0.0022-0.0047
            # mm here, 0.024 mm once on a loaded machine), so the check is on the median,
            # which a burst does not move: measured 0.0011-0.0014 mm outside stalls; bound
            # 0.005 mm (an untracked sine leaves 35 mm).
            print(f"live rig steady, outside stalls ({frac * 100:.0f} %): rms "
                  f"{tr['steady_stall_free_rms_error_m'] * 1e3:.4f} mm, "
                  f"p50 {tr['steady_stall_free_p50_abs_error_m'] * 1e3:.4f} mm, "
                  f"max {tr['steady_stall_free_max_abs_error_m'] * 1e3:.4f} mm, "
                  f"{tr['steady_stalls']} stalls")
            self.assertLess(tr["steady_stall_free_p50_abs_error_m"], 0.005e-3)
            measured = True
            break
        self.layout_version_refused()
        if not measured:
            self.skipTest("the live rig's tracking: the machine stalled through its steady "
                          "window in three runs; not measured (the refusals were checked)")

    def live_rig_beside_bad_starts(self, tag):
        """A live rig with a second rig of its name and bad configs started beside it: they are
        refused and it runs to the end undisturbed. Returns its summary."""
        inst = rig.instance(tag)
        sets = [f'rig.instance="{inst}"', "experiment.duration_s=6"]
        out = os.path.join(self.tmp.name, tag)
        plant = rig.start("plant", "backstepping_table5", out, sets)
        ctrl = rig.start("controller", "backstepping_table5", out, sets)
        path = rig.segment_path(inst)
        self.assertTrue(rig.wait_for(lambda: os.path.exists(path), 10))
        # Started while the controller locks its sampling phase to the plant's heartbeat edges
        # (in its first 20-50 ms): the lock must hold under this load.
        # A second rig with the same name is refused while the first one lives.
        r = self.run_exe("plant", sets)
        self.assertEqual(r.returncode, 2)
        self.assertIn("in use by a live rig", r.stderr + self.log("plant"))
        # Bad configs started beside it fail on their own.
        for s, _ in MALFORMED[:3]:
            self.assertEqual(self.run_exe("controller", sets + s).returncode, 2)
        self.assertEqual(plant.wait(timeout=30), 0, plant.stderr.read())
        self.assertEqual(ctrl.wait(timeout=30), 0, ctrl.stderr.read())
        s = rig.summarize(out)
        self.assertTrue(s["complete"])
        # Besides the initial wait for the controller, the plant left normal operation only
        # when it saw no heartbeat edge for the watchdog's 20 ms because of the VM, not because
        # of the processes beside it: every safe plant row after the start follows 19 ms or
        # more, within the 25 ms before it, in which the controller wrote nothing (a gap
        # between its samples) or the plant read nothing (a gap between its wake-ups: after a
        # stall of the plant the line may show the level it showed before it).
        # Times on CLOCK_MONOTONIC (stamp_ns): the two processes count time from their own starts.
        rows = rig.load_csv(os.path.join(out, "plant.csv"))
        ctrl = [float(r["stamp_ns"]) / 1e9 for r in rig.load_csv(os.path.join(out, "controller.csv"))]
        plant_t = [float(r["stamp_ns"]) / 1e9 for r in rows]
        blind = [(a, b) for side in (ctrl, plant_t) for a, b in zip(side, side[1:]) if b - a >= 0.002]

        def blind_before(t):
            cut = sorted((max(a, t - 0.025), min(b, t)) for a, b in blind if b > t - 0.025 and a < t)
            total, end = 0.0, t - 0.025
            for a, b in cut:  # length of the union
                if b > end:
                    total += b - max(a, end)
                    end = b
            return total

        # (the plant runs on past its duration until the controller, which started later on its
        # own clock, has finished; its watchdog then ends the run in the safe state)
        late_safe = [float(r["stamp_ns"]) / 1e9 for r in rows
                     if r["safe"] == "1" and float(r["t_s"]) > 0.5 and float(r["stamp_ns"]) / 1e9 < ctrl[-1]]
        unexplained = [t for t in late_safe if blind_before(t) < 0.019]
        print(f"live rig: {len(late_safe)} safe plant rows after the start, "
              f"{len(blind)} gaps >= 2 ms of either side")
        self.assertEqual(unexplained, [])
        return s

    def layout_version_refused(self):
        # A segment of another layout version: the opener refuses it.
        inst2 = rig.instance("layout")
        sets2 = [f'rig.instance="{inst2}"', "rig.attach_timeout_s=2"]
        p2 = rig.start("plant", "backstepping_table5", os.path.join(self.tmp.name, "p2"),
                       sets2 + ["experiment.mode=\"lockstep\""])
        path2 = rig.segment_path(inst2)
        self.assertTrue(rig.wait_for(lambda: os.path.exists(path2), 10))
        with open(path2, "r+b") as f:  # LayoutInfo.layout_version sits at byte 36 of the header
            f.seek(36)
            f.write(struct.pack("<I", 99))
        r = self.run_exe("controller", sets2)
        self.assertEqual(r.returncode, 2)
        self.assertIn("layout_version is 99", r.stderr + self.log("controller"))
        rig.stop(p2)
        self.assertFalse(os.path.exists(path2))


if __name__ == "__main__":
    rig.main()
