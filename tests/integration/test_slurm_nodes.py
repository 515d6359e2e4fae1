#!/usr/bin/python3
"""Sweeps on a Slurm cluster of two nodes started here (test_slurm.Cluster with nodes=2: the
second slurmd in network and mount namespaces of its own, so that what it sees can differ),
as a cluster's users run them:
- the second node cannot run the rig (a library it loads is the wrong one: its workers die
  before their first sample); its cases fail for the node's sake, each recording the node and
  the build, and the submission's task exits non-zero;
- a submission while the sweep folder's array is queued is refused; arrays are split below the
  cluster's MaxArraySize (3 here);
- once the node is mended, the next submission runs exactly the cases without a result, and
  cases.csv is the local run's byte for byte;
- a task on a node with another build than the one submitted runs none of its cases;
- a sweep folder the partition's node cannot see is refused at submission by the probe job.
Without root, or without the packages, the test reports itself skipped."""
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402
from test_slurm import ClusterCase  # noqa: E402

SWEEP = """[sweep]
name = "slurm_nodes"
description = "Eight seeds of backstepping_table5, 6 s, for the two-node Slurm test."
experiment = "backstepping_table5"
duration_s = 6.0

[[vary]]
key = "experiment.seed"
range = { from = 1, to = 8 }
"""


def library_path(exe, soname):
    r = subprocess.run(["ldd", exe], capture_output=True, text=True, check=True)
    for line in r.stdout.splitlines():
        parts = line.split()
        if parts and parts[0] == soname and "=>" in parts:
            return os.path.realpath(parts[2])
    raise RuntimeError(f"{exe} does not load {soname}")


class TwoNodes(ClusterCase):
    NODES = 2
    TOOLS = ClusterCase.TOOLS + ("srun", "scontrol", "nsenter", "unshare", "ip")

    def sweep(self, *args, timeout=300):
        path = os.path.join(self.tmp, "nodes.toml")
        with open(path, "w") as f:
            f.write(SWEEP)
        cmd = [rig.PY, os.path.join(rig.ROOT, "scripts", "sweep.py"), path, "--no-plots"] + list(args)
        return self.cluster.run(cmd, timeout=timeout)

    def cases(self, out):
        found = {}
        for c in sorted(os.listdir(os.path.join(out, "cases"))):
            p = os.path.join(out, "cases", c, "case.json")
            if os.path.exists(p):
                with open(p) as f:
                    found[int(c)] = json.load(f)
        return found

    def wait_for_arrays(self, out):
        with open(os.path.join(out, "slurm", "tasks.json")) as f:
            jobs = json.load(f)["jobs"]
        self.cluster.wait_for(lambda: not any(self.cluster.run(["squeue", "-h", "-j", j]).stdout.strip()
                                              for j in jobs), "the arrays to end", timeout=240)

    def test_a_node_that_cannot_run_the_rig_leaves_its_cases_to_the_next_submission(self):
        local = os.path.join(self.tmp, "local")
        r = self.sweep("--out", local)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(local, "cases.csv")) as f:
            self.assertEqual([row.split(",")[1] for row in f.read().split()[1:]], ["ok"] * 8)
        # The second node's toml++ is another library (zlib): a worker dies at its first call
        # into it, loading its configuration, before any sample.
        exe = os.path.join(rig.BIN, "controller")
        lib = library_path(exe, "libtomlplusplus.so.3")
        self.cluster.node_mount("mount", "--bind", library_path(exe, "libz.so.1"), lib)
        on = os.path.join(self.tmp, "on")
        try:
            r = self.sweep("--out", on, "--slurm", "--wait", "--slice", "2")
            self.assertEqual(r.returncode, 3, r.stdout + r.stderr)  # some cases have no result
            self.assertIn("in 4 tasks", r.stdout)
            self.assertEqual(r.stdout.split("submitted job array ")[1].split(":")[0].count(","), 1,
                             r.stdout)  # 4 tasks with MaxArraySize=3: two arrays
            done = self.cases(on)
            by_node = {}
            for c in done.values():
                by_node.setdefault((c["node"], c["status"], c["cause"]), []).append(c["case"])
            self.assertIn(("n2", "failed", "node"), by_node, by_node)
            self.assertIn(("n1", "ok", None), by_node, by_node)
            failed = done[by_node[("n2", "failed", "node")][0]]
            self.assertIn("exited 127", failed["why"])  # the dynamic linker's: symbol lookup
            self.assertTrue(all(c["build"] == done[0]["build"] for c in done.values()
                                if c["status"] == "ok" or c["cause"] == "node"))
            logs = [f for f in os.listdir(os.path.join(on, "slurm")) if f.endswith(".log")]
            self.assertGreaterEqual(len(logs), 4)
        finally:
            self.cluster.node_mount("umount", lib)
        # Mended: a resubmission runs only the cases without a result (the node's), and while
        # its array is queued the folder takes no other.
        left = [c for c in range(8) if c not in self.cases(on) or self.cases(on)[c]["cause"] == "node"]
        r = self.sweep("--out", on, "--slurm", "--slice", "2")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn(f"{len(left)} cases in", r.stdout)
        again = self.sweep("--out", on, "--slurm")
        if again.returncode != 0:  # the array may have ended already: then nothing is left
            self.assertEqual(again.returncode, 2, again.stdout + again.stderr)
            self.assertIn("still queued or running", again.stderr)
        self.wait_for_arrays(on)
        r = self.sweep("--out", on, "--collect")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(local, "cases.csv")) as a, open(os.path.join(on, "cases.csv")) as b:
            self.assertEqual(a.read(), b.read())
        self.assertEqual(sorted(self.cases(on)), list(range(8)))

    def test_a_task_on_another_build_runs_no_case(self):
        # The second node's controller is another build (one byte more): its tasks refuse to
        # run (exit 4), their cases are left to the next submission.
        exe = os.path.join(rig.BIN, "controller")
        other = os.path.join(self.tmp, "controller.other")
        shutil.copyfile(exe, other)
        with open(other, "ab") as f:
            f.write(b"\0")
        os.chmod(other, 0o755)
        out = os.path.join(self.tmp, "stamp")
        self.cluster.node_mount("mount", "--bind", other, exe)
        try:
            r = self.sweep("--out", out, "--slurm", "--wait", "--slice", "8", "--partition", "second")
        finally:
            self.cluster.node_mount("umount", exe)
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertEqual(self.cases(out), {})
        logs = [f for f in os.listdir(os.path.join(out, "slurm")) if f.endswith(".log")]
        with open(os.path.join(out, "slurm", logs[0])) as f:
            self.assertIn("is not the one submitted", f.read())

    def test_a_folder_the_nodes_cannot_see_is_refused_at_submission(self):
        hidden = os.path.join(self.tmp, "hidden")
        empty = os.path.join(self.tmp, "empty")
        os.makedirs(hidden)
        os.makedirs(empty)
        self.cluster.node_mount("mount", "--bind", empty, hidden)  # the second node sees nothing
        try:
            r = self.sweep("--out", os.path.join(hidden, "sweep"), "--slurm", "--partition", "second")
        finally:
            self.cluster.node_mount("umount", hidden)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("cannot read the sweep folder", r.stderr)
        self.assertNotIn("submitted job array", r.stdout)


if __name__ == "__main__":
    rig.main()
