#!/usr/bin/python3
"""A control law of its own on the rig: the example law built outside the tree against the
installed package (cmake --install, find_package(ehs_hil)) runs in lock-step with its own
signals in controller.csv; the rig's own laws run in real time with the law's step timed; a
broken library is refused by the controller with a message naming it; a law that throws in the
loop leaves the controller in its safe state, the run recorded to its end."""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

BUILD = os.path.dirname(rig.BIN)
TEST_LAWS = os.path.join(BUILD, "lib", "test_laws")


def steady_rms_mm(out):
    s = rig.summarize(out)
    return s, s["tracking"]["steady_rms_error_m"] * 1e3


class Laws(rig.RigTestCase):
    def run_ok(self, cmd, timeout=300):
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        self.assertEqual(r.returncode, 0, f"{' '.join(cmd)}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
        return r

    def test_a_law_built_outside_the_tree_runs_in_lockstep(self):
        prefix = self.path("prefix")
        self.run_ok(["cmake", "--install", BUILD, "--prefix", prefix])
        for f in ["include/ehs_hil/controller/law.hpp", "lib/cmake/ehs_hil/ehs_hilConfig.cmake",
                  "lib/libhil_control.a", "bin/controller"]:
            self.assertTrue(os.path.exists(os.path.join(prefix, f)), f)
        # The example's folder alone, as a user would have their law.
        src = self.path("my_law")
        shutil.copytree(os.path.join(rig.ROOT, "laws", "sliding_mode"), src)
        self.run_ok(["cmake", "-S", src, "-B", self.path("my_law_build"), "-DCMAKE_BUILD_TYPE=Release",
                     f"-DCMAKE_PREFIX_PATH={prefix}"])
        self.run_ok(["cmake", "--build", self.path("my_law_build"), "-j2"])
        library = self.path("my_law_build", "libsliding_mode.so")
        self.assertTrue(os.path.exists(library))
        out = self.path("run")
        r = rig.run_hil("sliding_mode", out, sets=[f'controller.law_library="{library}"'],
                        extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        self.assertEqual(list(rows[0].keys())[-3:], ["law_s", "law_u_eq_ma", "law_u_sw_ma"])
        self.assertTrue(any(float(x["law_s"]) != 0.0 for x in rows))
        s, rms = steady_rms_mm(out)
        print(f"sliding_mode built out of tree, lock-step: steady rms {rms:.4f} mm")
        # Measured 0.0020 mm (lock-step, seed 42); bound 0.003 mm. PID: 1.25 mm.
        self.assertLess(rms, 0.003)
        law = rig.load_json(os.path.join(out, "controller_summary.json"))["law"]
        self.assertEqual(law["name"], "sliding_mode")
        # And in real time, both processes pinned, from the same library.
        out, _, law = self.realtime_run("sliding_mode", [f'controller.law_library="{library}"'], 6)
        self.assertGreater(law["timed_steps"], 3000)
        self.assertEqual(law["faults"], 0)
        self.assertEqual(list(rig.load_csv(os.path.join(out, "controller.csv"))[0].keys())[-1],
                         "law_u_sw_ma")

    def realtime_run(self, law, extra_sets=(), duration=6):
        """A real-time run of the law's experiment; (out, summary, law section). A run the machine
        left less than 20 % of the steady window outside stall windows measured the machine:
        it is run again, at most twice, and the test skipped, saying so, if none was measurable."""
        for attempt in range(3):
            out = self.path(f"rt_{law}{attempt}")
            r = rig.run_hil(law, out, extra=["--duration", str(duration)],
                            sets=[f'rig.instance="{rig.instance("law" + law)}"'] + list(extra_sets))
            self.assertEqual(r.returncode, 0, r.stderr)
            s = rig.load_json(os.path.join(out, "summary.json"))
            if (s["tracking"]["steady_stall_free_fraction"] or 0.0) >= 0.2:
                return out, s, rig.load_json(os.path.join(out, "controller_summary.json"))["law"]
            print(f"{law}: the machine stalled through the steady window (stalls {s['stalls']}): run again")
        self.skipTest(f"{law}: the machine stalled all the time in three runs; the law not measured")

    def test_the_rigs_own_laws_run_in_real_time(self):
        for law, p50_bound_mm in (("sliding_mode", 0.02), ("adrc", 0.3)):
            out, s, lt = self.realtime_run(law)
            t = s["tracking"]
            print(f"{law}, real time: steady rms {t['steady_rms_error_m'] * 1e3:.4f} mm, "
                  f"p50 outside stalls {t['steady_stall_free_p50_abs_error_m'] * 1e3:.4f} mm; "
                  f"law step mean {lt['mean_us']:.2f} us, max {lt['max_us']:.1f} us, "
                  f"over budget {lt['over_budget']} of {lt['timed_steps']}")
            # Every period the law ran was timed (about 5800 of 6 s; a stall of the plant
            # leaves the safe state instead): at least half.
            self.assertGreater(lt["timed_steps"], 3000)
            self.assertEqual(lt["faults"], 0)
            # The median |e| outside stall windows, which a stall does not move: sliding mode
            # measured 0.0017 mm, bound 0.02 mm; ADRC measured 0.10-0.13 mm, bound 0.3 mm.
            self.assertLess(t["steady_stall_free_p50_abs_error_m"] * 1e3, p50_bound_mm)

    def test_a_scheduled_change_of_law_is_bumpless(self):
        """PID (Table 3) until 8 s, then, by a [[schedule]] entry, backstepping (Table 5) on the
        same run: the command continues at the switch, and the new law tracks as it does alone."""
        src = os.path.join(rig.ROOT, "config", "experiments", "backstepping_table5.toml")
        with open(src) as f:
            text = f.read()
        text = text.replace('plant_file = "../plant/table1.toml"',
                            f'plant_file = "{os.path.join(rig.ROOT, "config", "plant", "table1.toml")}"')
        text = text.replace('mode = "backstepping"', 'law = "pid"')
        text += '\n[[schedule]]\ntime_s = 8.0\nset = "controller.law=\\"backstepping\\""\n'
        exp = self.path("switch.toml")
        with open(exp, "w") as f:
            f.write(text)
        out = self.path("switch")
        r = rig.run_hil(exp, out, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        t = [float(x["t_s"]) for x in rows]
        u = [float(x["u_ma"]) for x in rows]
        phase = [x["phase"] for x in rows]
        i = phase.index(str(rig.PHASE["backstepping"]))  # the first backstepping sample
        self.assertAlmostEqual(t[i], 8.0, places=3)
        self.assertTrue(all(p == str(rig.PHASE["pid"]) for p in phase[1:i]))
        before = max(abs(u[k] - u[k - 1]) for k in range(1, i) if t[k] >= t[i] - 0.1)
        step = abs(u[i] - u[i - 1])
        after = [abs(x) for x in u[i:i + 500]]
        err = [float(x["error_measured_m"]) for x in rows if float(x["t_s"]) >= 15.0]
        rms = (sum(e * e for e in err) / len(err)) ** 0.5
        print(f"PID -> backstepping at 8 s: step {step:.3f} mA (largest in the 100 ms before "
              f"{before:.3f} mA), steady rms after {rms * 1e3:.4f} mm")
        # Measured: a step of 0.000 mA against 0.174 mA before (8.13 mA without the blend);
        # bound 3x the largest step before. No saturation in the 0.5 s after (measured none).
        self.assertLessEqual(step, 3 * before)
        self.assertLess(max(after), 10.0 - 1e-9)
        # Backstepping alone: 0.0083 mm of measured error from 15 s; bound 0.012 mm.
        self.assertLess(rms, 0.012e-3)

    def test_a_broken_library_is_refused_by_name(self):
        cases = [("abi", "built for law ABI version"), ("no_symbol", "has no symbol 'ehs_hil_law'"),
                 ("bad_key", "the range must be finite")]
        for fault, expect in cases:
            lib = os.path.join(TEST_LAWS, f"libfaulty_{fault}.so")
            r = subprocess.run([os.path.join(rig.BIN, "controller"), "--config",
                                rig.experiment("backstepping_table5"), "--out", self.path(fault),
                                "--set", 'controller.mode="faulty"',
                                "--set", f'controller.law_library="{lib}"'],
                               capture_output=True, text=True, timeout=30)
            self.assertEqual(r.returncode, 2, fault)
            self.assertIn(expect, r.stderr, fault)
            self.assertIn(lib, r.stderr, fault)

    def test_a_law_that_throws_leaves_the_safe_state_and_the_record(self):
        out = self.path("throws")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "3"],
                        sets=['controller.mode="faulty"',
                              f'controller.law_library="{os.path.join(TEST_LAWS, "libfaulty_throws.so")}"'])
        # Recorded to its end, but not a good run: the controller's own exit code and the
        # launcher's reason, so that a script or a sweep does not take it for one. (The launcher
        # exited 0 on such a run before; measured now: controller 5, launcher 1, exactly.)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("run_hil.sh: controller exited 5: the law threw at t = 1.000 s", r.stderr)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertEqual(s["exit_codes"], {"plant": 0, "controller": 5})
        self.assertIn("the law threw at t = 1.000 s", s["ending"]["controller"])
        self.assertIn("the law threw", s["crash"]["controller"]["error"])
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        self.assertAlmostEqual(float(rows[-1]["t_s"]), 2.999, places=3)  # recorded to the end
        after = [x for x in rows if float(x["t_s"]) >= 1.0]
        self.assertTrue(all(x["phase"] == str(rig.PHASE["safe"]) and float(x["u_ma"]) == 0.0 for x in after))
        self.assertTrue(any(float(x["u_ma"]) != 0.0 for x in rows if float(x["t_s"]) < 1.0))
        log = "\n".join(rig.log_lines(out, "controller"))
        self.assertIn("the law threw", log)
        self.assertEqual(rig.load_json(os.path.join(out, "controller_summary.json"))["law"]["faults"], 1)


if __name__ == "__main__":
    rig.main()
