#!/usr/bin/python3
"""A sweep's pair of workers: plant_sim --worker and controller --worker (rig/worker.hpp), on
a pair of cores, running case after case in lock-step. Each case is a whole run in a fresh rig
state; its record comes back in memory (no telemetry files unless the sweep keeps them). A case
that takes a worker down (a crash, a hang) takes only itself: the pair is stopped and started
again for the next case."""
import fcntl
import os
import signal
import subprocess
import threading
import time

import numpy as np

from sweep_plan import BIN

ROLES = (("plant", "plant_sim"), ("controller", "controller"))


class Reply:
    """What one worker said about one case."""

    def __init__(self):
        self.started = False  # it reached its loop (its first sample)
        self.records = None   # its record, as load_csv gives it (None: none came)
        self.code = None      # its exit code for the case (None: it said nothing, it died)


def read_reply(stream, reply):
    """Reads one case's reply: "started", an optional record, then "done CODE"."""
    while True:
        line = stream.readline()
        if not line:
            return  # the worker is gone
        word = line.split()
        if word == [b"started"]:
            reply.started = True
        elif len(word) == 4 and word[0] == b"records":
            rows, cols = int(word[2]), int(word[3])
            names = stream.readline().decode().strip().split(",")
            data = stream.read(rows * cols * 8)
            if len(data) != rows * cols * 8 or len(names) != cols:
                return
            if rows > 0:
                values = np.frombuffer(data, dtype="<f8").reshape(rows, cols)
                reply.records = np.rec.fromarrays(values.T, names=names)
        elif len(word) == 2 and word[0] == b"done":
            reply.code = int(word[1])
            return
        else:
            return  # not the protocol: treat the worker as gone


class WorkerPair:
    def __init__(self, cores, env=None):
        self.cores = cores
        self.env = env
        self.procs = {}
        self.errors = {}  # the lines each worker wrote to stderr for the case running now
        self.lock = threading.Lock()

    def start(self):
        self.procs = {}
        for role, exe in ROLES:
            p = subprocess.Popen([os.path.join(BIN, exe), "--worker", "--lockstep"],
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, env=self.env, start_new_session=True)
            try:  # a case's record in fewer, larger reads (Linux's F_SETPIPE_SZ; 64 kB else)
                fcntl.fcntl(p.stdout.fileno(), 1031, 1 << 20)
            except OSError:
                pass
            self.procs[role] = p
            self.errors[role] = []
            threading.Thread(target=self._drain, args=(role, p), daemon=True).start()

    def _drain(self, role, p):
        for line in p.stderr:
            with self.lock:
                lines = self.errors[role]
                lines.append(line.decode(errors="replace").rstrip())
                del lines[:-20]

    def stop(self):
        """Stops both."""
        for p in self.procs.values():
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for p in self.procs.values():
            p.wait()
            for f in (p.stdin, p.stdout, p.stderr):
                try:
                    f.close()
                except OSError:
                    pass
        self.procs = {}

    def run(self, config, out, sets, timeout_s):
        """Runs one case on the pair (started if it is not); returns {role: Reply} and, where
        the pair had to be stopped (a worker died, or the case took longer than timeout_s),
        {role: how it ended: its exit code or -signal, "hung" (past timeout_s) or "peer"
        (stopped because the other ended)}, else None."""
        if not self.procs or any(p.poll() is not None for p in self.procs.values()):
            self.stop()
            self.start()
        with self.lock:
            for role in self.errors:
                self.errors[role] = []
        line = ("\t".join(["case", config, out] + sets) + "\n").encode()
        replies = {role: Reply() for role, _ in ROLES}
        readers = []
        for role, _ in ROLES:
            p = self.procs[role]
            try:
                p.stdin.write(line)
                p.stdin.flush()
            except OSError:
                pass  # it died: its reply says so
            t = threading.Thread(target=read_reply, args=(p.stdout, replies[role]), daemon=True)
            t.start()
            readers.append(t)
        # Until both have answered; a worker that dies takes its peer's case down with it (in
        # lock-step the peer would wait for it), and so does a case past its time.
        deadline = time.monotonic() + timeout_s
        while any(t.is_alive() for t in readers) and time.monotonic() < deadline:
            if any(not t.is_alive() and replies[role].code is None
                   for t, (role, _) in zip(readers, ROLES)):
                break
            next(t for t in readers if t.is_alive()).join(0.02)
        ended = None
        if any(t.is_alive() for t in readers) or any(r.code is None for r in replies.values()):
            timed_out = time.monotonic() >= deadline
            # A worker whose pipe closed is exiting: its status comes a moment after the pipe.
            gone = {role for t, (role, _) in zip(readers, ROLES)
                    if not t.is_alive() and replies[role].code is None}
            ended = {}
            for role, p in self.procs.items():
                try:
                    code = p.wait(timeout=2.0) if role in gone else p.poll()
                except subprocess.TimeoutExpired:
                    code = None
                ended[role] = code if code is not None else "hung" if timed_out else "peer"
            self.stop()  # the readers end with the pipes
            for t in readers:
                t.join()
        return replies, ended

    def stderr_tail(self, role):
        with self.lock:
            return list(self.errors.get(role, []))
