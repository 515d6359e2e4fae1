#!/usr/bin/python3
"""The rig's exported FMUs under a master that is not the rig's importer (fmi_master.py, written
from the FMI 2.0 standard's text): each description keeps the standard's rules (element order,
the causality/variability/initial table, units defined and used, model structure) and declares
its outputs free of direct feedthrough and its currents in mA; each FMU loads, initialises,
steps and terminates without a log message; what it computes at initialisation reads the same
in Initialization Mode as after it; a call the state machine forbids is refused; and
ehs_cylinder.fmu, stepped by this master with the commands of a lock-step run of the rig,
reproduces the rig's plant.csv."""
import csv
import os
import subprocess
import sys
import tempfile
import tomllib
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402
from fmi_master import ERROR, OK, Fmu  # noqa: E402

FMUS = os.path.join(os.path.dirname(rig.BIN), "fmus")
# For each FMU: the start values to set in Initialization Mode, and what is computed from them.
CASES = {
    "ehs_cylinder": ({"load_base_n": 1000.0},
                     ["x1_m", "x2_m_s", "x3_pa", "x4_m", "theta21", "theta31", "theta33", "theta42"]),
    "single_rod_cylinder": ({"load_force_n": 500.0}, ["x1_m", "p_a_pa", "p_b_pa", "area_ratio"]),
    "pid_law": ({"position_m": 0.0, "reference_m": 0.001}, ["valve_current_ma"]),
}


