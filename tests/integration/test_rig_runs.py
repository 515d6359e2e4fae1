#!/usr/bin/python3
"""Two-core integration in real time: the real processes pinned to cores 0 and 1 over the real
wire (lock-step runs: test_lockstep_runs.py)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

sys.path.insert(0, os.path.join(rig.ROOT, "scripts"))
import summarize  # noqa: E402


class RigRuns(rig.RigTestCase):
    def run_realtime(self, tag, sets, duration=6):
        """A 6 s real-time backstepping_table5 run; returns (out, summary). A run in which the
        machine left the rig less than 20 % of the steady window outside stall windows (once
        in CI: 260 plant stalls in 6 s) measures the machine, not the rig: it is run again, at
        most twice, and the test is skipped, saying so, if the machine stays that way."""
        for attempt in range(3):
            out = self.out(f"{tag}{attempt}")
            r = rig.run_hil("backstepping_table5", out, extra=["--duration", str(duration)],
                            sets=[f'rig.instance="{rig.instance(tag)}"'] + list(sets))
            self.assertEqual(r.returncode, 0, r.stderr)
            s = rig.load_json(os.path.join(out, "summary.json"))
            frac = s["tracking"]["steady_stall_free_fraction"] or 0.0
            if frac >= 0.2:
                return out, s
            print(f"{tag}: only {frac * 100:.0f} % of the steady window outside stall windows "
                  f"(stalls plant {s['stalls']['plant']}, controller {s['stalls']['controller']}): "
                  f"run again")
        self.skipTest(f"{tag}: the machine stalled all the time in three runs; rig not measured")

    def assert_stall_free_tracking(self, s, p50_bound_m):
        """Asserts, outside the stall windows, the median |e| against p50_bound_m; the RMS, the
        p99 and the maxima are reported, not asserted (see below); the stalls are counted
        (assert_stalls_counted)."""
        t = s["tracking"]
        print(f"steady: rms {t['steady_rms_error_m'] * 1e3:.4f} mm, max {t['steady_max_abs_error_m'] * 1e3:.4f} mm; "
              f"outside {t['steady_stalls']} stall windows ({t['steady_stall_free_fraction'] * 100:.0f} %): "
              f"rms {t['steady_stall_free_rms_error_m'] * 1e3:.4f} mm, "
              f"p50 {t['steady_stall_free_p50_abs_error_m'] * 1e3:.4f} mm, "
              f"p99 {t['steady_stall_free_p99_abs_error_m'] * 1e3:.4f} mm, "
              f"max {t['steady_stall_free_max_abs_error_m'] * 1e3:.4f} mm; "
              f"stalls plant {s['stalls']['plant']}, controller {s['stalls']['controller']}")
        self.assertGreater(t["steady_stall_free_fraction"], 0.2, "the machine stalled all the time")
        # Asserted outside stall windows: the median |e|, which wake-ups late by less than a
        # period (not stalls) do not move, but a loop that lost its timing does: without the
        # controller's compensation of the loop's timing p50 0.0553 mm (rms 0.0553 mm), half a
        # period off in the time base 0.054 mm. The RMS is not asserted: bursts of such late
        # wake-ups outside the stall windows take it whole (0.0016-0.0078 mm in calm runs,
        # 0.0119-0.0173 mm under bursts of lateness up to 0.6 ms between storms, while the
        # median stayed 0.0014-0.0018 mm).
        self.assertLess(t["steady_stall_free_p50_abs_error_m"], p50_bound_m)

    @staticmethod
    def rows_outside_stalls(out):
        """A run's controller and plant rows, its stall windows' starts (either side) and the
        mask of the controller's rows outside them."""
        plant_rows = summarize.load_csv(os.path.join(out, "plant.csv"))
        ctrl_rows = summarize.load_csv(os.path.join(out, "controller.csv"))
        stalls = summarize.stalls_of_both(plant_rows, ctrl_rows, 1e-3)
        calm = summarize.outside_stalls(summarize.instants_ns(ctrl_rows) / 1e9, stalls)
        return ctrl_rows, plant_rows, stalls, calm

    @staticmethod
    def plant_sample_read(ctrl_rows, plant_rows):
        """For each controller row, the index of the plant row of the sample it read (frame n is
        plant sample n - 1; the wire's sequence numbers, telemetry), and whether the plant
        recorded that sample."""
        want = ctrl_rows["sensor_seq"] - 1
        read = np.clip(np.searchsorted(plant_rows["k"], want), 0, plant_rows.size - 1)
        return read, plant_rows["k"][read] == want

    def assert_stalls_counted(self, out, s):
        """The summary's stall counts equal the stalls recounted from the telemetry: runs of
        cycles that woke later than one period or follow periods the timer skipped (a gap in
        the sample times)."""
        for role in ("plant", "controller"):
            rows = rig.load_csv(os.path.join(out, role + ".csv"))
            t = [float(r["t_s"]) for r in rows]
            stalled = [float(r["latency_us"]) > 1000.0 or (i > 0 and t[i] - t[i - 1] > 1.5e-3)
                       for i, r in enumerate(rows)]
            runs = sum(1 for i, x in enumerate(stalled) if x and (i == 0 or not stalled[i - 1]))
            self.assertEqual(s["stalls"][role], runs, role)
            self.assertEqual(s["timing"][role]["late_over_1ms"],
                             sum(1 for r in rows if float(r["latency_us"]) > 1000.0), role)

    def test_realtime_backstepping(self):
        out, s = self.run_realtime("rt", [])
        self.assertEqual(s["mode"], "realtime")
        self.assertTrue(s["complete"])
        # Measured outside stall windows: p50 0.0011-0.0014 mm (lock-step: 0.0011), rms
        # 0.0016-0.0042 mm in runs with 10-80 stalls; p50 bound 0.004 mm. Without the
        # controller's compensation of the loop's timing the rms was 0.065 mm.
        self.assert_stall_free_tracking(s, 0.004e-3)
        self.assert_stalls_counted(out, s)
        for role in ("plant", "controller"):
            t = s["timing"][role]
            # 6 s at 1 kHz: 6000 periods, each run or skipped (and counted) after a stall:
            # measured 5982-5999 run in calm runs, 5995 + 5 skipped; the plant runs on a few
            # tens of periods until the controller has ended. Bound: 10 periods short, the
            # controller's last stall past its end (a count of run cycles alone, bound 5400,
            # moved with the machine: a loop skips the periods a stall took).
            self.assertGreaterEqual(t["cycles"] + t["skipped"], 5990, role)
            lat = t["wakeup_latency_us"]
            self.assertGreater(lat["p50"], 0)
            self.assertLessEqual(lat["p50"], lat["p99"])
            self.assertLessEqual(lat["p99"], lat["p999"])
            self.assertLessEqual(lat["p999"], lat["max"] + 1)
            self.assertEqual(s["telemetry"][role]["lost"], 0, role)
            self.assertTrue(s["realtime"][role]["pinned"], role)
        self.assertEqual(s["realtime"]["plant"]["core"], 1)
        self.assertEqual(s["realtime"]["controller"]["core"], 0)
        self.assertFalse(os.path.exists(rig.segment_path(rig.instance("rt"))))
        for role in ("plant", "controller"):  # the live scope's taps go with their processes
            self.assertFalse(os.path.exists(rig.segment_path(rig.instance("rt"))[:-len("wire")] +
                                            "scope-" + role))
        for f in ("config.toml", "plant.csv", "controller.csv", "events.log", "summary.json"):
            self.assertTrue(os.path.exists(os.path.join(out, f)), f)

    def test_realtime_plant_faster_than_controller(self):
        # The controller samples a quarter period after the plant: at its default half period
        # it would sample right on a 2 kHz plant's instants, sometimes just before the write
        # and sometimes just after, and could not know the sample's age.
        out, s = self.run_realtime("fast", ["plant.period_s=0.0005", "rig.controller_phase=0.25"])
        ratio = s["timing"]["plant"]["cycles"] / s["timing"]["controller"]["cycles"]
        self.assertAlmostEqual(ratio, 2.0, delta=0.1)
        # Measured outside stall windows: p50 0.0011-0.0013 mm; rms 0.0019-0.0024 mm, 0.0063 mm
        # in a run with 31 plant stalls (41 windows); p50 bound 0.004 mm.
        self.assert_stall_free_tracking(s, 0.004e-3)

    def test_realtime_free_clocks_with_drift(self):
        # The controller's clock runs 1000 ppm slow against the plant's (ten times a cheap
        # crystal): its sampling phase sweeps six periods in 6 s, so now and then a plant
        # sample comes and goes between two reads, and around each slip jitter makes a read
        # find the same sample twice. The heartbeat line's level and its own clock tell the
        # controller which: it holds its output on a sample it has seen, and acts on one that
        # follows a missed one.
        out, s = self.run_realtime("drift", ["wire.clock_error_ppm=1000"])
        c = rig.load_json(os.path.join(out, "controller_summary.json"))
        held, cycles = c["held_samples"], c["timing"]["cycles"]
        # A stall of either side makes the controller read one plant sample again and again
        # (held, one a period while the plant stalls), and so does a plant write late by less
        # than a stall, after our read though its instant had passed; outside the stall
        # windows and those, only the slips of the clocks do. Re-reads are the rows that read
        # the frame of the row before (the wire's sequence numbers and stamps: telemetry, for
        # this analysis; frame n is plant sample n - 1).
        ctrl_rows, plant_rows, stalls, calm = self.rows_outside_stalls(out)
        step = np.concatenate([[1], np.diff(ctrl_rows["sensor_seq"])])
        read_ns = summarize.instants_ns(ctrl_rows) + ctrl_rows["latency_us"] * 1e3
        after = np.minimum(np.searchsorted(plant_rows["k"], ctrl_rows["sensor_seq"]),
                           plant_rows.size - 1)  # the plant sample after the one read
        plant_late = ((summarize.instants_ns(plant_rows)[after] <= read_ns) &
                      (plant_rows["stamp_ns"][after] > read_ns))
        # And a read so late (by more than a quarter period: a burst of late wake-ups between
        # storms, not a stall, nor the jitter around a slip) that it found a plant sample of
        # after its own instant: the next read, on time, finds that sample again.
        read, known = self.plant_sample_read(ctrl_rows, plant_rows)
        ahead = (known & (ctrl_rows["latency_us"] > 250.0) &
                 (summarize.instants_ns(plant_rows)[read] > summarize.instants_ns(ctrl_rows)))
        after_ahead = np.concatenate([[False], ahead[:-1]])
        calm_reread = (step == 0) & calm
        calm_held = int(np.sum(calm_reread & ~plant_late & ~after_ahead))
        # A held row repeats the output of the row before exactly.
        same_u = np.concatenate([[False], np.diff(ctrl_rows["u_ma"]) == 0])
        slips = (step == 2) & calm
        slips_held = int(np.sum(slips & same_u))
        print(f"1000 ppm: {held} held samples in {cycles}, {calm_held} outside "
              f"{stalls.size} stall windows ({np.mean(calm) * 100:.0f} % of the run) and late "
              f"plant writes ({int(np.sum(calm_reread & plant_late))}) or reads ahead "
              f"({int(np.sum(calm_reread & ~plant_late & after_ahead))}); "
              f"{int(np.sum(slips))} reads after a missed sample there, {slips_held} held")
        # Measured outside stall windows: 4-16 (41-179 in all, 217 and 899 in heavy weather),
        # and in a CI run with 254 stall windows in 6 s 84, most of them behind late plant
        # writes, which the count now leaves out (in a run here 20 of 35 re-reads were); under
        # bursts of late wake-ups up to 0.6 ms between storms (host_weather) 79 more, most of
        # them behind reads ahead, which it leaves out too: then 6-36 in five runs (1-11 on a
        # calm machine);
        # bound 1 % of the samples, 60 (six slips, each read a few times around the edge under
        # wake-up jitter). Reads after a missed sample: measured 0 of 8 and 7 of 19 held (a
        # plant late by a quarter period before one is taken for a stall); by the level alone
        # every one; bound three quarters.
        self.assertGreater(int(np.sum(step == 2)), 0)
        self.assertLess(calm_held, 0.01 * cycles)
        self.assertLessEqual(4 * slips_held, 3 * int(np.sum(slips)))
        # The controller's own time ran 1000 ppm slow: its 6 s took 6.006 s of the plant's.
        # Each read's wake-up minus its own time is the clocks' offset, growing 1 ms a second,
        # plus the read's lateness, which is never negative: so the lower envelope (the 5th
        # percentile) of the first and of the last second, which a stall at either end does not
        # move (a CI run's first or last row late by 3.6 ms gave a span ratio of 1.0004).
        own = ctrl_rows["t_s"]
        offset = ctrl_rows["stamp_ns"] / 1e9 - own
        first, last = own < own[0] + 1.0, own > own[-1] - 1.0
        ratio = 1.0 + (np.percentile(offset[last], 5) - np.percentile(offset[first], 5)) / (
            np.mean(own[last]) - np.mean(own[first]))
        print(f"1000 ppm: the controller's time ran at {ratio:.6f} of the plant's")
        self.assertAlmostEqual(ratio, 1.001, delta=2e-4)
        # The controller knows its clock's rate error and tracks the drifting sampling phase:
        # measured outside stalls p50 0.0020 mm, rms 0.0033-0.0077 mm (100 ppm: 0.0029 mm);
        # p50 bound 0.006 mm.
        self.assert_stall_free_tracking(s, 0.006e-3)

    def test_realtime_triggered_by_the_plants_sample_pulse(self):
        # wire.sync = "triggered": each controller sample 200 us after the plant's heartbeat
        # edge, like a card with an external trigger; no rate error between the clocks.
        out, s = self.run_realtime("trig", ['wire.sync="triggered"', "wire.trigger_delay_us=200",
                                            "wire.clock_error_ppm=1000"])
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        # On the plant's clock whatever its own rate error (a plant catching up after a stall
        # triggers back to back, so the medians): a period apart, 200 us after each plant
        # sample (the age of the sensor frame it read; measured 200.5 us).
        steps = sorted(float(b["stamp_ns"]) - float(a["stamp_ns"]) for a, b in zip(rows, rows[1:]))
        ages = sorted(float(r["sensor_age_us"]) for r in rows)
        print(f"triggered: median interval {steps[len(steps) // 2] / 1e3:.1f} us, "
              f"median sample age {ages[len(ages) // 2]:.1f} us")
        self.assertAlmostEqual(steps[len(steps) // 2], 1e6, delta=2e3)
        self.assertAlmostEqual(ages[len(ages) // 2], 200.0, delta=10.0)
        # The controller's own time stays on the plant's samples: outside stall windows each
        # read's sample number (telemetry) less its own k is one constant. A plant sample
        # written more than half a period late gets a held sample of our own period first;
        # counting its late edge as the next sample put our time a period ahead for the rest
        # of the run (a CI run: rms 0.0309 mm, p99 0.13 mm outside stall windows); and a sample
        # written more than half a period late, counted for the nearest grid instant, was one
        # row off (33 of 2635 in a heavy run). A read that came so late after its trigger
        # (a wake-up 0.55-0.82 ms late, not a stall) that the plant had written its next sample
        # finds that one: it says nothing of own time, so it is left out and counted (a read
        # of a sample written after its trigger edge and half the trigger's delay: the plant's
        # write stamps, telemetry). Measured 0-1 rows off the constant in 4592-5191; under
        # bursts of lateness up to 0.6 ms between storms 8-11 in 1248-1520 (a CI run: 115 in
        # 1709, before such reads were left out), every one such a late read, and 0 of the
        # rest; bound 1 % of the rows. (A controller that read late every time would move the
        # median sample age, asserted above.)
        ctrl_rows, plant_rows, stalls, calm = self.rows_outside_stalls(out)
        read, known = self.plant_sample_read(ctrl_rows, plant_rows)
        newer = known & (plant_rows["stamp_ns"][read] >
                         summarize.instants_ns(ctrl_rows) - 0.5 * 200e3)
        offset = (ctrl_rows["k"] - ctrl_rows["sensor_seq"]).astype(int)[calm & ~newer]
        _, counts = np.unique(offset, return_counts=True)
        off_grid = int(offset.size - counts.max())
        print(f"triggered: {off_grid} of {offset.size} rows outside stall windows off the "
              f"plant's sample grid ({int(np.sum(calm & newer))} late reads of a newer sample "
              f"left out)")
        keep = os.environ.get("HIL_KEEP_RUNS")
        if keep and off_grid >= 0.01 * offset.size:
            import shutil
            shutil.copytree(out, os.path.join(keep, os.path.basename(out) + str(os.getpid())))
        self.assertLess(off_grid, 0.01 * offset.size)
        # Triggered sampling is more exposed than free clocks: an edge seen late (the
        # controller preempted while it watches the line) makes a late sample that the
        # controller cannot know is late. Measured outside stall windows: rms 0.0019-0.0020
        # mm, p50 0.0013-0.0014 mm, p99 0.0045-0.0047 mm (with 1-38 plant stalls); p50 bound
        # 0.004 mm; the rms and the p99 are reported.
        t = s["tracking"]
        print(f"triggered outside stalls: rms {t['steady_stall_free_rms_error_m'] * 1e3:.4f} mm, "
              f"p50 {t['steady_stall_free_p50_abs_error_m'] * 1e3:.4f} mm, "
              f"p99 {t['steady_stall_free_p99_abs_error_m'] * 1e3:.4f} mm")
        self.assert_stall_free_tracking(s, 0.004e-3)


if __name__ == "__main__":
    rig.main()
