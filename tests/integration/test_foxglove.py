"""The scope server's live stream in the Foxglove WebSocket protocol, read by the protocol's
reference client (@foxglove/ws-protocol's FoxgloveClient over the `ws` package, run by Node.js:
tests/node/foxglove_live.js) on loopback against a real-time rig: the rig's signal groups as
channels with their schemas, samples at the tap's rate, values as the rig's; a client's bad
message answered with a status; the server's connection cap holding."""
import json
import os
import subprocess
import time

import hil_rig as rig
from hil_rig import RigTestCase, main, wait_for
from recordings import NODE_DIR

LIVE = os.path.join(rig.ROOT, "tests", "node", "foxglove_live.js")


def foxglove_client(url, seconds, *extra):
    env = dict(os.environ, NODE_PATH=os.path.join(NODE_DIR, "node_modules"))
    return subprocess.Popen(["node", LIVE, url, str(seconds), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def result(p):
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    return json.loads(out)


class FoxgloveLive(RigTestCase):
    def setUp(self):
        super().setUp()
        self.inst = rig.instance("foxglove")
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            rig.stop(p)
        super().tearDown()

    def start_scope(self, *extra):
        exe = os.path.join(rig.BIN, "scope_server")
        p = subprocess.Popen([exe, "--instance", self.inst, "--port", "0", "--runs", self.tmp.name,
                              "--www", os.path.join(rig.ROOT, "scope", "www"), *extra],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        line = p.stdout.readline()
        self.assertIn("scope: http://127.0.0.1:", line)
        return line.split()[1].replace("http://", "ws://")

    def start_rig(self, experiment, duration):
        out = self.out("run")
        sets = [f'rig.instance="{self.inst}"', f"experiment.duration_s={duration}"]
        for role in ("plant", "controller"):
            self.procs.append(rig.start(role, experiment, out, sets))
        log = os.path.join(out, "controller.log")
        self.assertTrue(wait_for(lambda: os.path.exists(log) and "loop started" in open(log).read(), 30))
        return out

    def test_the_reference_client_plots_a_running_rig(self):
        url = self.start_scope()
        self.start_rig("single_rod_observer", 20)
        time.sleep(1.0)  # the hub attaches within 0.5 s
        d = result(foxglove_client(url, 3))
        self.assertEqual(d["protocol"], "foxglove.websocket.v1")
        self.assertEqual(d["serverInfo"]["capabilities"], [])  # read-only
        self.assertEqual([s for s in d["statuses"]], [])
        topics = set(d["channels"])
        for t in ("/plant/state", "/plant/valve", "/controller/sensors", "/controller/commands",
                  "/controller/law", "/controller/timing"):
            self.assertIn(t, topics)
        for t, c in d["channels"].items():
            self.assertEqual((c["encoding"], c["schemaEncoding"]), ("cdr", "ros2msg"), t)
            # 3 s at the tap's 100 samples a second: measured 295-298; bound 100 (stalls)
            self.assertGreater(d["messages"][t]["count"], 100, t)
        # the observer's table: position and the two chamber pressures, by name, with units
        sensors = {f["name"]: f["unit"] for f in d["channels"]["/controller/sensors"]["fields"]}
        self.assertEqual(sensors.get("sensor_p_a"), "")  # the tap carries names, not the table
        self.assertIn("x1_m", sensors)
        self.assertEqual(sensors["x1_m"], "m")
        # timestamps are the samples' rig time, increasing; positions the rig's
        timing = d["messages"]["/controller/timing"]
        t_col = [f["name"] for f in d["channels"]["/controller/timing"]["fields"]].index("t_s")
        stamps = [int(s) for s in timing["timestamps"]]
        self.assertEqual(stamps, sorted(stamps))
        self.assertEqual(stamps[5], round(timing["rows"][5][t_col] * 1e9))
        x1 = sorted(abs(r[0]) for r in d["messages"]["/plant/state"]["rows"])
        # The sine's 50 mm amplitude, tracked: the 90th percentile of |x1|, 0.988 of it on a
        # sine (a stall's transient moves a few samples: the largest was once 52.5 mm); measured
        # 49.3-49.4 mm, bounds 45 and 52 mm.
        p90 = x1[int(0.9 * (len(x1) - 1))]
        print(f"|x1| over the stream: p90 {p90 * 1e3:.2f} mm, max {x1[-1] * 1e3:.2f} mm")
        self.assertLess(p90, 0.052)
        self.assertGreater(p90, 0.045)

    def test_a_bad_client_message_gets_a_status_and_the_stream_goes_on(self):
        url = self.start_scope()
        self.start_rig("backstepping_table5", 20)
        time.sleep(1.0)
        d = result(foxglove_client(url, 2, "--send", '{"op": "clientAdvertise", "channels": []}'))
        self.assertEqual(len(d["statuses"]), 1)
        self.assertIn("read-only", d["statuses"][0]["message"])
        self.assertGreater(d["messages"]["/controller/sensors"]["count"], 50)
        d = result(foxglove_client(url, 1, "--send", "not json {"))
        self.assertIn("not a message of the protocol", d["statuses"][0]["message"])

    def test_the_connection_cap_holds_for_foxglove_clients(self):
        url = self.start_scope("--max-connections", "2")
        held = [foxglove_client(url, 3) for _ in range(2)]
        time.sleep(1.0)
        third = result(foxglove_client(url, 1))
        self.assertTrue(any("503" in s["message"] for s in third["statuses"]), third["statuses"])
        for p in held:
            d = result(p)
            self.assertEqual(d["protocol"], "foxglove.websocket.v1")
            self.assertEqual(d["statuses"], [])


if __name__ == "__main__":
    main()
