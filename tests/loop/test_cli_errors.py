#!/usr/bin/python3
"""The loop's command line refuses what it cannot do, with exit status 2 and a message that names it:
a kind with no builder (names the kind and the supported kinds), a malformed dataset (the DatasetError text), a bad
--candidate-curves (the option, the value and the choices; a good value is taken: the dataset's error follows).

    /usr/bin/python3 tests/loop/test_cli_errors.py LDEM
"""

import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
LOOP = os.path.join(ROOT, "loop", "ldem_loop.py")
MEASURED = os.path.join(ROOT, "validation", "measured")

failed = 0


def run(dataset, ldem, *options):
    out = tempfile.mkdtemp(prefix="ldem_loop_cli_")
    p = subprocess.run([sys.executable, LOOP, dataset, "--ldem", ldem, "--out", out, *options], capture_output=True,
                       text=True)
    shutil.rmtree(out, ignore_errors=True)
    return p.returncode, p.stderr


def check(name, ok, detail):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


ldem = sys.argv[1]
# a kind with no builder: every kind of the format has one now, so ask the registry directly
from ldemloop.errors import UnsupportedError
from ldemloop.kinds import get as builder_for
try:
    builder_for("torsion_of_a_bar")
    check("kind with no builder: UnsupportedError", False, "no error")
except UnsupportedError as e:
    msg = str(e)
    check("kind with no builder: names the kind and the supported kinds",
          "'torsion_of_a_bar'" in msg and "supported kinds:" in msg and "three_point_bending" in msg
          and "pmma_crack_path" in msg and "dynamic_strength" in msg, msg)

# a malformed copy: an unknown key in a specimen
tmp = tempfile.mkdtemp(prefix="ldem_loop_bad_")
bad = os.path.join(tmp, "gregoire2013_beams")
shutil.copytree(os.path.join(MEASURED, "gregoire2013_beams"), bad)
text = open(os.path.join(bad, "experiment.toml")).read().replace("notch_depth = { value = 25", "notch_dept = { value = 25")
open(os.path.join(bad, "experiment.toml"), "w").write(text)
rc, err = run(bad, ldem)
check("malformed dataset: exit 2 with the DatasetError naming file and key",
      rc == 2 and err.startswith("error: experiment.toml: specimens.half_notched.notch_dept"), (rc, err))
# --candidate-curves: a bad value refused before anything runs, naming the option, the value and the choices; each
# good value accepted (the loader's error on the malformed dataset then comes)
rc, err = run(bad, ldem, "--candidate-curves", "sometimes")
check("--candidate-curves sometimes: exit 2 naming the option, the value and the choices",
      rc == 2 and "argument --candidate-curves: invalid choice: 'sometimes'" in err
      and "'auto', 'exact', 'anchored'" in err, (rc, err))
for value in ("auto", "exact", "anchored"):
    rc, err = run(bad, ldem, "--candidate-curves", value)
    check(f"--candidate-curves {value}: accepted (the dataset's error follows)",
          rc == 2 and err.startswith("error: experiment.toml: specimens.half_notched.notch_dept"), (rc, err))
# the same through the C++ command line: `ldem loop` execs this script with the binary as simulator
out = tempfile.mkdtemp(prefix="ldem_loop_cli_")
p = subprocess.run([ldem, "loop", bad, "--out", out], capture_output=True, text=True)
check("ldem loop: exit 2 naming the malformed key", p.returncode == 2 and "notch_dept" in p.stderr,
      (p.returncode, p.stderr))
p = subprocess.run([ldem, "loop", bad, "--out", out, "--candidate-curves", "sometimes"], capture_output=True, text=True)
check("ldem loop --candidate-curves sometimes: exit 2 naming the option and the value",
      p.returncode == 2 and "--candidate-curves" in p.stderr and "sometimes" in p.stderr, (p.returncode, p.stderr))
p = subprocess.run([ldem, "loop", bad, "--out", out, "--candidate-curves", "anchored"], capture_output=True, text=True)
check("ldem loop --candidate-curves anchored: accepted (the dataset's error follows)",
      p.returncode == 2 and "notch_dept" in p.stderr, (p.returncode, p.stderr))
shutil.rmtree(tmp, ignore_errors=True)
p = subprocess.run([ldem, "loop", os.path.join(tmp, "no_such_dataset"), "--out", out],
                   capture_output=True, text=True)
check("ldem loop: exit 2 for a missing folder", p.returncode == 2 and "error:" in p.stderr,
      (p.returncode, p.stderr))
shutil.rmtree(out, ignore_errors=True)
print(f"{8 - failed} passed, {failed} failed")
sys.exit(1 if failed else 0)
