#!/usr/bin/env python3
"""The signal table through the real processes, in lock-step: a table with the paper's five
sensors and more (a constant, the load force again) runs the paper's experiment exactly as the
default table does (plant.csv byte-identical, every common column of controller.csv equal), and
the controller records the other sensors as sensor_<name> columns, read through the wire."""
import hashlib
import os

import hil_rig as rig

SENSORS = ["position", "velocity", "load_pressure", "spool_position", "load_force"]
SUPPLY_PA = 2.1e7
SPAN_PA = 3.0e7


def entry(name, direction, more=""):
    return f'\n[[signals]]\nname = "{name}"\ndirection = "{direction}"\n{more}'


def md5(path):
    with open(path, "rb") as f:
        return hashlib.md5(f.read()).hexdigest()


class Signals(rig.RigTestCase):
    def test_more_sensors_leave_the_paper_run_as_it_was_and_are_recorded(self):
        with open(rig.experiment("backstepping_table5")) as f:
            text = f.read().replace('"../plant/table1.toml"',
                                    '"' + os.path.join(rig.ROOT, "config", "plant", "table1.toml") + '"')
        table = "".join(entry(n, "sensor") for n in SENSORS)
        table += entry("supply_pressure", "sensor",
                       f'unit = "Pa"\nspan = [0.0, {SPAN_PA}]\nconstant = {SUPPLY_PA}\n')
        table += entry("force_again", "sensor", 'unit = "N"\nspan = [-5000.0, 5000.0]\nsource = "load_force"\n')
        table += entry("valve_current", "command")
        exp = self.path("with_table.toml")
        with open(exp, "w") as f:
            f.write(text + table)
        paper, mine = self.out("paper"), self.out("mine")
        for e, out in ((rig.experiment("backstepping_table5"), paper), (exp, mine)):
            r = rig.run_hil(e, out, extra=["--lockstep"])
            self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertEqual(md5(os.path.join(mine, "plant.csv")), md5(os.path.join(paper, "plant.csv")))
        a = rig.load_csv(os.path.join(paper, "controller.csv"))
        b = rig.load_csv(os.path.join(mine, "controller.csv"))
        self.assertEqual(len(a), len(b))
        differing = sum(1 for x, y in zip(a, b) for k in x if x[k] != y[k])
        self.assertEqual(differing, 0)
        self.assertEqual(list(b[0])[-2:], ["sensor_supply_pressure", "sensor_force_again"])
        # The constant through the plant's DAC and the controller's ADC: 16 bits over the span,
        # 1 LSB rms of noise. Measured mean 225 Pa off (0.49 LSB: the DAC's rounding of 2.1e7);
        # bound 0.6 LSB.
        lsb = SPAN_PA / 65535
        supply = [float(r["sensor_supply_pressure"]) for r in b]
        mean = sum(supply) / len(supply)
        print(f"supply_pressure through the wire: mean {mean - SUPPLY_PA:+.1f} Pa off "
              f"({(mean - SUPPLY_PA) / lsb:+.2f} LSB) over {len(supply)} samples")
        self.assertLess(abs(mean - SUPPLY_PA), 0.6 * lsb)
        # The load force on a second channel reads as the first, noise apart: measured at most
        # 6.0 LSB (the difference of two channels of 1 LSB rms, 20000 samples); bound 10 LSB.
        force_lsb = 2 * 5000.0 / 65535
        worst = max(abs(float(r["sensor_force_again"]) - float(r["load_force_n"])) for r in b)
        print(f"force_again against load_force: at most {worst / force_lsb:.1f} LSB apart")
        self.assertLess(worst, 10 * force_lsb)


if __name__ == "__main__":
    rig.main()
