#!/usr/bin/env python3
"""SIGKILLs a tool in the middle of writing its output and checks that the previous output
survives byte for byte.

  kill-mid-write.py OUTPUT -- COMMAND [ARGS...]

OUTPUT must exist. The command is started, the folder of OUTPUT is polled until the tool's
temporary file (.<name>.tmp.XXXXXX) appears, and the tool is then killed with SIGKILL. Prints
what it saw; exits 1 when the temporary file never appeared (the kill did not land mid-write),
when the tool was not killed, or when OUTPUT changed."""
import os
import signal
import subprocess
import sys
import time

out = sys.argv[1]
cmd = sys.argv[3:] if sys.argv[2] == "--" else sys.argv[2:]
folder = os.path.dirname(os.path.abspath(out))
prefix = "." + os.path.basename(out) + ".tmp."
before = open(out, "rb").read()
leftovers = lambda: sorted(n for n in os.listdir(folder) if n.startswith(prefix))
assert not leftovers(), "temporary files before the run: %s" % leftovers()

proc = subprocess.Popen(cmd)
seen = None
deadline = time.monotonic() + 120
while proc.poll() is None and time.monotonic() < deadline:
    temps = leftovers()
    if temps:
        size = os.path.getsize(os.path.join(folder, temps[0]))
        if size > 0:  # writing has begun
            proc.send_signal(signal.SIGKILL)
            seen = size
            break
    time.sleep(0.0005)
rc = proc.wait()
after = open(out, "rb").read()
ok = True
if seen is None:
    print("kill-mid-write: the temporary file never appeared before the tool exited (rc %d)" % rc)
    ok = False
else:
    print("kill-mid-write: killed while the temporary file held bytes")
if rc != -signal.SIGKILL:
    print("kill-mid-write: the tool was not killed (rc %d)" % rc)
    ok = False
if after != before:
    print("kill-mid-write: the previous output CHANGED")
    ok = False
else:
    print("kill-mid-write: previous output intact (%d bytes)" % len(after))
print("kill-mid-write: temporary files left: %d" % len(leftovers()))
for n in leftovers():
    os.unlink(os.path.join(folder, n))
sys.exit(0 if ok else 1)
