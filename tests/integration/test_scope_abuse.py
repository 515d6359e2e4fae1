#!/usr/bin/python3
"""One bad client cannot end the scope or starve the others: scope_server on loopback against
malformed HTTP, a bad WebSocket upgrade, a 1 MB header, a request sent a byte at a time, 300
connections at once, more than its cap, and clients that never read. After each the server is
up and serves a normal page within 1 s; its memory stays flat. Bounded in count and time."""
import base64
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import hil_rig as rig  # noqa: E402

REQUEST_TIMEOUT_S = 2.0  # the server's --request-timeout and --send-timeout here


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class ScopeAbuse(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hil_abuse_")
        exe = os.path.join(rig.BIN, "scope_server")
        cls.proc = subprocess.Popen(
            [exe, "--instance", rig.instance("abuse"), "--port", "0", "--runs", cls.tmp,
             "--www", os.path.join(rig.ROOT, "scope", "www"),
             "--request-timeout", str(REQUEST_TIMEOUT_S), "--send-timeout", str(REQUEST_TIMEOUT_S)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = cls.proc.stdout.readline()
        assert "scope: http://127.0.0.1:" in line, line
        cls.url = line.split()[1]
        cls.port = int(cls.url.rstrip("/").rsplit(":", 1)[1])
        cls.rss_start_kb = None

    @classmethod
    def tearDownClass(cls):
        cls.proc.terminate()
        try:
            cls.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            cls.proc.kill()

    def connect(self):
        s = socket.create_connection(("127.0.0.1", self.port), timeout=5)
        return s

    def assert_serves_a_page(self, what):
        """The server is up and a normal page comes within 1 s."""
        self.assertIsNone(self.proc.poll(), f"scope_server ended after {what}")
        t = time.monotonic()
        with urllib.request.urlopen(self.url, timeout=5) as r:
            body = r.read()
            self.assertEqual(r.status, 200, what)
        took = time.monotonic() - t
        print(f"{what}: page in {took * 1e3:.0f} ms")
        self.assertIn(b"<html", body.lower())
        self.assertLess(took, 1.0, what)

    def answer_of(self, s, limit=4096):
        s.settimeout(5)
        data = b""
        try:
            while len(data) < limit:
                chunk = s.recv(4096)
                if not chunk:
                    break
                data += chunk
        except (socket.timeout, ConnectionResetError):
            pass
        return data

    def test_0_baseline(self):
        self.assert_serves_a_page("start")
        type(self).rss_start_kb = rss_kb(self.proc.pid)

    def test_1_malformed_http(self):
        for junk in (b"GARBAGE\r\n\r\n", b"GET / HTTP/9.9\r\n\r\n", b"\x00\xff\xfe\r\n\r\n",
                     b"GET / HTTP/1.1\r\nContent-Length: -5\r\n\r\n",
                     b"POST /api/change HTTP/1.1\r\nContent-Length: 99999999\r\n\r\nx"):
            s = self.connect()
            s.sendall(junk)
            answer = self.answer_of(s)
            s.close()
            self.assertFalse(answer.startswith(b"HTTP/1.1 200"), junk)
        self.assert_serves_a_page("malformed HTTP")

    def test_2_bad_websocket_upgrades(self):
        key = base64.b64encode(os.urandom(16)).decode()
        for head in ("GET /live HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\r\n",
                     f"GET /live HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                     f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 99\r\n\r\n",
                     f"GET /nowhere HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                     f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"):
            s = self.connect()
            s.sendall(head.encode())
            answer = self.answer_of(s)
            s.close()
            self.assertFalse(answer.startswith(b"HTTP/1.1 101"), head)
        self.assert_serves_a_page("bad WebSocket upgrades")

    def test_3_a_header_of_one_megabyte(self):
        s = self.connect()
        try:
            s.sendall(b"GET / HTTP/1.1\r\nX-Big: " + b"a" * (1 << 20) + b"\r\n\r\n")
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server stopped reading at its limit and closed
        answer = self.answer_of(s)
        s.close()
        self.assertFalse(answer.startswith(b"HTTP/1.1 200"))
        self.assert_serves_a_page("1 MB header")

    def test_4_a_byte_at_a_time(self):
        # Each byte 0.25 s after the last: the whole request would take 4 s, beyond the server's
        # request timeout (2 s): it is cut off within the timeout and the watchdog's 0.1 s.
        s = self.connect()
        t = time.monotonic()
        closed_after = None
        for b in b"GET / HTTP/1.1\r\nHost: x\r\n\r\n":
            try:
                s.send(bytes([b]))
            except (BrokenPipeError, ConnectionResetError):
                closed_after = time.monotonic() - t
                break
            s.settimeout(0.25)
            try:
                if s.recv(1) == b"":
                    closed_after = time.monotonic() - t
                    break
            except socket.timeout:
                pass
        s.close()
        print(f"a byte at a time: cut off after {closed_after} s")
        self.assertIsNotNone(closed_after, "a request sent a byte at a time was never cut off")
        self.assertLess(closed_after, REQUEST_TIMEOUT_S + 1.0)
        self.assert_serves_a_page("a byte at a time")

    def test_5_three_hundred_connections_at_once(self):
        idle = [self.connect() for _ in range(300)]
        try:
            self.assert_serves_a_page("300 idle connections open")
        finally:
            for s in idle:
                s.close()
        self.assert_serves_a_page("after 300 connections")

    def test_6_beyond_the_cap_503(self):
        # A server of its own with a small cap and a long request timeout, so that the idle
        # connections hold their places: the one past the cap is refused at once.
        exe = os.path.join(rig.BIN, "scope_server")
        p = subprocess.Popen([exe, "--instance", rig.instance("cap"), "--port", "0", "--runs", self.tmp,
                              "--www", os.path.join(rig.ROOT, "scope", "www"),
                              "--max-connections", "40", "--request-timeout", "60"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            port = int(p.stdout.readline().split()[1].rstrip("/").rsplit(":", 1)[1])
            idle = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(40)]
            time.sleep(0.5)  # all accepted
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            answer = self.answer_of(s, limit=64)
            s.close()
            print(f"beyond the cap of 40: {answer[:32]!r}")
            self.assertTrue(answer.startswith(b"HTTP/1.1 503"), answer[:80])
            for c in idle:
                c.close()
            time.sleep(0.5)
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
                self.assertEqual(r.status, 200)
        finally:
            p.terminate()
            p.wait(timeout=10)

    def test_7_clients_that_never_read(self):
        # Pipelined requests for the largest file and a WebSocket, never read: the server's
        # writes block, its send timeout cuts them off.
        stuck = []
        for _ in range(5):
            s = self.connect()
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            s.sendall(b"GET /dygraph.min.js HTTP/1.1\r\nHost: x\r\n\r\n" * 50)
            stuck.append(s)
        key = base64.b64encode(os.urandom(16)).decode()
        ws = self.connect()
        ws.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        ws.sendall((f"GET /live HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                    f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
        stuck.append(ws)
        self.assert_serves_a_page("clients that never read")
        time.sleep(REQUEST_TIMEOUT_S + 1.0)
        for s in stuck:
            s.close()
        self.assert_serves_a_page("after the clients that never read")

    def test_8_memory_stays_flat(self):
        # A second round of the same abuse must not grow the server: what the first round's
        # threads left (allocator arenas, stacks given back) is its resident size from now on.
        time.sleep(REQUEST_TIMEOUT_S + 0.5)
        after_first = rss_kb(self.proc.pid)
        for t in (self.test_1_malformed_http, self.test_2_bad_websocket_upgrades,
                  self.test_3_a_header_of_one_megabyte, self.test_5_three_hundred_connections_at_once,
                  self.test_7_clients_that_never_read):
            t()
        time.sleep(REQUEST_TIMEOUT_S + 0.5)
        after_second = rss_kb(self.proc.pid)
        print(f"resident: {self.rss_start_kb} kB at start, {after_first} kB after one round of "
              f"abuse, {after_second} kB after a second")
        self.assertLess(after_second, after_first + 4096)


if __name__ == "__main__":
    rig.main()
