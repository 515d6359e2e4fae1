"""Helpers for the integration tests: start the real plant_sim and controller processes over the
real shared-memory wire, read what they wrote. Every test uses its own rig instance so that
nothing collides with another run on the machine."""
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.environ.get("HIL_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "../..")))
BIN = os.environ.get("HIL_BIN_DIR", os.path.join(ROOT, "build", "bin"))
EXPERIMENTS = os.path.join(ROOT, "config", "experiments")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from rig_names import PHASE, THETA  # noqa: E402,F401  (the names the rig defines once)
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else "python3"


def experiment(name):
    return os.path.join(EXPERIMENTS, name + ".toml")


def instance(tag):
    return f"itest-{tag}-{os.getpid()}"


def segment_path(inst):
    user = os.environ.get("USER") or __import__("pwd").getpwuid(os.getuid()).pw_name
    return f"/dev/shm/ehs-hil-{user}-{inst}-wire"


def start(role, exp, out, sets=(), extra=()):
    """Starts plant_sim or controller; returns the Popen."""
    exe = os.path.join(BIN, "plant_sim" if role == "plant" else "controller")
    cmd = [exe, "--config", experiment(exp) if not exp.endswith(".toml") else exp, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    cmd += list(extra)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


_runs = 0


def run_hil(exp, out, sets=(), extra=(), timeout=120):
    """scripts/run_hil.sh; a run given no rig.instance gets one of its own, so that a rig someone
    else runs on the machine (the default instance) cannot take its shared memory."""
    global _runs
    cmd = [os.path.join(ROOT, "scripts", "run_hil.sh"), exp, "--out", out, "--no-build", "--no-plots"]
    sets = list(sets)
    if not any(s.startswith("rig.instance=") for s in sets):
        _runs += 1
        sets.append(f'rig.instance="{instance(f"run{_runs}")}"')
    for s in sets:
        cmd += ["--set", s]
    cmd += list(extra)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


class RigTestCase(unittest.TestCase):
    """A test of the real processes with a fresh folder of its own (self.tmp, removed after):
    path() names a file in it, out() a run folder (made)."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix=f"hil_{type(self).__name__.lower()}_")

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, *p):
        return os.path.join(self.tmp.name, *p)

    def out(self, name):
        d = self.path(name)
        os.makedirs(d, exist_ok=True)
        return d


def summarize(out):
    subprocess.run([PY, os.path.join(ROOT, "scripts", "summarize.py"), out], check=True,
                   capture_output=True)
    return load_json(os.path.join(out, "summary.json"))


def load_json(path):
    with open(path) as f:
        return json.load(f)


def load_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def log_lines(out, role):
    with open(os.path.join(out, role + ".log")) as f:
        return f.read().splitlines()


def wait_for(pred, timeout, step=0.01):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return False


def stop(proc, sig=signal.SIGTERM, timeout=20):
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    return proc.returncode


def log_time_s(line):
    """The wall-clock time of a log line, in seconds of the day."""
    stamp = line.split(" ", 1)[0].split("T", 1)[1]
    h, m, sec = stamp.split(":")
    return int(h) * 3600 + int(m) * 60 + float(sec)


def loop_wall_time_s(out, role):
    """Wall time between a process's loop start and stop events."""
    lines = log_lines(out, role)
    start = next(l for l in lines if "loop started" in l)
    stop = next(l for l in lines if "loop stopped" in l)
    return log_time_s(stop) - log_time_s(start)


def main():
    """unittest's main for a test file run by ctest, which reports a skip as a skip
    (SKIP_RETURN_CODE 77), not as a pass: 1 if any test failed, 77 if any was skipped."""
    result = unittest.main(verbosity=2, exit=False).result
    sys.exit(1 if not result.wasSuccessful() else 77 if result.skipped else 0)
