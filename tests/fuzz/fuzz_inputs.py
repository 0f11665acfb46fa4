#!/usr/bin/python3
"""Mutation fuzzing of ldem's inputs: the example cases (cases/*) through `ldem info` and a few short
`ldem run`s, and the measured datasets (validation/measured/*) through the dataset loader.

Every input must end with no signal, no traceback, no hang (a timeout per input), and an exit code
the command line documents: 0 or 2 (bad input) for `ldem info`; 0, 2, 4 (blow-up) or 5 (energy
balance past its threshold) for `ldem run`; exit 1 (an internal error) is a bug.  A bad input's
message starts with "ldem: error:".  The dataset loader may only return or raise DatasetError.

The mutations (fixed seed, so the same inputs every time): hostile numbers (1e308, 1e-320, nan,
99999999999999999999, ...), hostile values in place of a value ([], {}, a 100,000-character string,
...), deleted, duplicated and truncated lines, random and non-UTF-8 bytes, and nesting bombs.
Each child runs under a 3 GB address-space limit (ulimit -v), so that a mutation which makes a
valid but huge model is refused by the memory check (exit 2) rather than filling the machine.

    /usr/bin/python3 tests/fuzz/fuzz_inputs.py LDEM [--out DIR] [--count N]

A failing input is kept in DIR (default: a temporary folder, printed) to reproduce it.
"""

import argparse
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
MEASURED = os.path.join(ROOT, "validation", "measured")
from ldemloop.dataset import DatasetError, load_dataset

SEED = 15  # the number; any fixed seed gives a fixed set of inputs
ADDRESS_SPACE = 3 << 30
INFO_TIMEOUT = 20.0  # s; `ldem info` of any example case takes < 0.5 s
RUN_TIMEOUT = 30.0
DATASET_TIMEOUT = 10  # s, whole seconds for signal.alarm

HOSTILE_NUMBERS = ["0", "-1", "-0.0", "1e308", "-1e308", "1e400", "1e-320", "1e-400", "nan", "inf",
                   "-inf", "99999999999999999999", "-99999999999999999999", "2147483648", "1e12",
                   "0x7fffffffffffffff", "1_000", "0.5", "3"]
HOSTILE_VALUES = ["[]", "{}", '""', '" "', "true", "[[1, 2], [3]]", "[1, \"a\"]", "{ kind = \"x\" }",
                  '"' + "x" * 100000 + '"', "1979-05-27T07:32:00Z", "[" * 101 + "]" * 101]
HOSTILE_BYTES = [b"\x00", b"\xff", b"\xe9", b"\xc3", b"[", b"{", b"]", b"}", b'"', b"'", b"=", b"\n", b".",
                 b"#", b"\\", b"\r"]
NUMBER = re.compile(rb"(?<![\w.\-])[-+]?\d[\d_]*(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w.])")
STRING = re.compile(rb'"[^"\n]*"')
VALUE_LINE = re.compile(rb"(?m)^(\s*[\w.\"-]+\s*=\s*)(.*)$")


