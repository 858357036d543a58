#!/usr/bin/env python3
"""Runs a command under resource limits and exits with its exit status (128 + N after signal N).

  limit.py [--memory-mb M] [--file-size-bytes B] -- COMMAND [ARGS...]

--memory-mb limits the address space (RLIMIT_AS, like `ulimit -v`). AddressSanitizer reserves
terabytes of address space at start-up, so for a sanitized command the same budget is set as
ASAN_OPTIONS=max_allocation_size_mb=M:allocator_may_return_null=1 instead (one allocation larger
than M then fails as it would under the limit).
--file-size-bytes limits the size of any file the command writes (RLIMIT_FSIZE, like
`ulimit -f`) with SIGXFSZ ignored, so that a write beyond it fails with EFBIG, the way a full
disk makes it fail with ENOSPC."""
import argparse
import os
import resource
import shutil
import signal
import subprocess
import sys

p = argparse.ArgumentParser()
p.add_argument("--memory-mb", type=int)
p.add_argument("--file-size-bytes", type=int)
p.add_argument("command", nargs=argparse.REMAINDER)
a = p.parse_args()
cmd = a.command[1:] if a.command and a.command[0] == "--" else a.command
exe = shutil.which(cmd[0]) or cmd[0]
with open(exe, "rb") as f:
    sanitized = b"__asan_init" in f.read()
env = dict(os.environ)
if a.memory_mb and sanitized:
    env["ASAN_OPTIONS"] = ":".join(filter(None, [env.get("ASAN_OPTIONS", ""),
                                                 "max_allocation_size_mb=%d" % a.memory_mb,
                                                 "allocator_may_return_null=1"]))


def limits():
    if a.memory_mb and not sanitized:
        n = a.memory_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (n, n))
    if a.file_size_bytes is not None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (a.file_size_bytes, a.file_size_bytes))


r = subprocess.run(cmd, env=env, preexec_fn=limits)
sys.exit(128 - r.returncode if r.returncode < 0 else r.returncode)
