#!/usr/bin/python3
"""Many axes through the real processes, in lock-step: the two-actuator beam and the six-axis
Stewart platform (config/experiments/beam.toml, stewart.toml), each actuator its own Eq. 1-7
cylinder on one rigid body, its four sensors and its valve through the wire. The coupled law
tracks as single-axis backstepping does; with the payload off the centre the decentralised law
(the paper's backstepping per leg) is far worse and the coupled one is not. Bad rigs and tables
are refused by key before anything starts; a pose the coupled law finds singular puts the rig
in its safe state with an event."""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402


def worst_leg_mm(out):
    axes = rig.summarize(out)["axes"]
    return max(v["steady_rms_error_m"] for v in axes["legs"].values()) * 1e3, axes


class MultiAxis(rig.RigTestCase):
    def run_case(self, exp, name, sets):
        out = self.out(name)
        r = rig.run_hil(exp, out, sets=sets, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        worst, axes = worst_leg_mm(out)
        print(f"{exp} {name}: worst leg {worst:.4f} mm rms, pose "
              + ", ".join(f"{k} {v['steady_rms_error']:.3g}" for k, v in axes["pose"].items()))
        return worst, axes

    def test_beam_coupled_law_tracks_and_wins_with_the_payload_off_the_centre(self):
        off = ["plant.body.centre_of_mass_m=[0.3, 0.0, 0.0]"]
        decentral, _ = self.run_case("beam", "decentral", [])
        coupled, axes = self.run_case("beam", "coupled", ["controller.law=beam_coupled"])
        decentral_off, _ = self.run_case("beam", "decentral_off", off)
        coupled_off, _ = self.run_case(
            "beam", "coupled_off", off + ["controller.law=beam_coupled",
                                          "controller.beam_coupled.centre_x_m=0.3"])
        # Measured 0.0029 mm (single-axis backstepping_table5: 0.0018 mm); bound 0.0045 mm.
        self.assertLess(coupled, 0.0045)
        # Measured 0.0196 mm; bound 0.03 mm.
        self.assertLess(decentral, 0.03)
        self.assertEqual(set(axes["pose"]), {"z", "pitch"})
        # Off the centre: measured 0.0061 mm coupled (bound 0.009 mm), 1.185 mm decentralised,
        # a ratio of 195 (bound 50).
        self.assertLess(coupled_off, 0.009)
        self.assertGreater(decentral_off / coupled_off, 50.0)

    def test_stewart_platform_heave_and_roll(self):
        both = ["controller.stewart_backstepping.d_roll=1.0", "controller.stewart_coupled.d_roll=1.0"]
        off = ["plant.body.centre_of_mass_m=[0.2, 0.1, 0.0]"]
        coupled, axes = self.run_case("stewart", "coupled", both + ["controller.law=stewart_coupled"])
        decentral_off, _ = self.run_case("stewart", "decentral_off", both + off)
        coupled_off, _ = self.run_case(
            "stewart", "coupled_off",
            both + off + ["controller.law=stewart_coupled", "controller.stewart_coupled.centre_x_m=0.2",
                          "controller.stewart_coupled.centre_y_m=0.1"])
        self.assertEqual(len(axes["legs"]), 6)
        self.assertEqual(len(axes["pose"]), 6)
        # Measured 0.0017 mm (heave and roll together); bound 0.0026 mm.
        self.assertLess(coupled, 0.0026)
        # Off the centre: measured 0.0020 mm coupled (bound 0.003 mm), 0.271 mm decentralised
        # (a ratio of 136; bound 40).
        self.assertLess(coupled_off, 0.003)
        self.assertGreater(decentral_off / coupled_off, 40.0)
        # The pose follows: heave and roll each within 0.01 mm / 0.01 mrad (measured 0.0008 mm,
        # 0.0027 mrad).
        self.assertLess(axes["pose"]["z"]["steady_rms_error"], 1e-5)
        self.assertLess(axes["pose"]["roll"]["steady_rms_error"], 1e-5)

    def test_the_recording_has_a_channel_per_axis_and_the_pose(self):
        from recordings import mcap_columns, read_mcap
        out = self.out("recorded")
        r = rig.run_hil("stewart", out, extra=["--lockstep"],
                        sets=["experiment.duration_s=2", 'rig.recordings=["csv", "mcap"]'])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        plant = read_mcap(os.path.join(out, "plant.mcap"))
        ctrl = read_mcap(os.path.join(out, "controller.mcap"))
        legs = [f"a{i}" for i in range(1, 7)]
        for data, side in ((plant, "plant"), (ctrl, "controller")):
            topics = set(data["channels"])
            for leg in legs:
                self.assertIn(f"/{side}/axis_{leg}", topics)
        self.assertIn("/plant/pose", plant["channels"])
        columns, units = mcap_columns(ctrl)
        self.assertEqual(units["sensor_load_pressure_a4"], "Pa")
        self.assertEqual(units["command_valve_current_a6"], "mA")
        columns, units = mcap_columns(plant)
        self.assertEqual(len(columns["pose_z"]), 2000)
        self.assertEqual(units["pose_roll"], "rad")

    def test_the_platform_as_an_fmu_is_the_built_in_plant(self):
        # stewart_platform.fmu, built from the same sources, through plant.model = "fmu": the
        # plant's outputs are the built-in plant's bit for bit, so the controller sees the same
        # samples and computes the same commands. Its first valve is the FMU plant's valve input,
        # which controller.csv records as u_ma (6 decimals) instead of command_valve_current_a1.
        runs = {}
        for exp in ("stewart", "fmu_stewart"):
            out = self.out(exp)
            r = rig.run_hil(exp, out, extra=["--lockstep"],
                            sets=["experiment.duration_s=5", "controller.law=stewart_coupled"])
            self.assertEqual(r.returncode, 0, r.stderr[-2000:])
            runs[exp] = (rig.load_csv(os.path.join(out, "plant.csv")),
                         rig.load_csv(os.path.join(out, "controller.csv")))
        (pa, ca), (pb, cb) = runs["stewart"], runs["fmu_stewart"]
        self.assertEqual(len(pa), 5000)
        outputs = [c for c in pa[0] if c.startswith(("position_", "velocity_", "load_pressure_",
                                                     "spool_", "force_", "pose_"))]
        self.assertEqual(len(outputs), 36)
        differing = sum(1 for x, y in zip(pa, pb) for c in outputs
                        if ("fmu_" + c) in y and x[c] != y["fmu_" + c])
        self.assertEqual(differing, 0)
        self.assertEqual(sum(1 for c in outputs if "fmu_" + c in pb[0]), 30)  # 24 read, 6 pose
        common = [c for c in ca[0] if c in cb[0] and c != "u_ma"]
        self.assertGreater(len(common), 60)
        self.assertEqual(sum(1 for x, y in zip(ca, cb) for c in common if x[c] != y[c]), 0)
        # u_ma's 6 decimals: measured 5.0000000007e-7 (half a unit of the last digit, and the
        # two texts' parsing); bound 5.01e-7
        worst = max(abs(float(x["command_valve_current_a1"]) - float(y["u_ma"]))
                    for x, y in zip(ca, cb))
        self.assertLessEqual(worst, 5.01e-7)

    def test_the_fmus_description_under_another_master(self):
        # The tests' own FMI master (fmi_master.py), not the rig's importer: the standard's
        # rules, the units, the dependencies, a step from the held start pose.
        from fmi_master import OK, Fmu
        f = Fmu(os.path.join(os.path.dirname(rig.BIN), "fmus", "stewart_platform.fmu"))
        self.addCleanup(f.close)
        md = f.md
        self.assertEqual(md.problems(), [])
        self.assertEqual(len(md.outputs), 36)
        self.assertTrue(all(o.get("dependencies") == "" for o in md.outputs))
        self.assertEqual(md.by_name["valve_current_a3"]["unit"], "mA")
        self.assertEqual(md.by_name["pose_roll"]["unit"], "rad")
        self.assertEqual(md.by_name["load_pressure_a6"]["unit"], "Pa")
        self.assertAlmostEqual(float(md.units["deg"]["factor"]), 3.141592653589793 / 180, places=15)
        i = f.instantiate()
        self.assertEqual(i.setup(0.0), OK)
        self.assertEqual(i.enter_init(), OK)
        self.assertEqual(i.exit_init(), OK)
        st, held = i.get(["load_pressure_a1", "pose_z"])
        self.assertEqual(st, OK)
        # Held at home: each leg's share of 600 kg (1.15 kN; measured 2.355 MPa), no heave.
        self.assertAlmostEqual(held[0] / 1e6, 2.355, delta=0.01)
        self.assertEqual(held[1], 0.0)
        self.assertEqual(i.step(0.0, md.step_size), OK)
        self.assertEqual(i.terminate(), OK)
        i.free()

    def test_the_identifier_runs_per_axis_and_finds_the_leg_that_differs(self):
        # stewart_identification: an identifier per actuator under a two-tone heave; leg a3's
        # bulk modulus 20 % low, which moves its theta31..33 (4 beta / V_t) and no other leg's.
        out = self.out("per_axis")
        r = rig.run_hil("stewart_identification", out, extra=["--lockstep"],
                        sets=["plant.legs.a3.bulk_modulus_pa=1.36e9"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        axes = rig.load_json(os.path.join(out, "summary.json"))["identification_axes"]
        self.assertEqual(sorted(axes), [f"a{i}" for i in range(1, 7)])
        true = {"theta31": 6.6652029738561043e10, "theta32": 372.33690709212374,
                "theta33": 8.8794377564046738e10, "theta41": 20.0, "theta42": 3e-4}
        worst3 = worst4 = 0.0
        for leg, est in axes.items():
            self.assertGreater(est["updates"], 59000)
            scale = 0.8 if leg == "a3" else 1.0
            for k, v in true.items():
                rel = abs(est[k] / (v * (scale if k < "theta4" else 1.0)) - 1.0)
                if k < "theta4":
                    worst3 = max(worst3, rel)
                else:
                    worst4 = max(worst4, rel)
        print(f"per axis: theta31..33 within {100 * worst3:.3f} %, theta41..42 within "
              f"{100 * worst4:.4f} % of each leg's own")
        # Measured 0.63 % (bound 1 %) and 0.002 % (bound 0.01 %).
        self.assertLess(worst3, 0.01)
        self.assertLess(worst4, 1e-4)
        # The leg that differs, against the others: measured 0.7981 of their mean theta31.
        others = [axes[leg]["theta31"] for leg in axes if leg != "a3"]
        ratio = axes["a3"]["theta31"] / (sum(others) / len(others))
        self.assertAlmostEqual(ratio, 0.8, delta=0.008)

    def refused(self, role, exp, sets, expect):
        exe = os.path.join(rig.BIN, "plant_sim" if role == "plant" else "controller")
        cmd = [exe, "--config", exp, "--out", self.path("refused")]
        for s in sets:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
        self.assertNotEqual(r.returncode, 0, (sets, r.stderr))
        self.assertLess(r.returncode, 128, f"crashed: {sets}")
        self.assertIn(expect, r.stderr, sets)
        self.assertFalse(os.path.exists(os.path.join(self.path("refused"), "plant.csv")))

    def table_without(self, name):
        """stewart.toml with the signal `name` taken out of its table."""
        with open(rig.experiment("stewart")) as f:
            text = f.read().replace('"../plant/', '"' + os.path.join(rig.ROOT, "config", "plant") + "/")
        text, n = re.subn(r'\[\[signals\]\]\nname = "' + name + r'"\n(?:[^\[\n].*\n)*', "", text)
        self.assertEqual(n, 1)
        path = self.path(f"without_{name}.toml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_bad_rigs_are_refused_by_key_before_anything_starts(self):
        stewart = rig.experiment("stewart")
        for role in ("plant", "controller"):
            # A start pose beyond a leg's stroke.
            self.refused(role, stewart, ["plant.start_pose=[0, 0, 0.2, 0, 0, 0]"],
                         "key 'plant.start_pose': leg 'a1' would be 0.174122 m from its middle, "
                         "beyond its stroke of +-0.150000 m (plant.legs.a1.limits.stroke_m)")
            # A geometry that cannot hold its start pose: every leg vertical.
            self.refused(role, stewart, ["plant.geometry.platform_radius_m=1.0",
                                         "plant.geometry.platform_spread_deg=15"],
                         "key 'plant.start_pose': a singular pose")
            self.refused(role, stewart, ["plant.legs.a9.bulk_modulus_pa=1e9"],
                         "key 'plant.legs.a9': no leg 'a9' in this geometry (its legs: a1, a2,")
            self.refused(role, stewart, ["plant.legs.a4.bulk_modulus_pa=-1"],
                         "key 'plant.legs.a4.bulk_modulus_pa': -1.000000 is out of range")
            # Five valves for six actuators.
            self.refused(role, self.table_without("valve_current_a6"), [],
                         "5 valve commands for 6 actuators: no command signal has sink "
                         "'valve_current_a6' (plant.legs.a6)")
        # An axis without its signals: the law reads a leg the table lacks.
        self.refused("controller", self.table_without("position_a3"), [],
                     "reads sensor 'position_a3' [m], which the signal table does not have")
        # Identification per axis on a table without axes.
        self.refused("controller", rig.experiment("backstepping_table5"),
                     ["controller.identification.per_axis=true"],
                     "key 'controller.identification.per_axis': the signal table has no axis")
        # A geometry the law's own view finds singular at home.
        self.refused("controller", stewart,
                     ["controller.law=stewart_coupled", "controller.stewart_coupled.singular_below=0.5"],
                     "the geometry is singular at home")

    def test_a_singular_pose_on_the_path_ends_in_the_safe_state_with_an_event(self):
        # The coupled law's threshold just below the platform's Hadamard ratio at home (0.1728):
        # the first pose below it stops the law, the rig's safe state holds to the end.
        out = self.out("singular")
        r = rig.run_hil("stewart", out, extra=["--lockstep"],
                        sets=["controller.law=stewart_coupled",
                              "controller.stewart_coupled.singular_below=0.172"])
        self.assertNotEqual(r.returncode, 0)
        s = rig.load_json(os.path.join(out, "summary.json"))
        self.assertIn("non-finite current", s["ending"]["controller"])
        events = open(os.path.join(out, "events.log")).read()
        self.assertIn("the law returned a non-finite current: safe output 0 mA", events)
        rows = rig.load_csv(os.path.join(out, "controller.csv"))
        late = [r for r in rows if float(r["t_s"]) > 1.0]
        self.assertTrue(all(float(r["command_valve_current_a1"]) == 0.0 for r in late))


if __name__ == "__main__":
    rig.main()
