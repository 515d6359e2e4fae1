"""scripts/replay.sh: a law run offline through a recording's sensor values, without the plant.
On the rig's own lock-step recording of the same law the commands are the recorded ones bit for
bit (MCAP, HDF5); a real rig's CSV in the documented layout replays with the experiment named."""
import csv
import json
import os
import subprocess
import tempfile

from hil_rig import ROOT, RigTestCase, load_csv, main, run_hil

REPLAY = os.path.join(ROOT, "scripts", "replay.sh")


def replay(recording, law, out, *args):
    p = subprocess.run([REPLAY, recording, law, "--out", out, "--no-build", *args],
                       capture_output=True, text=True, timeout=120)
    summary = None
    if os.path.exists(os.path.join(out, "replay_summary.json")):
        with open(os.path.join(out, "replay_summary.json")) as f:
            summary = json.load(f)
    return p, summary


class Replay(RigTestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory(prefix="hil_replay_")
        cls.runs = {}
        for exp in ("backstepping_table5", "single_rod_pressures"):
            out = os.path.join(cls.dir.name, exp)
            p = run_hil(exp, out, sets=['rig.recordings=["csv", "mcap", "hdf5"]',
                                        "experiment.duration_s=4"], extra=["--lockstep"])
            assert p.returncode == 0, p.stdout + p.stderr
            cls.runs[exp] = out

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_the_same_law_on_its_own_recording_is_bit_for_bit(self):
        for exp, law in (("backstepping_table5", "backstepping"),
                         ("single_rod_pressures", "single_rod_backstepping")):
            for f in ("controller.mcap", "controller.h5"):
                p, s = replay(os.path.join(self.runs[exp], f), law, self.path(exp + f))
                self.assertEqual(p.returncode, 0, p.stderr)
                u = s["commands"][next(iter(s["commands"]))]
                self.assertEqual(u["column"], "u_ma")
                self.assertEqual((u["compared"], u["identical"], u["max_abs_difference"]),
                                 (4000, 4000, 0.0), (exp, f))
        # the replayed rows carry the law's own signals, as the record has them
        rows = load_csv(os.path.join(self.path("single_rod_pressurescontroller.mcap"), "replay.csv"))
        recorded = load_csv(os.path.join(self.runs["single_rod_pressures"], "controller.csv"))
        self.assertEqual(float(rows[1000]["law_z1_m"]), float(recorded[1000]["law_z1_m"]))

    def test_a_run_folder_replays_its_mcap_with_its_recorded_configuration(self):
        out = self.path("folder")
        p, s = replay(self.runs["backstepping_table5"], "backstepping", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(s["format"], "mcap")
        self.assertTrue(os.path.exists(os.path.join(out, "config.recorded.toml")))
        self.assertIn("4000 of 4000 commands bit for bit", p.stdout)

    def test_another_law_differs_from_the_recorded_commands(self):
        p, s = replay(self.runs["backstepping_table5"], "pid", self.path("pid"))
        self.assertEqual(p.returncode, 0, p.stderr)
        u = s["commands"]["valve_current"]
        self.assertLess(u["identical"], 10)
        self.assertGreater(u["max_abs_difference"], 1.0)  # measured 10.0 mA

    def test_a_real_rigs_csv_in_the_documented_layout(self):
        # the documented layout: t_s, the table's sensors by column name, the recorded command
        keep = ["t_s", "x1_m", "x2_m_s", "x3_pa", "x4_m", "load_force_n", "u_ma"]
        log = self.path("rig_log.csv")
        rows = load_csv(os.path.join(self.runs["backstepping_table5"], "controller.csv"))
        with open(log, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(keep)
            for r in rows:
                w.writerow([r[k] for k in keep])
        p, s = replay(log, "backstepping", self.path("log_out"), "--config",
                      os.path.join(ROOT, "config", "experiments", "backstepping_table5.toml"))
        self.assertEqual(p.returncode, 0, p.stderr)
        u = s["commands"]["valve_current"]
        self.assertEqual(s["format"], "csv")
        self.assertEqual(u["compared"], 4000)
        # the CSV prints every double to the digits that read back to it: bit for bit
        self.assertEqual(u["identical"], 4000)
        self.assertEqual(u["max_abs_difference"], 0.0)

    def test_bad_input_is_named(self):
        log = self.path("short.csv")
        with open(log, "w") as f:
            f.write("t_s,x1_m\n0.0,0.0\n")
        p, _ = replay(log, "backstepping", self.path("bad1"), "--config",
                      os.path.join(ROOT, "config", "experiments", "backstepping_table5.toml"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("no column 'x2_m_s' (sensor 'velocity')", p.stderr)
        p, _ = replay(log, "backstepping", self.path("bad2"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("--config", p.stderr)
        p, _ = replay(os.path.join(self.runs["backstepping_table5"], "controller.mcap"), "no_such_law",
                      self.path("bad3"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("no_such_law", p.stderr)
        broken = self.path("broken.mcap")
        with open(broken, "wb") as f:
            f.write(b"not an mcap file")
        p, _ = replay(broken, "backstepping", self.path("bad4"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("not an MCAP file", p.stderr)


if __name__ == "__main__":
    main()
