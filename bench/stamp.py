#!/usr/bin/env python3
"""bench/stamp.py LOG: copy stdin to stderr and write every line to LOG prefixed with the wall-clock time
of its arrival (seconds since the epoch, 3 decimals, a tab). A line ends at a newline or a carriage
return (progress bars redraw with \\r), so a redraw counts as output. bench/run-curved pipes the stderr of
`asmplan run` through it to measure the longest silence per stage (bench/curved_check.py)."""
import os
import sys
import time


def main():
    log = open(sys.argv[1], "w", buffering=1)
    log.write("%.3f\t<start>\n" % time.time())
    src = sys.stdin.buffer.raw
    pending = b""
    while True:
        chunk = src.read(65536)
        if not chunk:
            break
        os.write(2, chunk)
        now = time.time()
        pending += chunk.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        *done, pending = pending.split(b"\n")
        for line in done:
            if line.strip():
                log.write("%.3f\t%s\n" % (now, line.decode("utf-8", "replace")))
    if pending.strip():
        log.write("%.3f\t%s\n" % (time.time(), pending.decode("utf-8", "replace")))
    log.write("%.3f\t<end>\n" % time.time())


if __name__ == "__main__":
    main()
