#!/usr/bin/python3
"""The layering of ldem's C++ sources (the top-level CMakeLists.txt declares it): a file may include headers of
its own folder and of the layers its folder depends on, never of a layer above it.

    /usr/bin/python3 tests/layering/check_layering.py [ROOT]
    /usr/bin/python3 tests/layering/check_layering.py --self-test
    /usr/bin/python3 tests/layering/check_layering.py --debt FILE=HEADER [ROOT]   (one more known debt)


Every `#include "..."` of every C++ file under a layer folder is resolved as the compiler resolves it (next to
the including file first, then from the repository root, which the targets export) and mapped to the layer of
the folder it lands in. Prints every violation, the known debts included (KNOWN_DEBTS), and exits 1 on a
violation that is not a known debt, on a known debt that no longer occurs (remove it from the list), and on an
include that resolves to no file of the repository (other than a header the build generates).
"""

import os
import re
import sys

# Each layer's direct dependencies, as the top-level CMakeLists.txt declares them; a layer may include its
# own headers and those of every layer reachable from here.
DEPENDS = {
    "constitutive": [],
    "network": ["constitutive"],          # a bar's state is the bar law's (network.hpp)
    "fracture": [],                       # a plain description of nodes and bars (fracture_input.hpp)
    "lattice": ["network", "constitutive"],
    "solver": ["network", "constitutive"],
    "particles": ["solver", "network", "constitutive"],  # the bonded-particle force model (solver/force_model.hpp)
    "io": ["fracture", "lattice", "particles", "solver"],
    "driver": ["io"],
    "app": ["driver"],
    "bench": ["driver"],
    "tests": ["driver"],
}

# Violations that exist today, each a debt to pay (this list must stay empty): (including file, included file).
KNOWN_DEBTS = set()

# Headers the build writes (configure_file), not in the source tree: the including file and the header's name.
GENERATED = {("app/main.cpp", "default_case.hpp")}

SOURCE_EXTENSIONS = (".cpp", ".hpp", ".h", ".hpp.in", ".cpp.in")
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def reachable(layer):
    """The layers `layer` may include: its own and its dependencies', transitively."""
    seen, todo = {layer}, list(DEPENDS[layer])
    while todo:
        d = todo.pop()
        if d not in seen:
            seen.add(d)
            todo.extend(DEPENDS[d])
    return seen


def sources(root):
    for layer in DEPENDS:
        top = os.path.join(root, layer)
        for folder, dirs, files in os.walk(top):
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
            for name in sorted(files):
                if name.endswith(SOURCE_EXTENSIONS):
                    yield layer, os.path.relpath(os.path.join(folder, name), root)


def check(root):
    """(violations, unresolved): lists of (file, line number, include text, resolved path or None)."""
    violations, unresolved = [], []
    for layer, rel in sources(root):
        allowed = reachable(layer)
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                text = m.group(1)
                here = os.path.normpath(os.path.join(os.path.dirname(rel), text))
                target = next((p for p in (here, os.path.normpath(text))
                               if not p.startswith("..") and os.path.isfile(os.path.join(root, p))), None)
                if target is None:
                    if (rel, text) not in GENERATED:
                        unresolved.append((rel, number, text, None))
                    continue
                target_layer = target.split(os.sep)[0]
                if target_layer in DEPENDS and target_layer not in allowed:
                    violations.append((rel, number, text, target.replace(os.sep, "/")))
                elif target_layer not in DEPENDS:
                    # a header outside every layer folder (e.g. of a Python or docs folder): no layer may use it
                    violations.append((rel, number, text, target.replace(os.sep, "/")))
    return violations, unresolved


def self_test():
    """The check on a small tree made here: a clean tree passes; a new upward include and an include of no file
    each fail it; an upward include declared a known debt passes, and a declared debt that does not occur fails."""
    import shutil
    import subprocess
    import tempfile

    def tree(files):
        d = tempfile.mkdtemp(prefix="ldem_layering_")
        for rel, text in files.items():
            os.makedirs(os.path.join(d, os.path.dirname(rel)), exist_ok=True)
            with open(os.path.join(d, rel), "w") as f:
                f.write(text)
        return d

    clean = {"network/network.hpp": '#include "../constitutive/rocha_bilinear.hpp"\n',
             "constitutive/rocha_bilinear.hpp": "", "app/main.cpp": '#include "default_case.hpp"\n',
             "solver/simulation.hpp": ""}
    upward = {**clean, "network/node_set.hpp": '#include "../solver/simulation.hpp"\n'}
    debt = ["--debt", "network/node_set.hpp=solver/simulation.hpp"]
    cases = [("clean", clean, [], 0),
             ("upward", upward, [], 1),
             ("unresolved", {**clean, "lattice/cubic_lattice.cpp": '#include "no_such_header.hpp"\n'}, [], 1),
             ("known debt", upward, debt, 0),
             ("paid", clean, debt, 1)]
    bad = []
    for name, files, extra, want in cases:
        d = tree(files)
        try:
            rc = subprocess.run([sys.executable, os.path.abspath(__file__), *extra, d],
                                capture_output=True).returncode
        finally:
            shutil.rmtree(d, ignore_errors=True)
        print(f"self-test {name}: exit {rc} (want {want})")
        if rc != want:
            bad.append(name)
    return 1 if bad else 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    args, known = sys.argv[1:], set(KNOWN_DEBTS)
    while args[:1] == ["--debt"] and len(args) > 1:  # an extra known debt, "file=target" (the self-test's)
        known.add(tuple(args[1].split("=", 1)))
        args = args[2:]
    root = os.path.abspath(args[0] if args else os.path.join(os.path.dirname(__file__), "..", ".."))
    violations, unresolved = check(root)
    new, seen_debts = [], set()
    for rel, number, text, target in violations:
        key = (rel.replace(os.sep, "/"), target)
        debt = key in known
        if debt:
            seen_debts.add(key)
        else:
            new.append(key)
        layer, target_layer = key[0].split("/")[0], target.split("/")[0]
        print(f"{'known debt' if debt else 'VIOLATION '}: {rel}:{number}: #include \"{text}\" -> {target} "
              f"({layer} may not include {target_layer}: {layer} depends on "
              f"{', '.join(sorted(reachable(layer) - {layer})) or 'nothing of ldem'})")
    for rel, number, text, _ in unresolved:
        print(f"UNRESOLVED: {rel}:{number}: #include \"{text}\" is no file of the repository")
    paid = sorted(known - seen_debts)
    for rel, target in paid:
        print(f"PAID DEBT : {rel} no longer includes {target}: remove it from KNOWN_DEBTS")
    print(f"layering: {len(violations)} violation(s), {len(seen_debts)} of them known debts; "
          f"{len(new)} new, {len(unresolved)} unresolved, {len(paid)} paid debt(s) still listed")
    return 1 if new or unresolved or paid else 0


if __name__ == "__main__":
    sys.exit(main())
