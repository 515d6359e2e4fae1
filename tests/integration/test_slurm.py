#!/usr/bin/python3
"""Sweeps on Slurm, against a real one-node cluster started here as Debian packages it (munge,
slurmctld, slurmd; a slurm.conf written for this host, with what a container or a VM without
systemd needs: daemons in the foreground, state and spool in a temporary folder, process
tracking by /proc, no cgroups, no accounting). A small sweep with --slurm --wait gives the same
cases.csv byte for byte as the local run; an array task cancelled leaves its case without a
result, --collect lists it, and the next submission runs only it and completes the sweep. The
daemons are stopped and their state removed at the end, also on failure. Without root, or
without the packages, the test reports itself skipped."""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

SWEEP = """[sweep]
name = "slurm_small"
description = "Four seeds of backstepping_table5, 6 s, for the Slurm test."
experiment = "{experiment}"
duration_s = 6.0

[[vary]]
key = "experiment.seed"
range = {{ from = 1, to = 4 }}
"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """munged, slurmctld and slurmd in the foreground, all state under one folder. With nodes=2
    a second slurmd ("n2") runs in a network namespace of its own (one machine, two hosts on a
    veth pair) and a mount namespace of its own (what its node sees can differ: node_mount)."""

    def __init__(self, root, nodes=1):
        self.root, self.procs, self.logs_open = root, [], []
        self.nodes, self.ns = nodes, None
        for d in ("munge", "state", "spool", "log", "spool/n1", "spool/n2"):
            os.makedirs(os.path.join(root, d), mode=0o700)
        key = os.path.join(root, "munge", "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o600)
        self.sock = os.path.join(root, "munge", "munge.socket")
        host = socket.gethostname().split(".")[0]
        node = subprocess.run(["slurmd", "-C"], capture_output=True, text=True, check=True).stdout
        node = [w for w in node.split()[:6] if not w.startswith("RealMemory")]  # NodeName .. ThreadsPerCore
        ctl_host, node_lines, names = host, [" ".join(node) + " RealMemory=1000 State=UNKNOWN"], host
        if nodes == 2:
            tag = f"hs{os.getpid() % 100000}"
            self.ns, self.addr = tag, (f"10.233.{os.getpid() % 250}.1", f"10.233.{os.getpid() % 250}.2")
            hw = " ".join(node[1:])
            ctl_host = f"{host}({self.addr[0]})"
            node_lines = [f"NodeName=n{i + 1} NodeAddr={a} NodeHostname=n{i + 1} {hw} RealMemory=1000 "
                          "State=UNKNOWN" for i, a in enumerate(self.addr)]
            names = "n1,n2"
        self.conf = os.path.join(root, "slurm.conf")
        with open(self.conf, "w") as f:
            f.write("\n".join([
                "ClusterName=ehshiltest", f"SlurmctldHost={ctl_host}", "SlurmUser=root", "SlurmdUser=root",
                "AuthType=auth/munge", f"AuthInfo=socket={self.sock}", "CredType=cred/munge",
                f"StateSaveLocation={root}/state", f"SlurmdSpoolDir={root}/spool/%n",
                f"SlurmctldPidFile={root}/slurmctld.pid", f"SlurmdPidFile={root}/slurmd-%n.pid",
                f"SlurmctldPort={free_port()}", f"SlurmdPort={free_port()}",
                "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/affinity",
                "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core", "ReturnToService=2",
                "SchedulerType=sched/backfill", "MpiDefault=none", "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none",
                f"SlurmctldLogFile={root}/log/slurmctld.log", f"SlurmdLogFile={root}/log/slurmd-%n.log",
                *node_lines,
                f"PartitionName=rig Nodes={names} Default=YES MaxTime=INFINITE State=UP",
                # Two nodes: a partition of the second alone, and arrays of at most 3 tasks
                *(["PartitionName=second Nodes=n2 MaxTime=INFINITE State=UP", "MaxArraySize=3"]
                  if nodes == 2 else []),
                ""]))
        self.env = dict(os.environ, SLURM_CONF=self.conf)

    def start(self):
        m = os.path.join(self.root, "munge")
        self.spawn(["munged", "-F", "--force", f"--key-file={m}/munge.key", f"--socket={self.sock}",
                    f"--pid-file={m}/munged.pid", f"--log-file={m}/munged.log", f"--seed-file={m}/munged.seed"])
        self.wait_for(lambda: os.path.exists(self.sock), "munged's socket")
        if self.nodes == 2:
            ns, (a1, a2) = self.ns, self.addr
            for cmd in (["ip", "netns", "add", ns],
                        ["ip", "link", "add", f"{ns}a", "type", "veth", "peer", "name", f"{ns}b"],
                        ["ip", "link", "set", f"{ns}b", "netns", ns],
                        ["ip", "addr", "add", f"{a1}/24", "dev", f"{ns}a"],
                        ["ip", "link", "set", f"{ns}a", "up"],
                        ["ip", "-n", ns, "addr", "add", f"{a2}/24", "dev", f"{ns}b"],
                        ["ip", "-n", ns, "link", "set", f"{ns}b", "up"],
                        ["ip", "-n", ns, "link", "set", "lo", "up"]):
                subprocess.run(cmd, check=True, capture_output=True)
        self.spawn(["slurmctld", "-D", "-i"])
        if self.nodes == 2:
            self.spawn(["slurmd", "-D", "-N", "n1"])
            # nsenter, not ip netns exec (which mounts a /sys of its own, without the cgroups)
            self.spawn(["nsenter", f"--net=/run/netns/{self.ns}", "unshare", "--mount",
                        "--propagation", "private", "slurmd", "-D", "-N", "n2"])
            self.n2 = self.procs[-1].pid  # the exec chain ends in slurmd: its mount namespace
        else:
            self.spawn(["slurmd", "-D"])
        self.wait_for(lambda: self.run(["sinfo", "-h", "-o", "%T"]).stdout.split().count("idle") >=
                      (1 if self.nodes == 1 else 1) and
                      "idle" in self.run(["sinfo", "-h", "-N", "-o", "%T"]).stdout and
                      len([x for x in self.run(["sinfo", "-h", "-N", "-o", "%T"]).stdout.split()
                           if x == "idle"]) >= self.nodes, "the nodes idle")

    def node_mount(self, *args):
        """mount (or umount) in the second node's mount namespace only."""
        subprocess.run(["nsenter", "-t", str(self.n2), "-m", *args], check=True, capture_output=True)

    def spawn(self, cmd):
        log = open(os.path.join(self.root, "log", os.path.basename(cmd[0]) + ".out"), "w")
        self.logs_open.append(log)
        self.procs.append(subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT))

    def run(self, cmd, timeout=120):
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True, timeout=timeout)

    def wait_for(self, pred, what, timeout=30):
        t = time.monotonic()
        while time.monotonic() - t < timeout:
            if any(p.poll() is not None for p in self.procs):
                break
            if pred():
                return
            time.sleep(0.2)
        raise RuntimeError(f"waiting for {what}: " + self.logs())

    def logs(self):
        out = []
        for name in sorted(os.listdir(os.path.join(self.root, "log"))):
            with open(os.path.join(self.root, "log", name)) as f:
                out.append(f"--- {name}\n" + "".join(f.readlines()[-8:]))
        return "\n".join(out)

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in reversed(self.procs):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for log in self.logs_open:
            log.close()
        if self.ns:
            subprocess.run(["ip", "netns", "del", self.ns], capture_output=True)
            subprocess.run(["ip", "link", "del", f"{self.ns}a"], capture_output=True)


