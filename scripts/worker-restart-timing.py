#!/usr/bin/env python3
"""SIGKILL-to-restart timing of the mesh worker under `haptic-server launch` (docs/reliability.md,
Process faults): starts launch (ring, 500 Hz, 40 s), SIGKILLs its worker three times 4 s apart
and prints, per kill, when launch restarted it and the lines that followed (the new worker's
scene load, the server's once-a-second servo line). Measurements, not assertions.

    cargo build -p haptic-server -p mesh-worker && python3 scripts/worker-restart-timing.py
    BIN_DIR=target/release python3 scripts/worker-restart-timing.py
"""
import subprocess, time, os, signal, threading, sys
repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
bin_dir = os.path.abspath(os.environ.get("BIN_DIR", os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(repo, "target")), "debug")))
env = dict(os.environ, HAPTIC_SERVER_WORKER_BIN=f"{bin_dir}/mesh-worker")
p = subprocess.Popen([f"{bin_dir}/haptic-server", "launch", "--duration-s", "40", "--prefix", f"meas{os.getpid()}", "--rate-hz", "500"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=repo)
lines = []
def reader():
    for l in p.stderr:
        lines.append((time.monotonic(), l.rstrip()))
threading.Thread(target=reader, daemon=True).start()
def children(pid):
    out = []
    for t in os.listdir(f"/proc/{pid}/task"):
        try:
            out += open(f"/proc/{pid}/task/{t}/children").read().split()
        except OSError:
            pass
    return [int(c) for c in out]
def worker_pid():
    for c in children(p.pid):
        try:
            if "mesh-worker" in open(f"/proc/{c}/cmdline").read():
                return c
        except OSError:
            pass
def wait_line(pred, since, timeout=60):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for t, l in list(lines):
            if t >= since and pred(l):
                return t, l
        time.sleep(0.005)
    return None, None
# first: the worker's first frame published
t0 = time.monotonic()
t, l = wait_line(lambda l: "[worker]" in l and ("mesh" in l.lower() or "frame" in l.lower()), t0, 120)
time.sleep(3)
print("startup line:", l, file=sys.stderr)
for k in range(3):
    w = worker_pid()
    tk = time.monotonic()
    os.kill(w, signal.SIGKILL)
    tr, lr = wait_line(lambda l: "mesh-worker restarted" in l, tk)
    # the new worker's lines after the restart
    time.sleep(4)
    after = [(round(t - tk, 3), l) for t, l in lines if t >= tk]
    print(f"kill {k+1}: restarted after {tr - tk:.3f} s", file=sys.stderr)
    for a in after[:14]:
        print("   ", a, file=sys.stderr)
p.send_signal(signal.SIGINT)
out, _ = p.communicate(timeout=60)
print("exit", p.returncode, file=sys.stderr)
print(out.strip().splitlines()[-3:] if out else "", file=sys.stderr)
