#!/usr/bin/python3
"""The console: live changes to a running rig. A [[schedule]] change is applied at its sample in
lock-step and changes the run from there on, not before. Through the scope's page in headless
Chromium, a gain change is applied and the controller's telemetry shows it from the time the page
reported; a bad value is rejected on the page and changes nothing; the run folder's config.toml
repeats the run with its live change. Listening beyond localhost, a client without the token
changes nothing. Without Chromium the page test reports itself skipped."""
import json
import os
import pwd
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import browser  # noqa: E402
import hil_rig as rig  # noqa: E402
from test_scope import LINES_BOUND, colored_pixels  # noqa: E402


def changes_column(out, role="controller"):
    """(t_s, changes) of every row of a process's CSV."""
    return [(float(r["t_s"]), int(r["changes"])) for r in rig.load_csv(os.path.join(out, role + ".csv"))]


def first_with(rows, n):
    return next((t for t, c in rows if c >= n), None)


class Console(unittest.TestCase):
    tests_started = 0

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="hil_console_")
        # A rig instance of each test's own: a console socket that outlives its test (the
        # stand-in's below, a process being stopped) cannot take the next test's name.
        Console.tests_started += 1
        self.inst = rig.instance(f"console{Console.tests_started}")
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            rig.stop(p)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def experiment_file(self, extra=""):
        """The PID experiment with its plant file by absolute path, plus `extra`."""
        with open(rig.experiment("pid")) as f:
            text = f.read().replace('"../plant/', '"' + os.path.join(rig.ROOT, "config", "plant") + "/")
        path = os.path.join(self.tmp, "pid_console.toml")
        with open(path, "w") as f:
            f.write(text + extra)
        return path

    def start_rig(self, name, duration):
        out = os.path.join(self.tmp, name)
        cmd = [os.path.join(rig.ROOT, "scripts", "run_hil.sh"), self.experiment_file(), "--out", out,
               "--no-build", "--no-plots", "--duration", str(duration),
               "--set", f'rig.instance="{self.inst}"']
        self.procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        return out, self.procs[-1]

    def start_scope(self, *extra):
        p = subprocess.Popen([os.path.join(rig.BIN, "scope_server"), "--instance", self.inst,
                              "--port", "0", "--runs", self.tmp,
                              "--www", os.path.join(rig.ROOT, "scope", "www"), *extra],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        line = p.stdout.readline()
        self.assertIn("scope: http://", line, p.stderr.read() if p.poll() is not None else "")
        port = re.search(r":(\d+)/", line).group(1)
        return f"http://127.0.0.1:{port}/", p

    def post(self, url, body, token=None):
        headers = {"Content-Type": "text/plain"}
        if token is not None:
            headers["X-Scope-Token"] = token
        req = urllib.request.Request(url + "api/change", data=body.encode(), method="POST", headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=10) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read())

    def live(self, url):
        with urllib.request.urlopen(url + "api/live", timeout=10) as r:
            return json.loads(r.read())

    def test_schedule_changes_the_run_from_its_sample_on(self):
        # The same seed in lock-step, with and without kp 1000 -> 3000 at 1.5 s.
        runs = {}
        for name, extra in (("plain", ""), ("scheduled", '\n[[schedule]]\ntime_s = 1.5\nset = "controller.pid.kp=3000"\n')):
            out = os.path.join(self.tmp, name)
            r = rig.run_hil(self.experiment_file(extra), out, extra=["--lockstep", "--duration", "3"])
            self.assertEqual(r.returncode, 0, r.stderr[-2000:])
            runs[name] = rig.load_csv(os.path.join(out, "controller.csv"))
        rows = changes_column(os.path.join(self.tmp, "scheduled"))
        self.assertEqual(first_with(rows, 1), 1.5)
        self.assertEqual(max(c for _, c in rows), 1)
        self.assertEqual(first_with(changes_column(os.path.join(self.tmp, "scheduled"), "plant"), 1), 1.5)
        before = [(a["u_ma"], b["u_ma"]) for a, b in zip(runs["plain"], runs["scheduled"]) if float(a["t_s"]) < 1.5]
        after = [(a["u_ma"], b["u_ma"]) for a, b in zip(runs["plain"], runs["scheduled"]) if float(a["t_s"]) >= 1.5]
        self.assertEqual(len(before), 1500)
        self.assertTrue(all(x == y for x, y in before), "the change acted before its time")
        # Three times the proportional gain on a 0.5 mm error: the command moves at the next sample.
        self.assertNotEqual(after[1][0], after[1][1])
        summary = rig.load_json(os.path.join(self.tmp, "scheduled", "summary.json"))
        self.assertEqual(summary["changes"], [{"source": "schedule", "set": "controller.pid.kp=3000",
                                               "time_s": 1.5, "applied_s": {"plant": 1.5, "controller": 1.5}}])

    def test_page_changes_a_gain_and_rejects_a_bad_value(self):
        try:
            page = browser.Browser()
        except browser.BrowserError as e:
            self.skipTest(f"chromium cannot start here: {e}")
        self.addCleanup(page.close)
        url, _ = self.start_scope()
        page.open(url)
        self.assertTrue(page.wait(lambda: "no rig" in page.text("console-msg"), 10), page.text("console-msg"))
        blank = os.path.join(self.tmp, "blank.png")
        page.screenshot(blank)
        out, run = self.start_rig("live", 9)
        # The page finds the rig, makes a field for each live key of its laws (none before), fills
        # in their values, and the charts fill.
        self.assertIsNone(page.eval("document.getElementById('pid-kp')"))
        self.assertTrue(page.wait(lambda: page.eval("(document.getElementById('pid-kp') || {}).value") == "1000", 20))
        self.assertEqual(page.eval("document.getElementById('backstepping-k3').value"), "320")
        status = lambda: json.loads(urllib.request.urlopen(url + "api/status", timeout=5).read())  # noqa: E731
        self.assertTrue(rig.wait_for(lambda: status()["controller"]["samples"] > 300, 20))
        page.type("pid-kp", "2500")
        page.click("set-pid")
        self.assertTrue(page.wait(lambda: "applied" in page.text("console-msg"), 10), page.text("console-msg"))
        msg = page.text("console-msg")
        applied_s = float(re.search(r"controller at t = ([0-9.]+) s", msg).group(1))
        page.type("pid-kp", "-5")
        page.click("set-pid")
        self.assertTrue(page.wait(lambda: "rejected" in page.text("console-msg"), 10), page.text("console-msg"))
        msg = page.text("console-msg")
        self.assertIn("controller.pid.kp", msg)
        self.assertIn("nothing changed", msg)
        page.type("free-set", "experiment.period_s=0.002")
        page.click("set-free")
        self.assertTrue(page.wait(lambda: "cannot change during a run" in page.text("console-msg"), 10),
                        page.text("console-msg"))
        self.assertTrue(rig.wait_for(lambda: status()["controller"]["samples"] > 500, 20))
        shot = os.path.join(self.tmp, "live.png")
        page.screenshot(shot)
        n, b = colored_pixels(shot), colored_pixels(blank)
        print(f"console page: {n} coloured pixels, {b} without a rig; change applied at {applied_s} s")
        # Measured +16800 with 6 s of PID on the charts; the bound is the scope test's.
        self.assertGreater(n - b, LINES_BOUND)
        self.assertEqual(run.wait(timeout=60), 0, run.stderr.read()[-2000:])
        # The telemetry shows the one change from the time the page reported, and no other.
        rows = changes_column(out)
        self.assertAlmostEqual(first_with(rows, 1), applied_s, places=6)
        self.assertEqual(max(c for _, c in rows), 1)
        summary = rig.load_json(os.path.join(out, "summary.json"))
        live = [c for c in summary["changes"] if c["source"] == "console"]
        self.assertEqual(len(live), 1, summary["changes"])
        self.assertEqual(live[0]["set"], "controller.pid.kp=2500")
        self.assertAlmostEqual(live[0]["applied_s"]["controller"], applied_s, places=6)
        with open(os.path.join(out, "events.log")) as f:
            self.assertIn("live change #1 'controller.pid.kp=2500' applied", f.read())
        # The run folder's config.toml repeats the run with its change (here in lock-step).
        again = os.path.join(self.tmp, "again")
        r = rig.run_hil(os.path.join(out, "config.toml"), again, extra=["--lockstep", "--duration", "9"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertAlmostEqual(first_with(changes_column(again), 1), applied_s, places=6)
        repeat = rig.load_json(os.path.join(again, "summary.json"))["changes"]
        self.assertEqual([(c["source"], c["set"]) for c in repeat], [("schedule", "controller.pid.kp=2500")])

    def test_a_change_one_process_refuses_is_undone_at_the_other(self):
        """A change is all or nothing: the plant applies its part, the controller (here a stand-in
        console that accepts the check and refuses the set) refuses its part, and the relay undoes
        the plant's, so that the two never disagree. Before, the plant kept it."""
        out = os.path.join(self.tmp, "half")
        plant = rig.start("plant", "pid", out, [f'rig.instance="{self.inst}"', "experiment.duration_s=20"])
        self.procs.append(plant)
        user = pwd.getpwuid(os.getuid()).pw_name
        fake = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        fake.bind("\0" + f"ehs-hil-{user}-{self.inst}-console-controller")
        fake.listen(4)
        asked = []

        def refuse_sets():
            while True:
                try:
                    c, _ = fake.accept()
                except OSError:
                    return
                line = c.makefile().readline().strip()
                asked.append(line.split(" ")[0])
                answer = ('{"ok":true}' if not line.startswith("set ")
                          else '{"ok":false,"error":"refused by the test"}')
                c.sendall((answer + "\n").encode())
                c.close()

        threading.Thread(target=refuse_sets, daemon=True).start()

        def close_fake():
            # Closing alone leaves the name bound while the thread waits in accept(): shutting
            # the listening socket down wakes it (Linux), and the name is free.
            try:
                fake.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            fake.close()
        self.addCleanup(close_fake)
        url, _ = self.start_scope()
        def plant_live():
            # Asked again if the plant's console misses the relay's second (a loaded machine).
            end = time.monotonic() + 20
            while time.monotonic() < end:
                got = self.live(url).get("plant")
                if got and got.get("ok"):
                    return got
                time.sleep(0.1)
            self.fail("the plant's console did not answer for 20 s")

        before = plant_live()["values"]["load.base_n"]
        code, body = self.post(url, "load.base_n=1234.5", token="")
        print(f"half-refused change: {code} {body}")
        self.assertEqual(code, 500, body)
        self.assertEqual(body["role"], "controller")
        self.assertTrue(body["undone"]["plant"]["ok"], body)
        self.assertIn("set", asked)
        after = plant_live()
        self.assertEqual(after["values"]["load.base_n"], before)
        self.assertEqual(after["changes"], [])
        rig.stop(plant)
        with open(os.path.join(out, "plant.log")) as f:
            log = f.read()
        self.assertIn("live change #1 'load.base_n=1234.5'", log)
        self.assertIn("live change #2 'undo #1'", log)

    def test_beyond_localhost_a_change_needs_the_token(self):
        url, scope = self.start_scope("--listen", "0.0.0.0")
        token = re.search(r"changes need the token ([0-9a-f]{32})", scope.stdout.readline()).group(1)
        # Far longer than the requests below take even on a loaded machine (a slow start and
        # the relay's time-outs once outlasted a 15 s run); stopped when they are done.
        out, run = self.start_rig("token", 120)
        self.assertTrue(rig.wait_for(lambda: self.live(url)["controller"] is not None, 20))
        self.assertTrue(self.live(url)["token_required"])
        for bad in (None, "", "local", token[:-1] + ("0" if token[-1] != "0" else "1")):
            status, answer = self.post(url, "controller.pid.kp=2500", bad)
            self.assertEqual(status, 403, (bad, answer))
            self.assertIn("token", answer["answer"]["error"])
        # The controller's console answers `get` within the relay's second, but not always on a
        # loaded machine (its thread shares the loop's core): ask again rather than read a
        # missing answer as a change (a CI run read null once).
        def changes():
            end = time.monotonic() + 10
            while time.monotonic() < end:
                got = (self.live(url)["controller"] or {}).get("changes")
                if got is not None:
                    return got
                time.sleep(0.1)
            self.fail("the controller's console did not answer for 10 s")

        self.assertEqual(changes(), [])
        status, answer = self.post(url, "controller.pid.kp=2500", token)
        self.assertEqual(status, 200, answer)
        self.assertEqual(changes(), ["controller.pid.kp=2500"])
        run.send_signal(signal.SIGINT)  # as Ctrl-C: both processes stop cleanly
        self.assertEqual(run.wait(timeout=60), 0, run.stderr.read()[-2000:])
        self.assertEqual(max(c for _, c in changes_column(out)), 1)


if __name__ == "__main__":
    rig.main()
