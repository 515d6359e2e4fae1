#!/usr/bin/python3
"""The rig under faults of its processes: killed and restarted, the launcher stopped or left by a
crashed controller, a plant that slows down under triggered sampling (sensor faults:
test_sensor_faults.py)."""
import glob
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

sys.path.insert(0, os.path.join(rig.ROOT, "scripts"))
import summarize  # noqa: E402



class Faults(rig.RigTestCase):
    def kill_and_restart(self, tag, victim, duration_s, kill_after_s):
        """Starts both processes, SIGKILLs `victim` after kill_after_s, restarts it a second later
        and waits for both to finish. Run folders: <tag>/plant1, <tag>/controller1, <tag>/<victim>2."""
        inst = rig.instance(tag)
        sets = [f'rig.instance="{inst}"', f"experiment.duration_s={duration_s}"]
        first = {role: rig.start(role, "backstepping_table5", self.out(f"{tag}/{role}1"), sets)
                 for role in ("plant", "controller")}
        time.sleep(kill_after_s)
        first[victim].send_signal(signal.SIGKILL)
        first[victim].communicate()
        time.sleep(1.0)
        second = rig.start(victim, "backstepping_table5", self.out(f"{tag}/{victim}2"), sets)
        survivor = first["controller" if victim == "plant" else "plant"]
        self.assertEqual(second.wait(timeout=30), 0, second.stderr.read())
        self.assertEqual(survivor.wait(timeout=30), 0, survivor.stderr.read())
        return inst

    def controller_killed_and_restarted(self, tag):
        """One run of the test below: asserts the safe state; returns restarted_tracking."""
        inst = self.kill_and_restart(tag, "controller", duration_s=8, kill_after_s=2.5)
        log = rig.log_lines(self.out(f"{tag}/plant1"), "plant")
        rows = rig.load_csv(os.path.join(self.out(f"{tag}/plant1"), "plant.csv"))
        # The switch that followed the kill: the one after which the controller stayed away
        # for about a second, until its restart. A VM stall of the controller longer than the
        # watchdog also trips the watchdog, but commands resume within milliseconds; those are
        # counted, not asserted. (After the run the plant also records the restarted
        # controller's end, with no resumption after it.)
        when = lambda l: float(l.split("t=")[1].split("s ")[0])  # noqa: E731
        silent = [l for l in log if "controller silent: safe state" in l]
        at = [when(l) for l in silent]
        resumed = [when(l) for l in log if "controller commands resumed" in l]
        away = [next((r for r in resumed if r > t), None) for t in at]
        kill = [i for i, (t, r) in enumerate(zip(at, away)) if r is not None and r - t > 0.5]
        self.assertEqual(len(kill), 1, "\n".join(log))
        event = silent[kill[0]]
        print(f"plant safe-state switches: {len(silent)} (1 from the kill)")
        # The event carries the command age at the switch, ms: the watchdog of 20 periods at
        # least, and at most one plant period more than it plus that cycle's own lateness.
        # That cycle's row is the one of the event's t or the one after it; a plant catching up
        # after a stall runs cycles back to back, each less late than the one before, so the
        # lateness taken is the larger of the two (the later row's alone gave 23.51 ms against
        # a bound of 23.02 ms in a run with a stall there, which the age cannot exceed by more
        # than a period if that row were the switch's).
        age_ms = float(event.rsplit("(", 1)[1].rstrip(")"))
        late_ms = max(float(r["latency_us"]) / 1e3 for r in rows
                      if -0.5e-3 < float(r["t_s"]) - at[kill[0]] < 1.5e-3)
        print(f"command age at the switch {age_ms:.2f} ms (that cycle {late_ms:.3f} ms late)")
        self.assertGreaterEqual(age_ms, 20.0, event)
        self.assertLessEqual(age_ms, 20.0 + 1.0 + late_ms + 0.5, event)
        self.assertTrue(any("controller commands resumed" in l for l in log[log.index(event):]))
        safe = [r for r in rows if r["safe"] == "1" and float(r["t_s"]) > 1.0]
        self.assertGreater(len(safe), 500)  # the second the controller was away
        self.assertTrue(all(float(r["u_applied_ma"]) == 0.0 for r in safe))
        self.assertFalse(os.path.exists(rig.segment_path(inst)))
        return self.restarted_tracking(self.out(f"{tag}/plant1"), self.out(f"{tag}/controller2"))

    @staticmethod
    def restarted_tracking(plant_out, ctrl_out):
        """The restarted controller's |x_d - x1| over the plant's last second of its own duration
        (7-8 s), with the plant's true x1 at the controller's sample instants, outside the stall
        windows of either (summarize's rule); (sorted |e| there, the fraction of that second's
        rows outside them). The plant's last second of its own duration, not later: past it the
        plant stops at the first watchdog trip (a VM stall of the controller ended one CI
        run's plant before the restarted controller's t = 7 s)."""
        plant = summarize.load_csv(os.path.join(plant_out, "plant.csv"))
        ctrl = summarize.load_csv(os.path.join(ctrl_out, "controller.csv"))
        x1, inside = summarize.true_position_at_controller(plant, ctrl)
        at = summarize.instants_ns(ctrl)
        plant_t = np.interp(at, summarize.instants_ns(plant), plant["t_s"])
        window = inside & (plant_t > 7.0) & (plant_t <= 8.0)
        stalls = summarize.stalls_of_both(plant, ctrl, 1e-3)
        calm = window & summarize.outside_stalls(at / 1e9, stalls)
        e = np.sort(np.abs(ctrl["x_d_m"] - x1)[calm])
        return e, float(calm.sum() / max(1, window.sum())), int(window.sum())

    def test_controller_killed_plant_goes_safe_and_restart_resumes(self):
        """The controller killed 2.5 s into the run and restarted a second later: the plant goes
        safe within the watchdog, and tracking resumes under the restarted controller. The
        tracking is measured outside stall windows; a run the machine left less than 20 % of
        that second (a CI run: 0.098 mm median in a minute when the other real-time tests found
        0 % of their windows outside stalls) is run again, at most twice, and the tracking is
        skipped, saying so, if the machine stays that way."""
        for attempt in range(3):
            e, frac, n = self.controller_killed_and_restarted(f"kc{attempt}")
            self.assertGreater(n, 500)  # the restarted controller ran through that second
            print(f"restarted controller, the plant's last second: {frac * 100:.0f} % of {n} rows "
                  f"outside stall windows" + (f": median |e| {e[len(e) // 2] * 1e3:.4f} mm, "
                                              f"max {e[-1] * 1e3:.4f} mm" if e.size else ""))
            if frac >= 0.2:
                # Measured 0.0015 mm; bound 0.004 mm (a loop that lost its timing: 0.055 mm).
                self.assertLess(e[len(e) // 2], 0.004e-3)
                return
            print("  the machine stalled all that second: run again")
        self.skipTest("the machine stalled through the restarted controller's last second in "
                      "three runs; its tracking not measured")

    def test_plant_killed_controller_outputs_zero_and_reattaches(self):
        self.kill_and_restart("kp", "plant", duration_s=6, kill_after_s=2.0)
        log = "\n".join(rig.log_lines(self.out("kp/controller1"), "controller"))
        # The controller learns of the plant only from its heartbeat line; the re-attachment is
        # the wire model's (a card would simply stay plugged in), logged for the record.
        for event in ("plant lost: output 0 mA and wait", "wire re-attached to a restarted plant",
                      "valid sensor data: control resumed"):
            self.assertIn(event, log)
        rows = rig.load_csv(os.path.join(self.out("kp/controller1"), "controller.csv"))
        safe = [r for r in rows if r["phase"] == str(rig.PHASE["safe"])]
        self.assertGreater(len(safe), 500)
        self.assertTrue(all(float(r["u_ma"]) == 0.0 for r in safe))
        self.assertEqual(rows[-1]["phase"], str(rig.PHASE["backstepping"]))
        # The restarted plant was commanded from its start (3 s into the controller's run) to
        # the controller's end at 6 s on its own clock: measured 3023 samples; bound 2500 (the
        # restart's own start-up, about 0.1 s, and a VM stall or two).
        p2 = rig.load_csv(os.path.join(self.out("kp/plant2"), "plant.csv"))
        commanded = sum(1 for r in p2 if r["safe"] == "0")
        print(f"restarted plant: {commanded} commanded samples")
        self.assertGreater(commanded, 2500)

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

    def test_controller_crash_under_the_launcher_leaves_a_summary(self):
        inst = rig.instance("crash")
        out = self.out("crash")
        cmd = [os.path.join(rig.ROOT, "scripts", "run_hil.sh"), "backstepping_table5", "--out", out,
               "--no-build", "--duration", "6", "--set", f'rig.instance="{inst}"']
        launcher = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertTrue(rig.wait_for(lambda: os.path.exists(rig.segment_path(inst)), 10))
        time.sleep(2.0)
        ctrl = subprocess.run(["pgrep", "-f", f"bin/controller .*{inst}"], capture_output=True, text=True)
        pids = ctrl.stdout.split()
        self.assertEqual(len(pids), 1, ctrl.stdout)
        kill_ns = time.monotonic_ns()  # CLOCK_MONOTONIC, the rig's stamps' clock
        os.kill(int(pids[0]), signal.SIGKILL)
        launcher.wait(timeout=30)
        self.assertNotEqual(launcher.returncode, 0)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertFalse(s["complete"])
        self.assertEqual(s["ended"]["controller"], {"signal": "SIGKILL"})
        self.assertEqual(s["ended"]["plant"], {"exit_code": 0})
        # The killed controller's record runs to its kill: its last row, which the summary
        # names, was written within a few drains of the writer thread before it. Measured
        # 1.5-5.7 ms before the kill (also in host_weather); bound 0.25 s. (A bound on its own
        # t from the test's 2 s sleep, t > 1.5 s, moved with the controller's start-up: 1.422 s
        # in a CI run.)
        crash = s["crash"]["controller"]
        ctrl_rows = rig.load_csv(os.path.join(out, "controller.csv"))
        self.assertEqual(crash["last_sample_t_s"], float(ctrl_rows[-1]["t_s"]))
        before_kill_s = (kill_ns - crash["last_sample_stamp_ns"]) / 1e9
        print(f"the killed controller's last row {before_kill_s * 1e3:.1f} ms before the kill, "
              f"at t = {crash['last_sample_t_s']:.3f} s")
        self.assertGreater(before_kill_s, 0.0)
        self.assertLess(before_kill_s, 0.25)
        # The surviving plant recorded its safe-state switch during the grace period: one
        # switch with no resumption after it (a VM stall longer than the watchdog before the
        # kill trips it too, but commands resume at once; those are not the crash's).
        when = lambda l: float(l.split("t=")[1].split("s ")[0])  # noqa: E731
        plant_log = rig.log_lines(out, "plant")
        resumed = [when(l) for l in plant_log if "controller commands resumed" in l]
        silent = [l for l in s["safe_state_log"]["plant"] if "controller silent" in l]
        final = [l for l in silent if not any(r > when(l) for r in resumed)]
        self.assertEqual(len(final), 1, s["safe_state_log"])
        # The processes count time from their own starts: compare on CLOCK_MONOTONIC.
        crash_ns = s["crash"]["controller"]["last_sample_stamp_ns"]
        rows = rig.load_csv(os.path.join(out, "plant.csv"))
        after = [r for r in rows if float(r["stamp_ns"]) > crash_ns + 50e6]
        self.assertGreater(len(after), 300)  # grace 0.5 s at 1 kHz, less a VM stall or two
        self.assertTrue(all(r["safe"] == "1" and float(r["u_applied_ma"]) == 0.0 for r in after))
        for f in ("events.log", "config.toml", "tracking.png", "theta.png", "valve_pressure.png"):
            self.assertTrue(os.path.exists(os.path.join(out, f)), f)
        with open(os.path.join(out, "events.log")) as f:
            self.assertIn("controller silent", f.read())
        self.assertFalse(os.path.exists(rig.segment_path(inst)), "segment left behind")
        # Nothing of the killed controller either: its scope tap (722560 bytes) used to stay for
        # ever; the plant removes a tap whose process is dead as it ends.
        left = glob.glob(rig.segment_path(inst)[:-len("wire")] + "*")
        self.assertEqual(left, [], "segments left behind")
        self.assertIn("removed 1 scope tap(s) of a process that was killed", "\n".join(plant_log))

    def test_triggered_time_base_holds_while_the_plant_slows_down(self):
        """Triggered sampling with a plant that falls behind now and then: 20 times it is stopped
        1.2 ms of every 1.5 ms for 5 to 40 periods, then catches up. Own time must stay on the
        plant's samples: the controller's k less the plant's sample number is the same at the
        end as at the start. With a grid that followed every edge within a quarter period own
        time slipped a period or more (5 of 5 runs: -2 to -1, -18 to -16, -16 to -14, -11 to
        -12, -12 to -10); measured now 5 of 5 unchanged, and 10 of 10 more on an idle machine.
        A controller that itself stalls for periods sees none of the edges of that time: a run
        whose offset moved within 0.1 s of such a stall of its own measured the machine, not the
        grid, and is run again (at most three runs; skipped, saying so, if none was measurable).
        The end window stops with the plant's duration: after it the plant only keeps the
        controller (started later) company."""
        for attempt in range(3):
            verdict = self.slowing_plant_run(f"slow{attempt}")
            if verdict is not None:
                start, end = verdict
                self.assertEqual(start, end)
                return
        self.skipTest("the controller stalled for whole periods where its offset moved, in three runs")

    def slowing_plant_run(self, tag):
        """(offset at the start, offset at the end), or None when the run was not measurable."""
        inst = rig.instance(tag)
        duration = 6
        sets = [f'rig.instance="{inst}"', f"experiment.duration_s={duration}", 'wire.sync="triggered"',
                "wire.trigger_delay_us=200"]
        procs = {role: rig.start(role, "backstepping_table5", self.out(f"{tag}/{role}"), sets)
                 for role in ("plant", "controller")}
        rng = random.Random(5)
        time.sleep(1.5)
        plant = procs["plant"].pid
        for _ in range(20):
            for _ in range(rng.randint(5, 40)):
                os.kill(plant, signal.SIGSTOP)
                t = time.perf_counter()
                while time.perf_counter() - t < 0.0012:
                    pass
                os.kill(plant, signal.SIGCONT)
                t = time.perf_counter()
                while time.perf_counter() - t < 0.0003:
                    pass
            time.sleep(rng.uniform(0.05, 0.15))
        for role, p in procs.items():
            self.assertEqual(p.wait(timeout=30), 0, f"{role}: {p.stderr.read()}")
        rows = rig.load_csv(os.path.join(self.out(f"{tag}/controller"), "controller.csv"))
        plant_samples = duration * 1000  # the plant's samples within its duration
        rows = [r for r in rows if int(r["sensor_seq"]) < plant_samples]
        t = [float(r["t_s"]) for r in rows]
        offset = [int(r["k"]) - int(r["sensor_seq"]) for r in rows]

        def mode(lo, hi):
            window = [o for ti, o in zip(t, offset) if lo <= ti < hi]
            return max(set(window), key=window.count)

        start, end = mode(0.2, 1.2), mode(t[-1] - 0.4, t[-1] + 1.0)
        own_stalls = [ti for ti, r in zip(t, rows) if float(r["latency_us"]) > 1000.0]
        print(f"slowing plant ({tag}): own k less the plant's sample number {start} at the start, "
              f"{end} at the end; {len(own_stalls)} samples the controller woke a period late or more")
        if start == end:
            return start, end
        moved = [ti for ti, o, o1 in zip(t[1:], offset[1:], offset[:-1]) if o != o1 and ti > 1.2]
        if any(abs(m - s) < 0.1 for m in moved for s in own_stalls):
            print(f"  the offset moved within 0.1 s of the controller's own stalls: not measurable")
            return None
        print(f"  the offset moved at {', '.join(f'{m:.3f}' for m in moved[:10])} s, no own stall near")
        return start, end


if __name__ == "__main__":
    rig.main()
