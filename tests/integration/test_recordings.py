"""The recordings beside the CSV (rig.recordings): MCAP files that @mcap/core reads and HDF5
files that h5py reads, every value equal to the CSV's of the same run; a run killed with
SIGKILL leaves an MCAP file that the stream reader reads to its last chunk."""
import os
import signal
import time

import h5py

from hil_rig import RigTestCase, instance, load_csv, main, run_hil, start, stop, wait_for
from recordings import as_csv_text, mcap_columns, mismatches, read_mcap

ALL = 'rig.recordings=["csv", "mcap", "hdf5"]'


class LockstepRecordings(RigTestCase):
    @classmethod
    def setUpClass(cls):
        import tempfile
        cls.dir = tempfile.TemporaryDirectory(prefix="hil_recordings_")
        cls.folder = os.path.join(cls.dir.name, "run")
        p = run_hil("backstepping_table5", cls.folder,
                    sets=[ALL, "experiment.duration_s=4"], extra=["--lockstep"])
        assert p.returncode == 0, p.stdout + p.stderr
        cls.csv = {s: load_csv(os.path.join(cls.folder, s + ".csv")) for s in ("plant", "controller")}

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_mcap_read_by_mcap_core_equals_the_csv(self):
        for stream in ("plant", "controller"):
            data = read_mcap(os.path.join(self.folder, stream + ".mcap"))
            columns, units = mcap_columns(data)
            self.assertEqual(mismatches(self.csv[stream], columns), [], stream)
            # 4 s at 1 kHz: 4000 records (the CSV's rows), each on every group's channel
            self.assertEqual(len(self.csv[stream]), 4000)
            topics = [t for t in data["channels"] if not t.endswith("/events")]
            self.assertEqual(int(data["statistics"]["messageCount"]),
                             4000 * len(topics) + len(data["events"]))
            self.assertGreater(data["chunks"], 0)
            self.assertIn(f"/{stream}/timing", data["channels"])
            # the units travel in the schema, the configuration and summary as attachments
            self.assertEqual(units["t_s"], "s")
            self.assertEqual(units["x1_m"], "m")
            self.assertEqual(units["x3_pa"], "Pa")
            with open(os.path.join(self.folder, f"config.{stream}.toml")) as f:
                self.assertEqual(data["attachments"][f"config.{stream}.toml"], f.read())
            with open(os.path.join(self.folder, f"{stream}_summary.json")) as f:
                self.assertEqual(data["attachments"][f"{stream}_summary.json"], f.read())
            self.assertEqual(data["metadata"]["ehs_hil.columns"]["u_ma" if stream == "controller"
                                                                  else "u_applied_ma"],
                             "mA;" + ("commands" if stream == "controller" else "valve") + ";float64")
        events = read_mcap(os.path.join(self.folder, "controller.mcap"))["events"]
        self.assertIn("controller loop started", [e["text"] for e in events])

    def test_log_times_are_the_records_instants(self):
        data = read_mcap(os.path.join(self.folder, "controller.mcap"))
        timing = data["channels"]["/controller/timing"]
        t_col = [f["name"] for f in timing["fields"]].index("t_s")
        for row, log_time in list(zip(timing["rows"], timing["logTimes"]))[:50:7]:
            self.assertEqual(int(log_time), round(row[t_col] * 1e9))

    def test_hdf5_read_by_h5py_equals_the_csv(self):
        for stream in ("plant", "controller"):
            with h5py.File(os.path.join(self.folder, stream + ".h5"), "r") as f:
                names = f.attrs["columns"].split(",")
                self.assertEqual(names, list(self.csv[stream][0].keys()))
                columns = {}
                for n in names:
                    d = f[n]
                    # integers stay integers (as text, exact, as the MCAP reader gives them)
                    columns[n] = [str(v) for v in d[()]] if d.dtype.kind in "iu" else list(d[()])
                self.assertEqual(mismatches(self.csv[stream], columns), [], stream)
                self.assertEqual(f["x1_m"].attrs["unit"], "m")
                self.assertEqual(f["t_s"].attrs["unit"], "s")
                self.assertEqual(f["k"].dtype.kind, "u")
                self.assertTrue(f["x1_m"].chunks is not None and f["x1_m"].compression == "gzip")
                with open(os.path.join(self.folder, f"config.{stream}.toml")) as c:
                    self.assertEqual(f["config"][()].decode(), c.read())
                with open(os.path.join(self.folder, f"{stream}_summary.json")) as c:
                    self.assertEqual(f["summary"][()].decode(), c.read())
                texts = [e["text"].decode() for e in f["events"][()]]
                self.assertIn(f"{stream} loop started", texts)

    def test_the_comparison_can_fail(self):
        columns, _ = mcap_columns(read_mcap(os.path.join(self.folder, "controller.mcap")))
        columns["u_ma"] = list(columns["u_ma"])
        columns["u_ma"][100] += 1e-6  # in the CSV's sixth decimal
        self.assertEqual(len(mismatches(self.csv["controller"], columns)), 1)
        self.assertEqual(as_csv_text(1.5, "1.500000000e+00"), "1.500000000e+00")


class KilledRecording(RigTestCase):
    def test_a_killed_runs_mcap_reads_to_its_last_chunk(self):
        out = self.out("killed")
        inst = instance("killed")
        sets = [ALL, f'rig.instance="{inst}"', "experiment.duration_s=30"]
        plant = start("plant", "backstepping_table5", out, sets)
        ctrl = start("controller", "backstepping_table5", out, sets)
        try:
            # 3 s of control (the log's start line), then SIGKILL: no exit handler runs
            self.assertTrue(wait_for(lambda: "loop started" in open(os.path.join(out, "controller.log")).read()
                                     if os.path.exists(os.path.join(out, "controller.log")) else False, 20))
            time.sleep(3.0)
            ctrl.send_signal(signal.SIGKILL)
            ctrl.wait(timeout=10)
        finally:
            stop(ctrl)
            stop(plant)
        data = read_mcap(os.path.join(out, "controller.mcap"), stream=True)
        self.assertFalse(data["complete"])  # no footer: the stream reader says so
        columns, _ = mcap_columns(data)
        rows = len(columns["k"])
        # chunks are cut at most 1 s apart: of 3 s, at least 2 s (1.5 s allowing a 0.5 s stall)
        self.assertGreater(rows, 1500)
        self.assertLess(rows, 4000)
        # what was read agrees with the CSV rows of the same k (the CSV too ends early)
        csv_rows = {r["k"]: r for r in load_csv(os.path.join(out, "controller.csv"))}
        names = list(columns)
        agree = 0
        for i in range(0, rows, 97):
            row = csv_rows.get(columns["k"][i])
            if row is None:
                continue
            self.assertEqual([as_csv_text(columns[n][i], row[n]) for n in names if n in row],
                             [row[n] for n in names if n in row])
            agree += 1
        self.assertGreater(agree, 10)
        self.assertIn("config.controller.toml", data["attachments"])  # written at the start


if __name__ == "__main__":
    main()