class ClusterCase(unittest.TestCase):
    """Tests against a cluster of NODES nodes started for the class, removed after it."""
    NODES = 1
    TOOLS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel")

    @classmethod
    def setUpClass(cls):
        if os.geteuid() != 0:
            raise unittest.SkipTest("starting munged, slurmctld and slurmd needs root")
        missing = [x for x in cls.TOOLS if shutil.which(x) is None]
        if missing:
            raise unittest.SkipTest(f"{', '.join(missing)} not installed (Debian packages slurm-wlm, "
                                    "munge, iproute2, util-linux)")
        cls.tmp = tempfile.mkdtemp(prefix="hil_slurm_")
        cls.cluster = Cluster(os.path.join(cls.tmp, "cluster"), nodes=cls.NODES)
        try:
            cls.cluster.start()
        except Exception as e:
            cls.cluster.stop()
            shutil.rmtree(cls.tmp, ignore_errors=True)
            raise unittest.SkipTest(f"the {cls.NODES}-node cluster did not come up here: {e}")

    @classmethod
    def tearDownClass(cls):
        cls.cluster.stop()
        shutil.rmtree(cls.tmp, ignore_errors=True)


class Slurm(ClusterCase):
    def sweep(self, *args, timeout=240):
        path = os.path.join(self.tmp, "small.toml")
        with open(path, "w") as f:
            f.write(SWEEP.format(experiment="backstepping_table5"))
        cmd = [rig.PY, os.path.join(rig.ROOT, "scripts", "sweep.py"), path, "--no-plots"] + list(args)
        return self.cluster.run(cmd, timeout=timeout)

    def test_a_sweep_on_slurm_is_the_local_sweep(self):
        local = os.path.join(self.tmp, "local")
        r = self.sweep("--out", local)
        self.assertEqual(r.returncode, 0, r.stderr)
        # Two cases per task: two array tasks.
        on = os.path.join(self.tmp, "slurm")
        r = self.sweep("--out", on, "--slurm", "--wait", "--slice", "2", "--partition", "rig")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("submitted job array", r.stdout)
        self.assertIn("in 2 tasks", r.stdout)
        with open(os.path.join(local, "cases.csv")) as a, open(os.path.join(on, "cases.csv")) as b:
            self.assertEqual(a.read(), b.read())

    def test_a_cancelled_task_is_run_by_the_next_submission(self):
        out = os.path.join(self.tmp, "cancelled")
        # One task at a time, one case each: the last task is still pending when cancelled (a
        # task cancelled while it runs leaves its case the same way: a case's case.json is
        # written only when the case has ended).
        r = self.sweep("--out", out, "--slurm", "--slice", "1", "--max-concurrent", "1")
        self.assertEqual(r.returncode, 0, r.stderr)
        job = r.stdout.split("submitted job array ")[1].split(":")[0]
        c = self.cluster.run(["scancel", f"{job}_3"])
        self.assertEqual(c.returncode, 0, c.stderr)
        self.cluster.wait_for(lambda: not self.cluster.run(["squeue", "-h", "-j", job]).stdout.strip(),
                              "the array to end", timeout=120)
        r = self.sweep("--out", out, "--collect")
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("1 of 4 cases have no result yet", r.stderr)
        r = self.sweep("--out", out, "--slurm", "--wait")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("submitted job array", r.stdout)
        self.assertIn("1 cases in 1 tasks", r.stdout)
        self.assertIn("4 of 4 cases", r.stdout)


if __name__ == "__main__":
    rig.main()
