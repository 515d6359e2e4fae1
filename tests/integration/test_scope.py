#!/usr/bin/python3
"""The live scope over a real-time rig: scope_server attaches by instance name, samples flow,
headless Chromium renders the page with plotted lines (checked in the screenshot's pixels, not
just that a file came out), the scope follows the rig when it stops and a new one starts, it
opens a finished run folder, and it serves nothing outside its page, the charting library and
the run folders' CSV files. Without Chromium the page checks report themselves skipped."""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request
import zlib

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def png_rows(path):
    """Pixels of an 8-bit RGB(A) PNG, as rows of bytes, and the bytes per pixel."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat = 8, b""
    while pos < len(data):
        n, typ = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if typ == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and ctype in (2, 6) and interlace == 0, "unexpected PNG format"
        elif typ == b"IDAT":
            idat += body
    bpp = 3 if ctype == 2 else 4
    raw, stride, prev, rows, i = zlib.decompress(idat), w * bpp, bytearray(w * bpp), [], 0
    for _ in range(h):
        f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b, c = prev[x], (prev[x - bpp] if x >= bpp else 0)
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return rows, bpp


def colored_pixels(path, from_row=100):
    """Strongly coloured pixels below the header: the plotted lines (the page is otherwise
    white, grey and dark blue-grey; the check boxes add a few thousand)."""
    rows, bpp = png_rows(path)
    n = 0
    for r in rows[from_row:]:
        for x in range(0, len(r), bpp):
            if max(r[x], r[x + 1], r[x + 2]) - min(r[x], r[x + 1], r[x + 2]) > 90:
                n += 1
    return n


class Scope(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="hil_scope_")
        self.inst = rig.instance("scope")
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def start_scope(self):
        exe = os.path.join(rig.BIN, "scope_server")
        p = subprocess.Popen([exe, "--instance", self.inst, "--port", "0", "--runs", self.tmp,
                              "--www", os.path.join(rig.ROOT, "scope", "www")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        line = p.stdout.readline()
        self.assertIn("scope: http://127.0.0.1:", line, p.stderr.read() if p.poll() is not None else "")
        return line.split()[1]  # http://127.0.0.1:PORT/

    def get(self, url):
        with urllib.request.urlopen(url, timeout=5) as r:
            return r.status, r.read()

    def status(self, url):
        import json
        return json.loads(self.get(url + "api/status")[1])

    def start_rig(self, name, duration):
        out = os.path.join(self.tmp, name)
        sets = [f'rig.instance="{self.inst}"', f"experiment.duration_s={duration}"]
        for role in ("plant", "controller"):
            self.procs.append(rig.start(role, "backstepping_table5", out, sets))
        return out

    def screenshot(self, url, path):
        if CHROMIUM is None:
            self.skipTest("chromium is not installed (Debian package chromium): page not checked")
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
               "--window-size=1400,1800", "--virtual-time-budget=3000", f"--screenshot={path}",
               url]
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        except subprocess.TimeoutExpired:
            # Headless chromium now and then hangs on a loaded machine (a CI run: 120 s on a
            # page it draws in 2 s here): the browser, not the page; once more.
            print(f"chromium hung on {url}: once more")
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if not os.path.exists(path):
            self.skipTest(f"chromium could not start here (exit {r.returncode}): "
                          f"{r.stderr.strip()[-300:]}")

    def test_live_page_follows_the_rig_and_opens_a_run(self):
        url = self.start_scope()
        self.assertFalse(self.status(url)["plant"]["attached"])  # no rig yet: it waits
        shot = os.path.join(self.tmp, "empty.png")
        self.screenshot(url, shot)
        blank = colored_pixels(shot)  # legends and check boxes, no lines
        self.start_rig("live", 10)
        self.assertTrue(rig.wait_for(lambda: self.status(url)["controller"]["samples"] > 100, 15))
        s1 = self.status(url)
        time.sleep(1.0)
        s2 = self.status(url)
        # 100 samples a second each (rig.scope_decimation 10 at 1 kHz): measured 99-101 in 1 s;
        # bound 60 (the VM's stalls, a loaded writer thread).
        for side in ("plant", "controller"):
            self.assertTrue(s2[side]["attached"], side)
            self.assertGreater(s2[side]["samples"] - s1[side]["samples"], 60, side)
        # Charts 7 s long (of the 10 s window) before the picture.
        self.assertTrue(rig.wait_for(lambda: self.status(url)["controller"]["samples"] > 700, 15))
        shot = os.path.join(self.tmp, "live.png")
        self.screenshot(url, shot)
        # The lines add coloured pixels to the page without data: measured +8100..+9300 with
        # 7 s of backstepping (15584 without data) in a window of 1400 x 1800, which holds every
        # chart (in 1400 x 1100 the lowest charts fell below it once the signal table's row
        # came above them: +5700..+6200); bound +6000.
        n = colored_pixels(shot)
        print(f"live page: {n} coloured pixels, {blank} without data")
        self.assertGreater(n - blank, LINES_BOUND)
        # The rig ends: its taps go, the scope says so, and attaches to the next rig.
        for p in self.procs[1:]:
            self.assertEqual(p.wait(timeout=60), 0)
        self.assertTrue(rig.wait_for(lambda: not self.status(url)["plant"]["attached"], 5))
        self.start_rig("again", 3)
        self.assertTrue(rig.wait_for(lambda: self.status(url)["plant"]["generation"] == 2 and
                                     self.status(url)["plant"]["attached"], 15))
        # A finished run folder, from its CSV files; drawn once the second rig is done, so that
        # the browser does not run beside two real-time loops on both cores.
        for p in self.procs[-2:]:  # its plant and controller (the first is the scope server)
            self.assertEqual(p.wait(timeout=60), 0)
        shot = os.path.join(self.tmp, "run.png")
        self.screenshot(url + "?run=live", shot)
        n = colored_pixels(shot)
        print(f"run folder page: {n} coloured pixels")  # measured 29693 (10 s of the run)
        self.assertGreater(n - blank, LINES_BOUND)

    def test_a_run_of_another_signal_table_lists_and_plots_its_signals(self):
        # The observer's table (position, p_a, p_b, the valve): the page lists those four,
        # charts the two pressures (the table's beyond the paper's) and hides the load-pressure
        # chart, which this table has no signal for.
        out = os.path.join(self.tmp, "observer")
        r = rig.run_hil(rig.experiment("single_rod_observer"), out, extra=["--lockstep"])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        url = self.start_scope()
        if CHROMIUM is None:
            self.skipTest("chromium is not installed (Debian package chromium): page not checked")
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=4000",
               "--dump-dom", url + "?run=observer"]
        try:
            dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
        except subprocess.TimeoutExpired:
            self.skipTest("chromium hung (a loaded machine): page not checked")
        if "signal table" not in dom:
            self.skipTest("chromium drew no page here")
        self.assertIn("signal table (4)", dom)
        for name in ("position", "p_a", "p_b", "valve_current"):
            self.assertIn(f'data-signal="{name}"', dom)
        self.assertNotIn('data-signal="velocity"', dom)
        self.assertIn("sensor p_a (controller's sensor_p_a)", dom)
        self.assertIn("sensor p_b (controller's sensor_p_b)", dom)
        self.assertRegex(dom, r'<div class="panel" hidden=""><h2>load pressure')

    def test_serves_only_its_own_files(self):
        url = self.start_scope()
        self.assertEqual(self.get(url)[0], 200)
        self.assertEqual(self.get(url + "dygraph.min.js")[0], 200)
        os.makedirs(os.path.join(self.tmp, "r1"))
        with open(os.path.join(self.tmp, "r1", "plant.csv"), "w") as f:
            f.write("k,t_s\n0,0\n")
        with open(os.path.join(self.tmp, "r1", "secret.txt"), "w") as f:
            f.write("no")
        self.assertIn(b'"r1"', self.get(url + "api/runs")[1])
        self.assertEqual(self.get(url + "api/run/r1/plant.csv")[1], b"k,t_s\n0,0\n")
        for bad in ("api/run/r1/secret.txt", "api/run/..%2Fr1/plant.csv", "api/run/../r1/plant.csv",
                    "..%2F..%2Fetc%2Fpasswd", "api/run/.hidden/plant.csv", "scope_server.cpp"):
            with self.assertRaises(urllib.error.HTTPError, msg=bad) as e:
                self.get(url + bad)
            self.assertEqual(e.exception.code, 404, bad)
        req = urllib.request.Request(url + "api/status", data=b"x", method="POST")
        with self.assertRaises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(req, timeout=5)
        self.assertEqual(e.exception.code, 405)


LINES_BOUND = 6000  # coloured pixels the plotted lines add, at least (see above)

if __name__ == "__main__":
    rig.main()
