#!/usr/bin/python3
"""The dataset loader turns hostile bytes into a DatasetError (so `ldem loop` exits 2 with a message
and no traceback): a CSV with one Latin-1 byte, a CSV with a NUL byte, a CSV field over the csv
module's limit, a PROVENANCE.md that is not UTF-8, and an experiment.toml nested 10,000 levels deep
(tomllib's RecursionError).

    /usr/bin/python3 tests/loop/test_dataset_inputs.py LDEM
"""

import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
MEASURED = os.path.join(ROOT, "validation", "measured")
from ldemloop.dataset import DatasetError, load_dataset

SOURCE = os.path.join(MEASURED, "kormeling_reinhardt_tpb")
failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def mutated(edit):
    """A copy of the dataset with `edit(folder)` applied."""
    folder = os.path.join(tempfile.mkdtemp(prefix="ldem_dataset_inputs_"), "ds")
    shutil.copytree(SOURCE, folder)
    edit(folder)
    return folder


def error_of(folder):
    try:
        load_dataset(folder)
    except DatasetError as e:
        return str(e)
    except Exception as e:  # noqa: BLE001 - the point: anything else is the bug
        return f"NOT A DatasetError: {type(e).__name__}: {e}"
    return "no error"


def append_bytes(name, data):
    def edit(folder):
        with open(os.path.join(folder, name), "ab") as fh:
            fh.write(data)
    return edit


def replace_file(name, data):
    def edit(folder):
        with open(os.path.join(folder, name), "wb") as fh:
            fh.write(data)
    return edit


csv_name = sorted(f for f in os.listdir(SOURCE) if f.endswith(".csv"))[0]
check("the unmodified dataset loads", error_of(SOURCE) == "no error", error_of(SOURCE))

latin1 = mutated(append_bytes(csv_name, "0.5,1.0 # caf\xe9\n".encode("latin-1")))
msg = error_of(latin1)
check("a CSV with one Latin-1 byte is a DatasetError naming the file, the byte and the line",
      msg.startswith(csv_name) and "not UTF-8" in msg and "0xe9" in msg and "(line " in msg, msg)

nul = mutated(append_bytes(csv_name, b"0.5,\x001.0\n"))
msg = error_of(nul)
check("a CSV with a NUL byte is a DatasetError", msg.startswith(csv_name) and "NUL" in msg, msg)

huge = mutated(append_bytes(csv_name, b"0.5," + b"1" * 200000 + b"\n"))
msg = error_of(huge)
check("a CSV field over the csv module's limit is a DatasetError", msg.startswith(csv_name) and "line" in msg, msg)

prov = mutated(append_bytes("PROVENANCE.md", b"\nM\xfcller 1999\n"))
msg = error_of(prov)
check("a PROVENANCE.md that is not UTF-8 is a DatasetError", msg.startswith("PROVENANCE.md") and "UTF-8" in msg,
      msg)

with open(os.path.join(SOURCE, "experiment.toml"), "rb") as fh:
    experiment = fh.read()
deep = mutated(replace_file("experiment.toml", experiment + b"\nzz = " + b"[" * 10000 + b"]" * 10000 + b"\n"))
msg = error_of(deep)
check("an experiment.toml nested 10,000 levels deep is a DatasetError",
      msg.startswith("experiment.toml") and "nested too deeply" in msg, msg)

# Through the command line: exit 2, the message, no traceback.
if len(sys.argv) > 1:
    for name, folder in (("Latin-1 CSV", latin1), ("deep experiment.toml", deep)):
        out = tempfile.mkdtemp(prefix="ldem_dataset_inputs_out_")
        p = subprocess.run([sys.argv[1], "loop", folder, "--out", out], capture_output=True, text=True, timeout=60)
        check(f"ldem loop on the {name} exits 2 without a traceback",
              p.returncode == 2 and "Traceback" not in p.stderr and "DatasetError" not in p.stderr,
              f"exit {p.returncode}: {p.stderr[-500:]}")
        shutil.rmtree(out, ignore_errors=True)

for folder in (latin1, nul, huge, prov, deep):
    shutil.rmtree(os.path.dirname(folder), ignore_errors=True)
print(f"{5 + (2 if len(sys.argv) > 1 else 0) + 1 - failed} passed, {failed} failed")
sys.exit(1 if failed else 0)
