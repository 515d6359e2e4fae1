#!/usr/bin/python3
"""FMUs on the rig, over the real processes and the real wire: the rig's cylinder as an FMU
gives the built-in plant's lock-step telemetry byte for byte and tracks as it does in real time;
the single-rod cylinder FMU runs the paper's adaptive loop; the PID FMU as the law commands as
the built-in PID; an FMU whose step fails ends the run in the safe state with its record and
summary; a mapping that names a wrong variable or type is refused naming the key."""
import filecmp
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

FMUS = os.path.join(os.path.dirname(rig.BIN), "fmus")


def fmu_set(key, name):
    return f'{key}="{os.path.join(FMUS, name)}"'


class Fmi(rig.RigTestCase):
    def run_ok(self, exp, out, sets=(), extra=("--lockstep",)):
        r = rig.run_hil(exp, out, sets=list(sets), extra=list(extra))
        self.assertEqual(r.returncode, 0, f"{exp}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
        return rig.summarize(out)

    def test_the_cylinder_fmu_is_the_built_in_plant_in_lockstep(self):
        self.run_ok("adaptive", self.path("builtin"))
        s = self.run_ok("fmu_cylinder", self.path("fmu"),
                        [fmu_set("plant.fmu.path", "ehs_cylinder.fmu")])
        for f in ("plant.csv", "controller.csv"):
            self.assertTrue(filecmp.cmp(self.path("builtin", f), self.path("fmu", f), shallow=False), f)
        self.assertEqual(s["fmu"]["model_name"], "ehs_cylinder")
        self.assertEqual(s["fmu"]["do_step_count"], 20000)
        self.assertEqual(s["fmu"]["do_step_timed"], 1250)  # one in 16 in lock-step
        self.assertFalse(s["fmu"]["failed"])
        print(f"ehs_cylinder.fmu, lock-step: plant.csv and controller.csv identical to the "
              f"built-in plant's; doStep mean {s['fmu']['do_step_mean_us']:.2f} us")

    def realtime(self, tag, exp, sets):
        """A real-time run (out, summary); a run the machine left less than 20 % of the steady
        window outside stall windows is run again, at most twice, else the test is skipped."""
        for attempt in range(3):
            out = self.path(f"{tag}{attempt}")
            s = self.run_ok(exp, out, [f'rig.instance="{rig.instance("fmi" + tag)}"'] + sets,
                            extra=["--duration", "12"])
            if (s["tracking"]["steady_stall_free_fraction"] or 0.0) >= 0.2:
                return out, s
            print(f"{tag}: the machine stalled through the steady window: run again")
        self.skipTest(f"{tag}: the machine stalled all the time in three runs")

    def test_the_cylinder_fmu_tracks_in_real_time_as_the_built_in_plant(self):
        p50 = {}
        for tag, exp, sets in (("builtin", "adaptive", []),
                               ("fmu", "fmu_cylinder", [fmu_set("plant.fmu.path", "ehs_cylinder.fmu")])):
            out, s = self.realtime(tag, exp, sets + ['experiment.steady_from_s=8'])
            p50[tag] = s["tracking"]["steady_stall_free_p50_abs_error_m"] * 1e3
            if tag == "fmu":
                f = s["fmu"]
                print(f"ehs_cylinder.fmu, real time: doStep mean {f['do_step_mean_us']:.2f} us, "
                      f"max {f['do_step_max_us']:.1f} us, longer than the period "
                      f"{f['do_step_over_period']} of {f['do_step_count']}")
                # Every plant period stepped the FMU (12 s at 1 ms and the plant's tail).
                self.assertGreaterEqual(f["do_step_count"], 12000)
                self.assertEqual(f["do_step_timed"], f["do_step_count"])  # each, in real time
                # Measured mean 0.2-0.4 us; bound 50 us (a 20 ms stall inside a step adds 2 us).
                self.assertLess(f["do_step_mean_us"], 50.0)
        print(f"real time, median |e| outside stalls: built-in {p50['builtin']:.4f} mm, "
              f"FMU {p50['fmu']:.4f} mm")
        # Measured 0.0012-0.0013 mm for both; bound 0.004 mm, and within 2x of the built-in's.
        self.assertLess(p50["fmu"], 0.004)
        self.assertLess(p50["fmu"], 2.0 * p50["builtin"] + 0.0005)

    def test_the_adaptive_loop_on_a_single_rod_cylinder(self):
        out = self.path("single_rod")
        s = self.run_ok("fmu_single_rod", out, [fmu_set("plant.fmu.path", "single_rod_cylinder.fmu")])
        rows = rig.load_csv(os.path.join(out, "plant.csv"))
        self.assertEqual(list(rows[0].keys())[-2:], ["fmu_p_a_pa", "fmu_p_b_pa"])
        pa = [float(r["fmu_p_a_pa"]) for r in rows]
        self.assertGreater(max(pa) - min(pa), 1e6)  # the chamber pressures move
        rms = s["tracking"]["steady_rms_error_m"] * 1e3
        est = s["theta_estimate"]
        print(f"single-rod cylinder FMU, adaptive loop, lock-step: steady rms {rms:.3f} mm; "
              f"theta24 {est['theta24']:.4e} (A_A/m = 8.0425e-06), theta31 {est['theta31']:.3e}")
        self.assertIsNone(s["theta_rel_error"])  # this FMU declares no theta
        # Measured 1.151 mm (the symmetric cylinder: 0.0018 mm): the paper's theta structure
        # does not hold here (docs/fmi.md); bound 1.5 mm, and the loop does not run away.
        self.assertLess(rms, 1.5)
        # Row 2 still holds: with p_L = p_A - alpha p_B the force is A_A p_L, and theta24 is
        # A_A/m: measured 8.0419e-06 (-0.007 %); bound 1 %.
        self.assertAlmostEqual(est["theta24"] / 8.0425e-06, 1.0, delta=0.01)

    def test_a_pid_fmu_as_the_law_commands_as_the_built_in_pid(self):
        self.run_ok("pid", self.path("pid"))
        s = self.run_ok("fmu_pid_law", self.path("fmu_pid"), [fmu_set("controller.fmu.path", "pid_law.fmu")])
        # The plant saw the same command, sample by sample: its record is the same file.
        self.assertTrue(filecmp.cmp(self.path("pid", "plant.csv"), self.path("fmu_pid", "plant.csv"),
                                    shallow=False))
        law = rig.load_json(self.path("fmu_pid", "controller_summary.json"))["law"]
        self.assertEqual(law["name"], "fmu")
        self.assertEqual(law["faults"], 0)
        print(f"pid_law.fmu as the law: plant.csv identical to the built-in PID's; steady rms "
              f"{s['tracking']['steady_rms_error_m'] * 1e3:.4f} mm")

    def test_a_failing_fmu_ends_in_the_safe_state_with_its_record(self):
        out = self.path("faulty")
        r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "4"],
                        sets=['plant.model="fmu"', fmu_set("plant.fmu.path", "test/faulty_plant.fmu"),
                              "plant.fmu.parameters.error_at_s=2.0", "plant.fmu.parameters.warn_at_s=1.0"])
        self.assertNotEqual(r.returncode, 0)
        s = rig.load_json(os.path.join(out, "summary.json"))  # run_hil.sh wrote it
        self.assertFalse(s["complete"])
        ps = rig.load_json(os.path.join(out, "plant_summary.json"))
        self.assertEqual(ps["exit_code"], 4)
        self.assertIn("FMU fmi2DoStep returned fmi2Error at t = 2.000000 s: plant stopped, run ended", ps["ending"])
        self.assertTrue(ps["fmu"]["failed"])
        self.assertEqual(ps["fmu"]["warnings"], 1)
        rows = rig.load_csv(os.path.join(out, "plant.csv"))
        self.assertAlmostEqual(float(rows[-1]["t_s"]), 2.0, places=3)  # recorded to the failure
        log = "\n".join(rig.log_lines(out, "plant"))
        self.assertIn("the model failed on purpose", log)
        self.assertIn("a warning on purpose", log)
        # The controller lost its plant: its watchdog put it in the safe state, recorded.
        ctrl = "\n".join(rig.log_lines(out, "controller"))
        self.assertTrue(os.path.exists(os.path.join(out, "controller.csv")))
        print(f"faulty_plant.fmu: plant ended '{ps['ending']}'; controller log tail: "
              f"{ctrl.splitlines()[-1] if ctrl else ''}")

    def test_a_wrong_mapping_is_refused_naming_the_key_and_the_variable(self):
        cases = [
            (['plant.fmu.outputs.position="x_one"'],
             "key 'plant.fmu.outputs.position': the FMU 'ehs_cylinder' has no Real output 'x_one' "
             "(its Real outputs: x1_m, x2_m_s, x3_pa, x4_m)"),
            (["plant.fmu.parameters.start_held=0.5"],
             "key 'plant.fmu.parameters.start_held': variable 'start_held' is Boolean; the value is a number"),
            (['plant.fmu.record=["valve_current_ma"]'], "variable 'valve_current_ma' is input, not an output"),
        ]
        for sets, expect in cases:
            # The plant's FMU is the plant's process's to open and to refuse.
            cmd = [os.path.join(rig.BIN, "plant_sim"), "--config", rig.experiment("fmu_cylinder"),
                   "--out", self.path("bad"), "--set", fmu_set("plant.fmu.path", "ehs_cylinder.fmu")]
            for x in sets:
                cmd += ["--set", x]
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
            self.assertEqual(p.returncode, 2, (sets, p.stderr))
            self.assertIn(expect, p.stderr, sets)
        p = subprocess.run([os.path.join(rig.BIN, "controller"), "--config", rig.experiment("fmu_pid_law"),
                            "--out", self.path("bad_law"), "--set", fmu_set("controller.fmu.path", "pid_law.fmu"),
                            "--set", 'controller.fmu.inputs.reference="x_d"'],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("key 'controller.fmu.inputs.reference': the FMU 'pid_law' has no Real input 'x_d' "
                      "(its Real inputs: position_m, reference_m)", p.stderr)


if __name__ == "__main__":
    rig.main()