class FmuUnderAnotherMaster(unittest.TestCase):
    def fmu(self, name):
        f = Fmu(os.path.join(FMUS, name + ".fmu"))
        self.addCleanup(f.close)
        return f

    def test_descriptions_keep_the_standards_rules_and_declare_units_and_dependencies(self):
        for name in CASES:
            md = self.fmu(name).md
            self.assertEqual(md.problems(), [], name)
            # Outputs are states or a sampled law's command: none depends on an input.
            self.assertTrue(md.outputs and all(o.get("dependencies") == "" for o in md.outputs), name)
            reals = [v for v in md.variables if v["type"] == "Real"]
            with_unit = [v for v in reals if v["unit"]]
            print(f"{name}: {len(with_unit)} of {len(reals)} Real variables with a unit, "
                  f"units {sorted(md.units)}")
            current = md.by_name["valve_current_ma"]
            self.assertEqual(current["unit"], "mA", name)
            self.assertEqual(md.units["mA"], {"A": "1", "factor": "0.001"}, name)
            for v in reals:  # a name that says its unit has that unit
                if v["name"].endswith(("_pa", "_m", "_m_s", "_n", "_s", "_kg")):
                    self.assertTrue(v["unit"], v["name"])

    def test_the_state_machine_and_the_values_in_initialization_mode(self):
        for name, (starts, computed) in CASES.items():
            f = self.fmu(name)
            h = f.md.step_size
            i = f.instantiate()
            st, _ = i.get(computed[:1])
            self.assertEqual(st, ERROR, f"{name}: fmi2GetReal before initialisation")
            i.messages.clear()
            self.assertEqual(i.setup(0.0), OK, name)
            self.assertEqual(i.enter_init(), OK, name)
            self.assertEqual(i.set(starts), OK, name)
            st, during = i.get(computed)
            self.assertEqual(st, OK, name)
            self.assertEqual(i.exit_init(), OK, name)
            st, after = i.get(computed)
            self.assertEqual(st, OK, name)
            print(f"{name}: in Initialization Mode {dict(zip(computed, during))}")
            # Computed at initialisation and readable there, the same as after it.
            self.assertEqual(during, after, name)
            self.assertTrue(any(x != 0.0 for x in during), name)
            self.assertEqual(i.step(0.0, h), OK, name)
            self.assertEqual(i.step(h, h), OK, name)
            self.assertEqual(i.messages, [], f"{name}: a good sequence logs nothing")
            # What the state machine forbids: a step that does not start where the last ended,
            # an experiment set up while stepping. Both refused, and stepping goes on after.
            self.assertEqual(i.step(100.0, h), ERROR, name)
            self.assertEqual(i.setup(0.0), ERROR, name)
            self.assertTrue(i.messages and all(m[0] == ERROR for m in i.messages), name)
            self.assertEqual(i.step(2 * h, h), OK, name)
            self.assertEqual(i.terminate(), OK, name)
            self.assertEqual(i.terminate(), ERROR, f"{name}: fmi2Terminate twice")
            i.free()
        # The PID's output after initialisation: its proportional command at t_0 (kp 1000 mA/m
        # on 1 mm); after the first step, the command for [t_0, t_1) as the law computes it.
        f = self.fmu("pid_law")
        i = f.instantiate()
        i.setup(0.0)
        i.enter_init()
        i.set({"position_m": 0.0, "reference_m": 0.001})
        i.exit_init()
        self.assertAlmostEqual(i.get(["valve_current_ma"])[1][0], 1.0, places=12)
        i.terminate()
        i.free()

    def test_the_cylinder_reproduces_the_rigs_plant_csv(self):
        with tempfile.TemporaryDirectory(prefix="hil_master_") as tmp:
            out = os.path.join(tmp, "run")
            r = rig.run_hil("backstepping_table5", out, extra=["--lockstep", "--duration", "2"])
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "config.toml"), "rb") as fh:
                cfg = tomllib.load(fh)
            with open(os.path.join(out, "plant.csv")) as fh:
                rows = list(csv.DictReader(fh))
        f = self.fmu("ehs_cylinder")
        md = f.md
        # The rig's plant settings, by the names the FMU shares with [plant], [plant.limits]
        # and [load] (docs/fmi.md, rig_parameters).
        plant, load = cfg["plant"], cfg.get("load", {})
        starts = {k: v for k, v in plant.items() if k in md.by_name and md.by_name[k]["causality"] == "parameter"}
        starts.update({k: v for k, v in plant.get("limits", {}).items() if k in md.by_name})
        starts.update({f"load_{k}": v for k, v in load.items() if f"load_{k}" in md.by_name})
        if "initial_position_m" in plant:
            starts["start_held"] = True
        h = plant.get("period_s", cfg["experiment"]["period_s"])
        i = f.instantiate()
        i.setup(0.0)
        i.enter_init()
        self.assertEqual(i.set(starts), OK, starts)
        self.assertEqual(i.exit_init(), OK)
        names = ["x1_m", "x2_m_s", "x3_pa", "x4_m"]
        span = {n: max(abs(float(r[n])) for r in rows) for n in names}
        worst, exact_rows = 0.0, 0
        for k, row in enumerate(rows):
            st, x = i.get(names)
            self.assertEqual(st, OK)
            # Ten digits while the commands fed are exact (the valve centred until the
            # controller's first command arrives).
            if all(float(r["u_applied_ma"]) == 0.0 for r in rows[:k]):
                self.assertEqual([f"{v:.9e}" for v in x], [f"{float(row[n]):.9e}" for n in names], k)
                exact_rows += 1
            worst = max([worst] + [abs(v - float(row[n])) / span[n] for n, v in zip(names, x)])
            if k + 1 == len(rows):
                break
            self.assertEqual(i.set({"valve_current_ma": float(row["u_applied_ma"])}), OK)
            self.assertEqual(i.step(k * h, h), OK, k)
        i.terminate()
        i.free()
        print(f"ehs_cylinder.fmu under the tests' master against plant.csv, {len(rows)} samples: "
              f"{exact_rows} to every printed digit, then largest difference {worst:.3g} of each "
              "state's range")
        # Afterwards the master feeds the commands as plant.csv prints them (6 decimals of a
        # mA), which the rig applied unrounded: measured 4.4e-08 of the range; bound 1e-6.
        self.assertGreaterEqual(exact_rows, 2)
        self.assertLess(worst, 1e-6)


if __name__ == "__main__":
    rig.main()
