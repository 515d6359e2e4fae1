#!/usr/bin/python3
"""The DAQ loopback self-test on the virtual wire: it measures what the wire model was set to
(noise, delay) and fails a channel that is off."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402


class DaqSelftest(unittest.TestCase):
    def run_selftest(self, sets):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "selftest.json")
            cmd = [os.path.join(rig.ROOT, "scripts", "daq_selftest.sh"), "--no-build", "--json", out]
            for s in sets:
                cmd += ["--set", s]
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            res = json.load(open(out)) if os.path.exists(out) else None
            return r, res

    def test_measures_the_configured_noise_and_delay(self):
        r, res = self.run_selftest(["wire.noise_lsb=3", "wire.sensor_delay_us=300"])
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        print(r.stdout)
        ch = {c["name"]: c for c in res["channels"]}
        self.assertEqual(len(ch), 6)
        for name in ("position", "velocity", "load_pressure", "spool_position", "load_force"):
            self.assertAlmostEqual(ch[name]["noise_lsb"], 3.0, delta=0.3, msg=name)
            self.assertAlmostEqual(ch[name]["delay_us"], 300, delta=10, msg=name)
            self.assertAlmostEqual(ch[name]["gain"], 1.0, delta=1e-3, msg=name)
        self.assertAlmostEqual(ch["valve_current"]["delay_us"], 0, delta=10)

    def test_an_offset_fails_its_channel(self):
        # 1 mm on the position channel: 131 LSB of its 0.5 m span.
        r, res = self.run_selftest(["wire.sensors.position.faults.offset=0.001"])
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        ch = {c["name"]: c for c in res["channels"]}
        self.assertFalse(ch["position"]["ok"])
        self.assertAlmostEqual(ch["position"]["offset_lsb"], 131, delta=2)
        self.assertTrue(ch["velocity"]["ok"])
        self.assertFalse(res["ok"])


if __name__ == "__main__":
    rig.main()
