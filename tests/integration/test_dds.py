#!/usr/bin/python3
"""The wire over Cyclone DDS, across two network namespaces joined by a veth pair (one per
"computer"): backstepping in closed loop at 1 kHz tracks within 2x of the virtual wire in the
same minutes (the median |e| of each pair, and its median over the pairs); kill -9 of the controller in its namespace drives the plant's safe state within
the watchdog, and a restarted controller takes over again; a third participant sees both topics;
malformed samples and a foreign type on the topics are rejected and counted and crash nothing.
Namespaces need root and the DDS wire needs Cyclone DDS: without either the tests report
themselves skipped."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

PROBE = os.path.join(rig.BIN, "dds_probe")


class Netns:
    """Two namespaces, p (the plant's computer) and c (the controller's), joined by a veth pair.
    A set-up that fails removes what it made and raises NetnsUnavailable with the command and
    its message (an unprivileged container; a chroot whose / is not a mount point, where
    `ip -n` fails on `mount --make-rslave /`)."""

    def __init__(self, tag=None):
        tag = tag or f"hilt{os.getpid() % 100000}"
        self.p, self.c = tag + "p", tag + "c"
        self.ifp, self.ifc = tag + "a", tag + "b"
        steps = (["netns", "add", self.p], ["netns", "add", self.c],
                 ["link", "add", self.ifp, "type", "veth", "peer", "name", self.ifc],
                 ["link", "set", self.ifp, "netns", self.p], ["link", "set", self.ifc, "netns", self.c],
                 ["-n", self.p, "addr", "add", "10.232.0.1/24", "dev", self.ifp],
                 ["-n", self.c, "addr", "add", "10.232.0.2/24", "dev", self.ifc],
                 ["-n", self.p, "link", "set", "lo", "up"], ["-n", self.c, "link", "set", "lo", "up"],
                 ["-n", self.p, "link", "set", self.ifp, "up"], ["-n", self.c, "link", "set", self.ifc, "up"],
                 ["netns", "exec", self.p, "true"])
        for cmd in steps:
            r = subprocess.run(["ip", *cmd], capture_output=True, text=True)
            if r.returncode != 0:
                self.remove()
                raise NetnsUnavailable(f"`ip {' '.join(cmd)}` exit {r.returncode}: "
                                       f"{r.stderr.strip()}")

    def sets(self, role):
        iface, peer = (self.ifp, "10.232.0.2") if role == "plant" else (self.ifc, "10.232.0.1")
        return ["wire.kind=dds", "wire.sensor_delay_us=200", "wire.command_delay_us=200",
                f'wire.dds.interface="{iface}"', f'wire.dds.peers=["{peer}"]']

    def exec(self, role):
        return ["ip", "netns", "exec", self.p if role == "plant" else self.c]

    def remove(self):
        for ns in (self.p, self.c):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        # A veth pair not yet moved into a namespace stays in ours.
        subprocess.run(["ip", "link", "del", self.ifp], capture_output=True)


class NetnsUnavailable(Exception):
    pass


def netns_missing():
    """Why two namespaces joined by a veth pair cannot be made here, or None: the whole set-up
    is tried once (not only `ip netns add`), and removed."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "no `ip` (Debian iproute2)"
    try:
        Netns(tag=f"hilq{os.getpid() % 100000}").remove()
    except NetnsUnavailable as e:
        return f"network namespaces cannot be made here: {e}"
    return None


NETNS_MISSING = netns_missing()


@unittest.skipIf(os.geteuid() != 0 or shutil.which("ip") is None, "network namespaces need root")
class NetnsSetUp(unittest.TestCase):
    def test_a_failed_set_up_removes_what_it_made(self):
        # Interface names longer than 15 bytes are refused after both namespaces were added.
        tag = f"hilfail{os.getpid() % 100000}xxxxxxxx"
        with self.assertRaises(NetnsUnavailable) as cm:
            Netns(tag=tag)
        print(f"refused as expected: {cm.exception}")
        listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
        self.assertNotIn(tag, listed)


