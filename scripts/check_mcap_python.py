"""Reads the logs of stopped and killed runs with the official Python MCAP reader.

    python3 -m venv .venv && .venv/bin/pip install mcap==1.6.0
    .venv/bin/python scripts/check_mcap_python.py [target/release/rhyloc]

1. `deploy --sim --realtime --log F`, SIGINT after 2 s: exits 130, and `mcap.reader.make_reader`
   (the seeking reader: footer, summary, chunk indexes) reads every message of F, as many as
   the summary's statistics count, with CRCs checked.
2. The same killed with SIGKILL: the partial `F.tmp` is read by the stream reader up to its
   cut (at least 1 s of messages), and `rhyloc log recover` writes F, which the seeking
   reader reads whole with the same messages.
Exits non-zero, naming the failed check, on any miss.
"""
import os
import signal
import subprocess
import sys
import tempfile
import time

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Message

RUN_S = 2.0
EXIT_WITHIN_S = 0.5
MIN_SPAN_S = 1.0


def fail(what):
    print(f"check_mcap_python: FAILED: {what}", file=sys.stderr)
    sys.exit(1)


def start_deploy(binary, log):
    """deploy with SIGINT and SIGTERM at their defaults in the child."""
    def defaults():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    return subprocess.Popen(
        [binary, "deploy", "--sim", "--realtime", "--duration", "60", "--log", log],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, preexec_fn=defaults)


def read_whole(path):
    """Every message through the seeking reader, and the summary's message count."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            fail(f"{path}: no summary statistics")
        n = sum(1 for _ in reader.iter_messages(log_time_order=False))
        return n, summary.statistics.message_count


def read_to_cut(path):
    """Messages the stream reader gets before the file's cut, and their span in seconds."""
    n, first, last = 0, None, None
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Message):
                    n += 1
                    first = record.log_time if first is None else min(first, record.log_time)
                    last = record.log_time if last is None else max(last, record.log_time)
        except (McapError, EOFError, ValueError) as cut:
            print(f"  stream reader stopped at the cut: {type(cut).__name__}")
    span = 0.0 if first is None else (last - first) * 1e-9
    return n, span


def stopped_by_sigint(binary, folder):
    log = os.path.join(folder, "int.mcap")
    child = start_deploy(binary, log)
    time.sleep(RUN_S)
    if child.poll() is not None:
        fail(f"deploy ended before the signal: {child.stderr.read().decode()}")
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    try:
        code = child.wait(timeout=5.0)
    except subprocess.TimeoutExpired:
        child.kill()
        fail("deploy still running 5 s after SIGINT")
    took = time.monotonic() - sent
    if code != 130:
        fail(f"deploy exited {code} on SIGINT, not 130: {child.stderr.read().decode()}")
    if took > EXIT_WITHIN_S:
        fail(f"deploy took {took:.3f} s to exit after SIGINT (at most {EXIT_WITHIN_S})")
    n, counted = read_whole(log)
    print(f"SIGINT: exit 130 in {took:.3f} s; {log}: {n} messages, summary {counted}")
    if n != counted or n < 1000:
        fail(f"{log}: {n} messages read, the summary counts {counted}")


def killed(binary, folder):
    log = os.path.join(folder, "killed.mcap")
    child = start_deploy(binary, log)
    time.sleep(RUN_S)
    child.kill()
    child.wait()
    partial = log + ".tmp"
    if not os.path.exists(partial):
        fail(f"no partial log {partial} after SIGKILL")
    n, span = read_to_cut(partial)
    print(f"SIGKILL: {partial}: {n} messages over {span:.2f} s before the cut")
    if span < MIN_SPAN_S:
        fail(f"{partial}: {span:.2f} s of messages, fewer than {MIN_SPAN_S}")
    out = subprocess.run([binary, "log", "recover", partial], capture_output=True)
    if out.returncode != 0:
        fail(f"log recover: {out.stderr.decode()}")
    whole, counted = read_whole(log)
    print(f"  log recover: {log}: {whole} messages, summary {counted}")
    if whole != n or counted != n:
        fail(f"recovered {log}: {whole} messages, summary {counted}, the cut had {n}")


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/rhyloc"
    with tempfile.TemporaryDirectory() as folder:
        stopped_by_sigint(binary, folder)
        killed(binary, folder)
    print("check_mcap_python: ok")


if __name__ == "__main__":
    main()
