#!/usr/bin/env python3
"""Laws that name their signals (law interface version 2) through the real processes, in
lock-step, on the single-rod cylinder's FMU: backstepping on both chamber pressures with the full
sensor set, the same law with an observer on position and the pressures only, a rig law on a
table without the signals it reads refused by name, and a sensor no law reads left unjudged."""
import hashlib
import math
import os

import hil_rig as rig


def md5(path):
    with open(path, "rb") as f:
        return hashlib.md5(f.read()).hexdigest()


def column(rows, key):
    return [float(r[key]) for r in rows]


class SignalLaws(rig.RigTestCase):
    def absolute(self, name):
        # An experiment's text with its relative paths made absolute (for a copy elsewhere).
        with open(rig.experiment(name)) as f:
            text = f.read()
        for rel in ("../plant/table1.toml", "../../build/fmus/single_rod_cylinder.fmu"):
            text = text.replace(f'"{rel}"', '"' + os.path.normpath(os.path.join(rig.EXPERIMENTS, rel)) + '"')
        return text

    def lockstep(self, name, out, sets=()):
        r = rig.run_hil(rig.experiment(name), out, sets=sets, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        return rig.load_json(os.path.join(out, "summary.json"))

    def steady_rms(self, name, out):
        rms = self.lockstep(name, out)["tracking"]["steady_rms_error_m"]
        print(f"{name}: steady rms {rms * 1e3:.4f} mm")
        return rms

    def test_single_rod_backstepping_on_both_pressures_tracks_the_papers_sine(self):
        out = self.out("pressures")
        rms = self.steady_rms("single_rod_pressures", out)
        # Measured 0.0020 mm (the paper's adaptive loop on the symmetric plant: 0.0018 mm; the
        # paper's loop on this FMU: 1.151 mm); bound 0.0030 mm.
        self.assertLess(rms, 0.0030e-3)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        # No load-pressure sensor in the table: its column says so; the pressures are read.
        self.assertTrue(all(math.isnan(v) for v in column(rows, "x3_pa")))
        self.assertIn("sensor_p_a", rows[0])
        self.assertEqual(list(rows[0])[-5:-2], ["law_z1_m", "law_spool_demand_m", "law_force_error_n"])

    def test_the_observer_law_tracks_on_position_and_pressures_only(self):
        out = self.out("observer")
        rms = self.steady_rms("single_rod_observer", out)
        # Measured 0.0078 mm; bound 0.012 mm.
        self.assertLess(rms, 0.012e-3)
        c = rig.load_csv(os.path.join(out, "controller.csv"))
        p = rig.load_csv(os.path.join(out, "plant.csv"))
        steady = [i for i, r in enumerate(c) if float(r["t_s"]) >= 10.0]
        err = [float(c[i]["law_velocity_m_s"]) - float(p[i]["x2_m_s"]) for i in steady]
        v_rms = math.sqrt(sum(e * e for e in err) / len(err))
        print(f"observed velocity against the plant's: {v_rms * 1e3:.3f} mm/s rms")
        # Measured 1.52 mm/s rms (of 111 mm/s rms); bound 2.5 mm/s.
        self.assertLess(v_rms, 2.5e-3)
        for key in ("x2_m_s", "x4_m", "load_force_n"):
            self.assertTrue(all(math.isnan(v) for v in column(c, key)), key)

    def test_an_accelerometer_and_a_load_cell_of_the_fmu_reach_the_controller(self):
        out, base = self.out("sensors"), self.out("base")
        self.lockstep("fmu_single_rod_sensors", out)
        self.lockstep("single_rod_pressures", base)
        p = rig.load_csv(os.path.join(out, "plant.csv"))
        c = rig.load_csv(os.path.join(out, "controller.csv"))
        q = rig.load_csv(os.path.join(base, "plant.csv"))
        # Two more sensors change nothing of the run: the plant's state columns as without them.
        self.assertEqual([r["x1_m"] for r in p], [r["x1_m"] for r in q])
        # Each read through the wire against the FMU's value of the same sample, after the
        # start's transient (13 m/s^2 for 10 ms, beyond the accelerometer's +-10 m/s^2: clipped,
        # and not judged, for no law reads it). Measured 1.08 LSB rms, at most 4.5 LSB, both
        # signals (the ADC's 1 LSB rms of noise and its quantization); bounds 1.3 and 6 LSB.
        for sensor, fmu, span in (("sensor_acceleration", "fmu_acceleration_m_s2", 20.0),
                                  ("sensor_rod_force", "fmu_rod_force_n", 40000.0)):
            lsb = span / 65535
            d = [float(a[sensor]) - float(b[fmu]) for a, b in zip(c, p) if float(a["t_s"]) >= 0.5]
            rms = math.sqrt(sum(x * x for x in d) / len(d)) / lsb
            worst = max(abs(x) for x in d) / lsb
            print(f"{sensor}: {rms:.2f} LSB rms, at most {worst:.1f} LSB off the FMU's value")
            self.assertLess(rms, 1.3)
            self.assertLess(worst, 6.0)

    def test_a_second_command_in_metres_reaches_its_fmu_input_saturated_at_its_span(self):
        # The test law two_commands writes the valve current (0) and a spool command in metres
        # (the single-rod FMU's spool_setpoint_m input) from a P law on the position error.
        text = self.absolute("single_rod_pressures")
        text = text.replace('law = "single_rod_backstepping"\n[controller.single_rod_backstepping]\n'
                            'k = [100.0, 100.0, 200.0, 200.0]',
                            'law = "two_commands"\nlaw_library = "' +
                            os.path.join(os.path.dirname(rig.BIN), "lib", "test_laws", "libtwo_commands.so") + '"')
        text += ('[[signals]]\nname = "spool_command"\ndirection = "command"\nunit = "m"\n'
                 'span = [-1.0e-4, 1.0e-4]\nsink = "spool_setpoint_m"\n')
        # Its gain from a data file beside the experiment: a path key, relative to the file.
        text += '[controller.two_commands]\ngain_file = "gain.txt"\n'
        exp = self.path("two.toml")
        with open(exp, "w") as f:
            f.write(text)
        out = self.out("two")
        r = rig.run_hil(exp, out, extra=["--lockstep"])
        self.assertNotEqual(r.returncode, 0)  # no such file: the law refuses to start
        self.assertIn("gain_file '" + self.path("gain.txt") + "' holds no number", r.stderr)
        with open(self.path("gain.txt"), "w") as f:
            f.write("0.05\n")
        r = rig.run_hil(exp, out, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        with open(os.path.join(out, "config.toml")) as f:  # resolved where it was found
            self.assertIn("gain_file = '" + self.path("gain.txt") + "'", f.read())
        c = rig.load_csv(os.path.join(out, "controller.csv"))
        p = rig.load_csv(os.path.join(out, "plant.csv"))
        cmd = column(c, "command_spool_command")
        # Saturated at its own span (1e-4 m), not at the valve's 10: the law asks up to 1.3e-4.
        asked = max(abs(0.05 * v) for v in column(c, "law_error_m"))
        self.assertGreater(asked, 1.2e-4)
        self.assertEqual(max(abs(v) for v in cmd), 1.0e-4)
        self.assertTrue(all(float(r["u_ma"]) == 0.0 for r in c))
        # The FMU's input as set, two rows later (the plant applies the command written before
        # its sample, and records an FMU variable as it was before the step): measured 1.08 LSB
        # rms, at most 5.4 LSB off the command written; bounds 1.3 and 7 LSB.
        lsb = 2.0e-4 / 65535
        d = [float(p[k + 2]["fmu_spool_setpoint_m"]) - cmd[k] for k in range(len(c) - 2)]
        rms = math.sqrt(sum(x * x for x in d) / len(d)) / lsb
        print(f"spool command through the wire: {rms:.2f} LSB rms, at most "
              f"{max(abs(x) for x in d) / lsb:.1f} LSB off")
        self.assertLess(rms, 1.3)
        self.assertLess(max(abs(x) for x in d) / lsb, 7.0)

    def test_the_tracking_figures_are_of_what_the_law_declares_it_tracks(self):
        # The test law pressure_tracker holds p_a at a reference of its own (a key, 8 MPa) and
        # declares both: controller.csv's x_d_m is its reference, error_measured_m its error
        # on p_a, and the summary's tracking figures compare x_d_m with the FMU's true p_a.
        out = self.out("pressure")
        lib = os.path.join(os.path.dirname(rig.BIN), "lib", "test_laws", "libpressure_tracker.so")
        s = self.lockstep("single_rod_pressures", out,
                          sets=["controller.law=pressure_tracker", f'controller.law_library="{lib}"'])
        t = s["tracking"]
        self.assertEqual(t["output"], "p_a")
        c = rig.load_csv(os.path.join(out, "controller.csv"))
        p = rig.load_csv(os.path.join(out, "plant.csv"))
        self.assertTrue(all(r["x_d_m"] == r["law_reference_pa"] for r in c))
        # The measured error is on the law's read of p_a.
        worst = max(abs(float(r["x_d_m"]) - float(r["sensor_p_a"]) - float(r["error_measured_m"]))
                    for r in c)
        self.assertLess(worst, 1.0)  # Pa: the CSV's nine digits of 8e6
        # The steady RMS, computed here from the CSV files row by row, is the summary's (which
        # takes p_a at the controller's instants and leaves out the rows past the plant's run):
        # measured 8.5e-5 apart, relatively; bound 1e-3. A figure of the position would be
        # some micrometres, not megapascals.
        steady = [(float(a["x_d_m"]) - float(b["fmu_p_a_pa"]))
                  for a, b in zip(c, p) if float(a["t_s"]) >= 10.0]
        rms = math.sqrt(sum(e * e for e in steady) / len(steady))
        print(f"pressure_tracker: steady rms {t['steady_rms_error_m']:.6g} Pa (from the CSV {rms:.6g})")
        self.assertLess(abs(rms - t["steady_rms_error_m"]) / rms, 1e-3)
        self.assertGreater(t["steady_rms_error_m"], 1e3)

    def test_a_law_on_a_table_without_its_signals_is_refused_by_name(self):
        out = self.out("refused")
        r = rig.run_hil(rig.experiment("single_rod_observer"), out,
                        sets=["controller.law=pid"], extra=["--lockstep"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("controller.law 'pid': law 'pid' reads sensor 'velocity' [m/s], which the "
                      "signal table does not have (its sensors: position [m], p_a [Pa], p_b [Pa])",
                      r.stderr)

    def test_an_fmu_law_reads_the_signals_it_is_mapped_to(self):
        # The PID FMU mapped to position and the reference runs on the reduced table (no
        # velocity, spool or load cell): its claims are its mapping. Mapped to a signal the
        # table lacks, it is refused by name.
        fmu = ["controller.law=fmu",
               'controller.fmu.path="' + os.path.join(os.path.dirname(rig.BIN), "fmus", "pid_law.fmu") + '"',
               'controller.fmu.inputs.reference="reference_m"']
        out = self.out("fmu")
        s = self.lockstep("single_rod_observer", out, sets=fmu + ['controller.fmu.inputs.position="position_m"'])
        rms = s["tracking"]["steady_rms_error_m"]
        print(f"the PID FMU on position alone: steady rms {rms * 1e3:.3f} mm")
        # Measured 2.009 mm (the paper's PID on the symmetric plant: 1.251 mm); bound 3 mm.
        self.assertLess(rms, 3.0e-3)
        r = rig.run_hil(rig.experiment("single_rod_observer"), self.out("fmu_refused"),
                        sets=fmu + ['controller.fmu.inputs.velocity="position_m"'], extra=["--lockstep"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("law 'fmu' reads sensor 'velocity', which the signal table does not have", r.stderr)

    def test_a_sensor_no_law_reads_is_not_judged(self):
        # The observer's table with a dead velocity sensor (a constant beyond its span:
        # saturated, one code): the law does not read it, so the guard does not judge it (the
        # paper's five were all judged before law interface version 2), and the run is the run
        # without it (plant.csv byte-identical: each card channel has its own noise stream).
        text = self.absolute("single_rod_observer")
        dead = '[[signals]]\nname = "velocity"\ndirection = "sensor"\nconstant = 5.0\n'
        at = text.index('[[signals]]\nname = "valve_current"')
        exp = self.path("with_dead.toml")
        with open(exp, "w") as f:
            f.write(text[:at] + dead + text[at:])
        base, mine = self.out("base"), self.out("dead")
        self.lockstep("single_rod_observer", base)
        r = rig.run_hil(exp, mine, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        s = rig.load_json(os.path.join(mine, "summary.json"))
        self.assertEqual(s["safe_state_events"]["controller"], 0)
        self.assertEqual(md5(os.path.join(mine, "plant.csv")), md5(os.path.join(base, "plant.csv")))
        rows = rig.load_csv(os.path.join(mine, "controller.csv"))
        # At the span's end (2 m/s), the ADC's noise clipped there: measured within 5 LSB, 69 %
        # of the samples at the end code itself.
        lsb = 4.0 / 65535
        self.assertTrue(all(float(r["x2_m_s"]) > 2.0 - 6 * lsb for r in rows))
        self.assertGreater(sum(float(r["x2_m_s"]) == 2.0 for r in rows), len(rows) // 2)

if __name__ == "__main__":
    rig.main()
