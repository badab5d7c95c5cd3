# SPDX-License-Identifier: MIT
"""SIGINT and SIGTERM end `kinetrack synth`, `eval` (during model generation)
and `track` within a second, leave no partial file, and `track` flushes the
poses it has.

Usage: signals_test.py KINETRACK OBJECTS_DIR WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

KINETRACK, OBJECTS, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
# The bound users are promised (docs/reliability.md). Measured on the 2-core
# development machine while two other builds ran: synth 0.06-0.11 s, eval
# (model generation) 0.01-0.02 s, track 0.02-0.08 s.
BOUND_S = 1.0
# Under `scripts/test --sanitize` the leak check at exit takes longer.
if "ASAN_OPTIONS" in os.environ:
    BOUND_S = 5.0
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def run(*args):
    result = subprocess.run([KINETRACK, *args], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"kinetrack {' '.join(args)} failed:\n{result.stdout}{result.stderr}")
    return result.stdout + result.stderr


def interrupt(args, after_s, sig, ready=lambda: True):
    """Starts kinetrack, sends `sig` `after_s` after `ready()` holds (polled
    for up to 60 s), returns (exit status, seconds from the signal to the
    exit, output)."""
    process = subprocess.Popen([KINETRACK, *args], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60
    while not ready() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(after_s)
    check(process.poll() is None, f"{args[0]} ended before the signal")
    sent = time.monotonic()
    process.send_signal(sig)
    try:
        output, _ = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        check(False, f"{args[0]} did not end within 30 s of the signal")
    elapsed = time.monotonic() - sent
    print(f"figure: {args[0]} ended {elapsed:.3f} s after {sig.name}, "
          f"exit status {process.returncode}")
    return process.returncode, elapsed, output


def leftovers(folder):
    """Temporary files of atomic writes (.<name>.tmp-<pid>-...)."""
    found = []
    for root, _, files in os.walk(folder):
        found += [os.path.join(root, f) for f in files if ".tmp-" in f]
    return found


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
objects = ["--objects", "kitchen_scale", "--objects-dir", OBJECTS,
           "--variants", "a_regular", "--supersampling", "1"]

# synth: a long sequence, interrupted once it renders (its first frame is
# written; before that, during set-up, a signal ends it at once).
long_dataset = os.path.join(WORK, "long")
first_frame = os.path.join(long_dataset, "kitchen_scale", "frames",
                           "a_regular0000.png")
status, elapsed, output = interrupt(
    ["synth", long_dataset, *objects, "--frames", "300"], 0.3, signal.SIGINT,
    lambda: os.path.exists(first_frame))
check(status == 130, f"synth: exit status {status}, expected 130:\n{output}")
check(elapsed < BOUND_S, f"synth: {elapsed:.2f} s after SIGINT")
check("interrupted" in output and "incomplete" in output,
      f"synth does not say the dataset is incomplete:\n{output}")
check(not leftovers(long_dataset), f"synth left {leftovers(long_dataset)}")
# Its unfinished sequence is refused, not evaluated as a short one.
result = subprocess.run([KINETRACK, "eval", long_dataset, "--n-divides", "1",
                         "--variants", "a_regular"],
                        capture_output=True, text=True)
check(result.returncode != 0 and
      "if kinetrack synth was interrupted" in result.stdout + result.stderr,
      f"eval accepted an interrupted dataset:\n{result.stdout}{result.stderr}")

# A short dataset for eval and track.
dataset = os.path.join(WORK, "dataset")
run("synth", dataset, *objects, "--frames", "30")

# eval: SIGTERM while the models (2562 views) are generated.
models = os.path.join(WORK, "models")
status, elapsed, output = interrupt(
    ["eval", dataset, "--modalities", "region_depth", "--variants", "a_regular",
     "--models", models],
    1.0, signal.SIGTERM)
check(status in (-signal.SIGTERM, 128 + signal.SIGTERM, 130),
      f"eval: exit status {status}:\n{output}")
check(elapsed < BOUND_S, f"eval: {elapsed:.2f} s after SIGTERM")
partial = [f for f in os.listdir(models) if f.endswith(".bin")] \
    if os.path.isdir(models) else []
check(not partial, f"eval left model files of an unfinished generation: {partial}")
check(not leftovers(WORK), f"eval left {leftovers(WORK)}")

# track: paced at 33 ms per cycle (30 frames, about 1 s), SIGINT once it
# has written its first poses.
configs = os.path.join(WORK, "configs")
run("eval", dataset, "--modalities", "region", "--n-divides", "1",
    "--variants", "a_regular", "--write-configs", configs)
sequence = os.path.join(configs, "kitchen_scale", "a_regular")
tracker_file = os.path.join(sequence, "rbot_evaluator.yaml")
with open(tracker_file) as f:
    text = f.read()
with open(tracker_file, "w") as f:
    f.write(text.replace("synchronize_cameras: 1", "synchronize_cameras: 0"))
poses = os.path.join(WORK, "poses.jsonl")
status, elapsed, output = interrupt(
    ["track", os.path.join(sequence, "config.yaml"), "--headless",
     "--poses", poses], 0.3, signal.SIGINT,
    lambda: os.path.exists(poses) and os.path.getsize(poses) > 0)
check(status == 0, f"track: exit status {status}:\n{output}")
check(elapsed < BOUND_S, f"track: {elapsed:.2f} s after SIGINT")
check("(interrupted)" in output, f"track does not say it was interrupted:\n{output}")
with open(poses) as f:
    lines = f.read().splitlines()
tracked = [int(w) for w in output.split("tracked ")[1].split()[:1]] \
    if "tracked " in output else [-1]
check(0 < len(lines) < 30 and len(lines) == tracked[0],
      f"track wrote {len(lines)} pose lines for {tracked[0]} frames")
for line in lines:
    try:
        record = json.loads(line)
        check(len(record["optimizers"][0]["links"][0]["link2world_pose"]) == 16,
              f"a pose line lacks its pose: {line}")
    except (ValueError, KeyError, IndexError):
        check(False, f"a pose line is not a whole record: {line!r}")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("all signal checks passed")
