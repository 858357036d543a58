# Usage: long-path.py N [--name L] TOOL ARGS... (the output path is appended)
# Makes folders under ./deep-N so that an absolute output path of exactly N bytes fits (with
# --name, a file name of L bytes; otherwise one of 150 to 255), runs the
# tool with that path last, and prints its exit code, the path's length, whether the output
# equals short.mtp (written beforehand by the test) and whether a temporary file is left.
import os
import subprocess
import sys

n = int(sys.argv[1])
cmd = sys.argv[2:]
name = None
if cmd[0] == "--name":
    name, cmd = int(cmd[1]), cmd[2:]
path = os.path.abspath("deep-%d-%s" % (n, name))
want = name if name else 150
rem = n - len(path) - 1  # bytes left for the file name after the last "/"
while rem > (name if name else 255):  # folders of up to 200 bytes, leaving the name's bytes
    path = os.path.join(path, "d" * min(200, rem - 1 - want))
    rem = n - len(path) - 1
os.makedirs(path, exist_ok=True)
name_len = rem
out = os.path.join(path, "o" * name_len)
assert len(out) == n, (len(out), n)
code = subprocess.call(cmd + [out], stderr=subprocess.DEVNULL)
same = os.path.exists(out) and open(out, "rb").read() == open("short.mtp", "rb").read()
temps = [f for f in os.listdir(path) if ".tmp." in f]
print(code, len(out), same, "temp" if temps else "no-temp")