def mutate(rng, data):
    """One mutation of `data` (bytes) and its description."""
    kind = rng.randrange(10)
    if kind == 0:
        spans = list(NUMBER.finditer(data))
        if spans:
            m = rng.choice(spans)
            new = rng.choice(HOSTILE_NUMBERS).encode()
            return data[:m.start()] + new + data[m.end():], f"number {m.group().decode()} -> {new.decode()}"
    if kind == 1:
        spans = list(STRING.finditer(data))
        if spans:
            m = rng.choice(spans)
            new = rng.choice(['""', '" "', '"x y"', '"' + "é" * 1000 + '"']).encode()
            return data[:m.start()] + new + data[m.end():], f"string {m.group()[:30]!r} -> {new[:12]!r}"
    if kind == 2:
        spans = list(VALUE_LINE.finditer(data))
        if spans:
            m = rng.choice(spans)
            new = rng.choice(HOSTILE_VALUES).encode()
            return (data[:m.start(2)] + new + data[m.end(2):],
                    f"value of {m.group(1).strip()[:40]!r} -> {new[:20]!r}")
    lines = data.split(b"\n")
    if kind == 3 and len(lines) > 1:
        i = rng.randrange(len(lines))
        return b"\n".join(lines[:i] + lines[i + 1:]), f"line {i + 1} deleted"
    if kind == 4 and lines:
        i = rng.randrange(len(lines))
        return b"\n".join(lines[:i + 1] + lines[i:]), f"line {i + 1} duplicated"
    if kind == 5:
        i = rng.randrange(len(data) + 1)
        return data[:i], f"truncated at byte {i}"
    if kind == 6 and data:
        i = rng.randrange(len(data))
        b = bytes([data[i] ^ (1 << rng.randrange(8))])
        return data[:i] + b + data[i + 1:], f"byte {i} flipped to {b!r}"
    if kind == 7:
        depth = rng.choice([50, 101, 5000, 100000])
        bomb = rng.choice([b"x = " + b"[" * depth + b"]" * depth, b"x = " + b"{a = " * depth + b"1" + b"}" * depth,
                           b".".join([b"a"] * depth) + b" = 1", b"[" + b".".join([b"a"] * depth) + b"]"])
        return data + b"\n" + bomb + b"\n", f"nesting bomb of depth {depth}"
    i = rng.randrange(len(data) + 1)
    ins = b"".join(rng.choice(HOSTILE_BYTES) for _ in range(rng.randrange(1, 4)))
    return data[:i] + ins + data[i:], f"inserted {ins!r} at byte {i}"


def limit_child():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