@unittest.skipUnless(os.path.exists(PROBE), "built without Cyclone DDS (Debian cyclonedds-dev)")
@unittest.skipIf(NETNS_MISSING is not None, NETNS_MISSING or "")
class Dds(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="hil_dds_")
        self.inst = rig.instance("dds")
        self.ns = Netns()
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            rig.stop(p)
        self.ns.remove()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def start(self, role, out, duration, exp="backstepping_table5", sets=()):
        exe = os.path.join(rig.BIN, "plant_sim" if role == "plant" else "controller")
        cmd = [*self.ns.exec(role), exe, "--config", rig.experiment(exp), "--out", out]
        for s in [f'rig.instance="{self.inst}"', f"experiment.duration_s={duration}", *self.ns.sets(role), *sets]:
            cmd += ["--set", s]
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        return p

    def probe(self, *args):
        cmd = [*self.ns.exec("controller"), PROBE, "--instance", self.inst, "--interface", self.ns.ifc,
               "--peer", "10.232.0.1", *args]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)

    def test_closed_loop_within_2x_of_the_virtual_wire(self):
        # Backstepping over DDS between the namespaces at 1 kHz against the virtual wire in the
        # same minutes: alternating runs, three usable pairs (of up to five; a run whose steady
        # window the machine's stalls left mostly unusable does not count).
        pairs = []
        for attempt in range(5):
            res = {}
            for kind in ("virtual", "dds"):
                out = os.path.join(self.tmp, f"{kind}{attempt}")
                sets = [f'rig.instance="{self.inst}"', "experiment.duration_s=8"]
                r = rig.run_hil("backstepping_table5", out, sets, extra=["--netns"] if kind == "dds" else [])
                self.assertEqual(r.returncode, 0, r.stderr[-2000:])
                res[kind] = rig.load_json(os.path.join(out, "summary.json"))
            t = {k: v["tracking"] for k, v in res.items()}
            lat = res["dds"]["network_latency_us"]
            dds = {role: rig.load_json(os.path.join(self.tmp, f"dds{attempt}", f"{role}_summary.json"))["dds"]
                   for role in ("plant", "controller")}
            print(f"pair {attempt}: outside stall windows ({(t['virtual']['steady_stall_free_fraction'] or 0) * 100:.0f} / "
                  f"{(t['dds']['steady_stall_free_fraction'] or 0) * 100:.0f} %): median |e| "
                  f"{(t['virtual']['steady_stall_free_p50_abs_error_m'] or float('nan')) * 1e3:.4f} / "
                  f"{(t['dds']['steady_stall_free_p50_abs_error_m'] or float('nan')) * 1e3:.4f} mm, rms "
                  f"{(t['virtual']['steady_stall_free_rms_error_m'] or float('nan')) * 1e3:.4f} / "
                  f"{(t['dds']['steady_stall_free_rms_error_m'] or float('nan')) * 1e3:.4f} mm; network latency "
                  f"p50 {lat['plant']['p50']:.0f} / {lat['controller']['p50']:.0f} us, late "
                  f"{dds['plant']['late']} / {dds['controller']['late']}")
            # What each bridge sent crossed the network, and the other measured it. A bridge
            # sends the newest sample of its side when its thread runs, so a starved thread
            # sends fewer than its loop wrote (8000 in 8 s at 1 kHz; a CI run's plant measured
            # 5661): counted against what the peer sent, not against the clock. A reader
            # starved for more than its depth (8 periods) loses the oldest, so the count is
            # asserted in the pairs the machine let us measure: received = sent in all 12
            # directions measured, calm and in host_weather's storms; bound 95 %.
            usable = all((x["steady_stall_free_fraction"] or 0.0) >= 0.25 for x in t.values())
            for role, peer in (("plant", "controller"), ("controller", "plant")):
                print(f"{peer} -> {role}: sent {dds[peer]['sent']}, received {dds[role]['received']}, "
                      f"measured {lat[role]['samples']}, rejected {dds[role]['rejected']}, "
                      f"reordered {dds[role]['reordered']}")
                self.assertGreater(dds[peer]["sent"], 0, peer)
                self.assertEqual(lat[role]["samples"], dds[role]["received"], role)
                if usable:
                    self.assertGreater(dds[role]["received"], 0.95 * dds[peer]["sent"], role)
            if usable:
                pairs.append(t)
            if len(pairs) == 3:
                break
        if not pairs:
            self.skipTest("the machine stalled through every run's steady window")
        # The median |e| outside stall windows, which a stall does not move, as a ratio to the
        # virtual wire's in the same pair, and its median over the usable pairs, which one pair
        # in a burst of the machine's weather does not move: with the bridge's threads
        # real-time and unpinned, measured 0.94x-1.15x in 9 pairs, also under a busy shell on
        # each core, and 1.0x-1.75x in 9 pairs in host_weather's storms, where the bridges
        # are late as often as the loops stall (1.25x-2.74x in CI runs while they were
        # ordinary threads pinned to the other loop's core, which a load delayed by a time
        # slice; 1.23x-1.42x ordinary and unpinned under a busy shell on each core); bound
        # the 2x.
        ratios = sorted(t["dds"]["steady_stall_free_p50_abs_error_m"] /
                        t["virtual"]["steady_stall_free_p50_abs_error_m"] for t in pairs)
        print(f"median |e| ratio per pair {', '.join(f'{r:.2f}x' for r in ratios)}")
        self.assertLess(ratios[len(ratios) // 2], 2.0, ratios)
        # The RMS outside stall windows is reported, not asserted: bursts of late samples
        # outside the stall windows move it on a loaded machine (CI runs: per pair 1.1x-19x,
        # 0.0024-0.0326 mm, while the median |e| ratios stayed 1.1x-1.9x); the 2x figure is the
        # benchmark's (scripts/dds_compare.sh, docs/benchmarks.md). A loop that lost its timing
        # moves the median (below), which one burst does not.
        rms_ratios = sorted(t["dds"]["steady_stall_free_rms_error_m"] / t["virtual"]["steady_stall_free_rms_error_m"]
                            for t in pairs)
        pooled = {k: (sum(t[k]["steady_stall_free_rms_error_m"] ** 2 for t in pairs) / len(pairs)) ** 0.5
                  for k in ("virtual", "dds")}
        print(f"rms ratio per pair {', '.join(f'{r:.2f}x' for r in rms_ratios)}; pooled "
              f"{pooled['virtual'] * 1e3:.4f} / {pooled['dds'] * 1e3:.4f} mm ({pooled['dds'] / pooled['virtual']:.2f}x)")
        # And absolutely, in every pair: median |e| measured 0.0013-0.0023 mm; bound 0.008 mm,
        # far below what a loop that lost its timing does (a half-period time-base error gave
        # 0.054 mm).
        for t in pairs:
            self.assertLess(t["dds"]["steady_stall_free_p50_abs_error_m"], 0.008e-3, t)

    def test_controller_killed_plant_safe_within_the_watchdog_and_restart_resumes(self):
        plant = self.start("plant", os.path.join(self.tmp, "plant"), 8)
        ctrl = self.start("controller", os.path.join(self.tmp, "c1"), 8)
        time.sleep(2.5)
        ctrl.send_signal(signal.SIGKILL)
        ctrl.wait()
        time.sleep(1.0)
        ctrl2 = self.start("controller", os.path.join(self.tmp, "c2"), 8)
        self.assertEqual(ctrl2.wait(timeout=60), 0, ctrl2.stderr.read()[-2000:])
        self.assertEqual(plant.wait(timeout=60), 0, plant.stderr.read()[-2000:])
        log = rig.log_lines(os.path.join(self.tmp, "plant"), "plant")
        silent = [l for l in log if "controller silent: safe state" in l]
        self.assertTrue(silent, "\n".join(log))
        # The command age at the switch, ms: the watchdog (20 periods) and at most a period and
        # the VM's lateness more; the engine's deadline events come with it.
        ages = [float(l.rsplit("(", 1)[1].rstrip(")")) for l in silent]
        print(f"plant safe-state switches: {len(silent)}, command ages {ages} ms")
        self.assertTrue(any(20.0 <= a <= 25.0 for a in ages), ages)
        self.assertTrue(any("controller commands resumed" in l for l in log[log.index(silent[0]):]))
        summary = rig.load_json(os.path.join(self.tmp, "plant", "plant_summary.json"))
        self.assertGreaterEqual(summary["dds"]["deadline_missed"], 1, summary["dds"])
        # The restarted controller drove the plant again: commands applied after its start.
        rows = rig.load_csv(os.path.join(self.tmp, "plant", "plant.csv"))
        late = [r for r in rows if float(r["t_s"]) > 5.0 and r["safe"] == "0"]
        self.assertGreater(len(late), 1000)

    def test_hosts_with_different_tables_refuse_each_other_naming_the_signal(self):
        # The controller's load cell on a wider span: the same names, another table. The
        # controller refuses every sample of the plant and says which signal differs, from the
        # table the plant published (it never sends: it waits for a sample it can read).
        plant = self.start("plant", os.path.join(self.tmp, "plant"), 2)
        ctrl = self.start("controller", os.path.join(self.tmp, "ctrl"), 2,
                          sets=["wire.sensors.load_force.eng_max=6000.0"])
        plant.wait(timeout=60)
        ctrl.wait(timeout=60)
        ps = rig.load_json(os.path.join(self.tmp, "plant", "plant_summary.json"))["dds"]
        cs = rig.load_json(os.path.join(self.tmp, "ctrl", "controller_summary.json"))["dds"]
        print(f"controller: {cs.get('refusal')}")
        # Measured 1995 of the plant's 1995 samples refused; bound: half of them.
        self.assertGreater(cs["table_mismatch"], ps["sent"] / 2)
        self.assertEqual(cs["received"], 0)
        self.assertIn("sensor 'load_force': here [N] -5000..6000 pm10v, on the peer [N] -5000..5000 pm10v",
                      cs["refusal"])
        self.assertEqual(ps["received"], 0)

    def test_a_third_participant_sees_the_topics_and_bad_samples_are_rejected(self):
        plant = self.start("plant", os.path.join(self.tmp, "plant"), 7)
        ctrl = self.start("controller", os.path.join(self.tmp, "ctrl"), 7)
        time.sleep(1.5)
        seen = self.probe("--seconds", "1")
        print(f"third participant, 1 s: {seen}")
        # 1000 samples a second each way; measured 950-960 (start-up, keep-last 1); bound 500.
        self.assertGreater(seen["sensors"], 500)
        self.assertGreater(seen["command"], 500)
        # The rig's samples carry its signal table's fingerprint; the injector carries it too
        # (else every sample would be refused as another host's), or, for "table", another.
        self.assertRegex(seen["table"], r"^0x[0-9a-f]{16}$")
        self.assertNotEqual(int(seen["table"], 16), 0)
        injected = {}
        for kind, topic in (("nan", "command"), ("range", "command"), ("count", "sensors"), ("type", "command"),
                            ("table", "command")):
            injected[kind] = self.probe("--inject", kind, "--topic", topic, "--seconds", "0.5",
                                        "--table", seen["table"])["sent"]
        self.assertEqual(plant.wait(timeout=60), 0, plant.stderr.read()[-2000:])
        self.assertEqual(ctrl.wait(timeout=60), 0, ctrl.stderr.read()[-2000:])
        ps = rig.load_json(os.path.join(self.tmp, "plant", "plant_summary.json"))["dds"]
        cs = rig.load_json(os.path.join(self.tmp, "ctrl", "controller_summary.json"))["dds"]
        print(f"injected {injected}; rejected by the plant {ps['rejected']}, by the controller {cs['rejected']}")
        # The readers keep 8 samples, so a bad one is taken and checked even when the next good
        # one follows within a period. Measured: every injected sample rejected in six runs
        # (396-400 of 396-400 by the plant, 197-200 of 197-200 by the controller, also under a
        # busy shell on each core; with a reader of depth 1 on a loop's core, 92-192 of 200 and
        # 149-384 of 400); bound three quarters (a stall longer than 8 periods loses some).
        self.assertGreater(ps["rejected"], (injected["nan"] + injected["range"]) * 3 / 4)
        self.assertGreater(cs["rejected"], injected["count"] * 3 / 4)
        # The foreign type never reaches the rig's readers: nothing beyond the bad samples.
        self.assertLessEqual(ps["rejected"], injected["nan"] + injected["range"])
        # Samples under another signal table are refused as such, and the summary says why.
        # Measured 200 of 200; bound three quarters, as for the rejected ones above.
        print(f"another table: {injected['table']} injected, {ps['table_mismatch']} refused by the plant")
        self.assertGreater(ps["table_mismatch"], injected["table"] * 3 / 4)
        self.assertLessEqual(ps["table_mismatch"], injected["table"])
        self.assertIn("another signal table", ps["refusal"])
        self.assertIn(seen["table"], ps["refusal"])
        self.assertEqual(cs["table_mismatch"], 0)


if __name__ == "__main__":
    rig.main()