class Fuzz:
    def __init__(self, ldem, out):
        self.ldem, self.out = ldem, out
        self.passed = self.failed = 0
        self.env = dict(os.environ, OMP_WAIT_POLICY="passive", OMP_NUM_THREADS="1")

    def fail(self, name, why, files):
        self.failed += 1
        keep = os.path.join(self.out, f"failure_{self.failed:03d}")
        os.makedirs(keep, exist_ok=True)
        for fname, data in files.items():
            with open(os.path.join(keep, fname), "wb") as fh:
                fh.write(data)
        print(f"FAIL  {name}: {why} (input kept in {keep})")

    def ldem_case(self, name, text, args, codes, timeout, work):
        case = os.path.join(work, "case.toml")
        with open(case, "wb") as fh:
            fh.write(text)
        try:
            p = subprocess.run([self.ldem] + args[:1] + [case] + args[1:], cwd=work, capture_output=True,
                               timeout=timeout, env=self.env, preexec_fn=limit_child)
        except subprocess.TimeoutExpired:
            return self.fail(name, f"no answer within {timeout:g} s (a hang)", {"case.toml": text})
        err = p.stderr.decode("utf-8", "replace")
        if p.returncode < 0:
            return self.fail(name, f"killed by signal {-p.returncode}", {"case.toml": text})
        if p.returncode not in codes:
            return self.fail(name, f"exit {p.returncode}: {err[-300:]}", {"case.toml": text})
        if p.returncode == 2 and not err.startswith("ldem: error:"):
            return self.fail(name, f"exit 2 without an 'ldem: error:' message: {err[-300:]}", {"case.toml": text})
        if "terminate called" in err or "Traceback" in err:
            return self.fail(name, f"a crash message: {err[-300:]}", {"case.toml": text})
        self.passed += 1

    def dataset(self, name, folder, fname, data):
        with open(os.path.join(folder, fname), "wb") as fh:
            fh.write(data)

        def hang(signum, frame):
            raise TimeoutError

        signal.signal(signal.SIGALRM, hang)
        signal.alarm(DATASET_TIMEOUT)
        try:
            load_dataset(folder)
        except DatasetError:
            pass
        except TimeoutError:
            signal.alarm(0)
            return self.fail(name, f"no answer within {DATASET_TIMEOUT} s (a hang)", {fname: data})
        except Exception as e:  # noqa: BLE001 - anything but a DatasetError is the bug looked for
            signal.alarm(0)
            return self.fail(name, f"{type(e).__name__}: {str(e)[:300]}", {fname: data})
        signal.alarm(0)
        self.passed += 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ldem")
    ap.add_argument("--out", default=None, help="folder for failing inputs")
    ap.add_argument("--count", type=int, default=240, help="mutated cases for `ldem info`")
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="ldem_fuzz_")
    os.makedirs(out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="ldem_fuzz_work_")
    fuzz = Fuzz(os.path.abspath(a.ldem), out)
    rng = random.Random(SEED)
    t0 = time.monotonic()

    cases = sorted(os.path.join(ROOT, "cases", d, "case.toml") for d in os.listdir(os.path.join(ROOT, "cases"))
                   if os.path.isfile(os.path.join(ROOT, "cases", d, "case.toml")))
    texts = {os.path.basename(os.path.dirname(c)): open(c, "rb").read() for c in cases}
    names = sorted(texts)

    # 1. ldem info on mutated cases (one or two mutations each).
    for k in range(a.count):
        base = rng.choice(names)
        text, what = mutate(rng, texts[base])
        if rng.random() < 0.3:
            text, more = mutate(rng, text)
            what += "; " + more
        fuzz.ldem_case(f"info {base} #{k} ({what})", text, ["info"], {0, 2}, INFO_TIMEOUT, work)

    t_info = time.monotonic() - t0

    # 2. ldem run, a few steps, on value mutations of the explicit cases.
    explicit = [n for n in names if b'method = "quasi_static"' not in texts[n]]
    for k in range(12):
        base = rng.choice(explicit)
        text, what = texts[base], ""
        while not what.startswith(("number", "value")):
            text, what = mutate(rng, texts[base])
        fuzz.ldem_case(f"run {base} #{k} ({what})", text,
                       ["run", "--out", os.path.join(work, "run"), "--quiet", "--no-plots", "--set",
                        "solver.end_time=1e-7", "--set", "output.checkpoint_wall_seconds=1e9"],
                       {0, 2, 4, 5}, RUN_TIMEOUT, work)
        shutil.rmtree(os.path.join(work, "run"), ignore_errors=True)

    t_run = time.monotonic() - t0 - t_info

    # 3. The dataset loader on mutated datasets (experiment.toml, a CSV, PROVENANCE.md).
    datasets = sorted(d for d in os.listdir(MEASURED) if os.path.isfile(os.path.join(MEASURED, d, "experiment.toml")))
    for k in range(120):
        d = rng.choice(datasets)
        folder = os.path.join(work, "ds")
        shutil.rmtree(folder, ignore_errors=True)
        shutil.copytree(os.path.join(MEASURED, d), folder)
        files = sorted(f for f in os.listdir(folder) if f.endswith((".toml", ".csv", ".md")))
        fname = rng.choice(files)
        data, what = mutate(rng, open(os.path.join(folder, fname), "rb").read())
        fuzz.dataset(f"dataset {d}/{fname} #{k} ({what})", folder, fname, data)

    shutil.rmtree(work, ignore_errors=True)
    if fuzz.failed == 0 and a.out is None:
        shutil.rmtree(out, ignore_errors=True)
    total = time.monotonic() - t0
    print(f"fuzz: {total:.1f} s ({t_info:.1f} s info, {t_run:.1f} s run, {total - t_info - t_run:.1f} s datasets), "
          f"failing inputs (if any) in {out}")
    print(f"{fuzz.passed} passed, {fuzz.failed} failed")
    return 1 if fuzz.failed else 0


if __name__ == "__main__":
    sys.exit(main())
