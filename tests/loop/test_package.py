#!/usr/bin/python3
"""The Python side is one package (loop/ldemloop) without an import cycle and without path edits.

    /usr/bin/python3 tests/loop/test_package.py [LOOP_DIR]      (default: loop/ of this checkout)

1. The import graph of the package (every `import` and `from ... import` of every module, those inside functions
   included, and the registry's imports of the modules named in kinds.KIND_MODULES) has no cycle; a cycle is
   printed as a chain of modules. (`from . import a` is an edge to the submodule a, not to the package.)
2. Every module imports alone, in a fresh interpreter (an order-dependent import fails here).
3. Every kind of the registry is a kind.CurveKind or kind.TableKind, in the module named after it, with a
   schema (specimen keys, axes) and a section of validation/measured/FORMAT.md naming it.
4. No file under loop/, validation/, tests/, post/, notebooks/, python/, cases/, scripts/ or bench/ edits the module path (`sys.path`):
   scripts find the package through the .pth file scripts/setup.sh writes, or `python3 -m`, and the tests
   through the environment ctest gives them.
"""

import ast
import importlib
import importlib.machinery
import importlib.util
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
PACKAGE = "ldemloop"

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def modules(loop_dir):
    """module name -> file of every module of the package under loop_dir."""
    out = {}
    for d, _, files in os.walk(os.path.join(loop_dir, PACKAGE)):
        for f in files:
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(d, f), loop_dir)[:-3].split(os.sep)
                if rel[-1] == "__init__":
                    rel = rel[:-1]
                out[".".join(rel)] = os.path.join(d, f)
    return out


def is_package(name, mods):
    return mods[name].endswith("__init__.py")


def imports_of(name, path, mods):
    """The package's modules that module `name` imports (anywhere in its text)."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    base = name.split(".") if is_package(name, mods) else name.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[:len(base) - (node.level - 1)]
                mod = ".".join(parent + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            subs = [f"{mod}.{a.name}" for a in node.names]
            targets = subs if all(t in mods for t in subs) else [mod] + subs
        for t in targets:
            if t in mods and t != name:
                out.add(t)
    # the registry imports the kind modules by name (importlib)
    if name == f"{PACKAGE}.kinds":
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "KIND_MODULES" for t in node.targets):
                out |= {f"{name}.{e.value}" for e in node.value.elts}
    return out


def imports_alone(loop_dir, names):
    """The modules of `names` that fail to import in an interpreter that has imported nothing of the package:
    a child forked per module from this process, which has imported only the third-party libraries (so that
    each child does not pay for numpy and scipy again). Returns ["module: last line of the error", ...]."""
    for lib in ("numpy", "scipy.optimize", "scipy.sparse", "scipy.spatial", "h5py"):
        try:
            __import__(lib)
        except ImportError:
            pass
    assert not any(m == PACKAGE or m.startswith(PACKAGE + ".") for m in sys.modules), "the package is imported"
    bad = []
    for name in names:
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(r)
            try:
                # the package from loop_dir (not from the module path: the tree under test may be another one)
                spec = importlib.machinery.PathFinder.find_spec(PACKAGE, [loop_dir])
                pkg = importlib.util.module_from_spec(spec)
                sys.modules[PACKAGE] = pkg
                spec.loader.exec_module(pkg)
                importlib.import_module(name)
                code = 0
            except BaseException as e:  # noqa: BLE001 - any failure to import is the finding
                os.write(w, f"{type(e).__name__}: {e}".encode()[:2000])
                code = 1
            os._exit(code)
        os.close(w)
        with os.fdopen(r, "rb") as fh:
            msg = fh.read().decode(errors="replace")
        _, status = os.waitpid(pid, 0)
        if status != 0:
            bad.append(f"{name}: {msg or status}")
    return bad


def find_cycle(graph):
    """A cycle of the directed graph as a list of nodes (first = last), or None."""
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                c = visit(m)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def main():
    loop_dir = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.join(ROOT, "loop")
    mods = modules(loop_dir)
    check(f"the package has its modules ({len(mods)})", f"{PACKAGE}.kinds" in mods and f"{PACKAGE}.dataset" in mods,
          sorted(mods))
    graph = {name: imports_of(name, path, mods) for name, path in mods.items()}
    cycle = find_cycle(graph)
    check("no import cycle in the package", cycle is None, " -> ".join(cycle or []))

    bad = imports_alone(loop_dir, sorted(m for m in mods if not m.endswith("__main__")))
    check(f"every module imports alone ({len(mods) - 1} modules)", not bad, "; ".join(bad))

    if loop_dir == os.path.join(ROOT, "loop"):
        from ldemloop.kind import CurveKind, TableKind
        from ldemloop.kinds import KIND_MODULES, KINDS
        fmt = open(os.path.join(ROOT, "validation", "measured", "FORMAT.md"), encoding="utf-8").read()
        for name in KIND_MODULES:
            k = KINDS[name]
            ok = (isinstance(k, (CurveKind, TableKind)) and k.kind == name and k.specimen_keys
                  and k.x_quantities and k.y_quantities and f"`{name}`" in fmt)
            check(f"kind {name}: a CurveKind or TableKind with its schema, documented in FORMAT.md", ok,
                  (type(k).__mro__, sorted(k.specimen_keys), f"`{name}`" in fmt))

        edits = []
        for top in ("loop", "validation", "tests", "post", "notebooks", "python", "cases", "scripts", "bench"):
            for d, _, files in os.walk(os.path.join(ROOT, top)):
                for f in files:
                    if not f.endswith((".py", ".ipynb")):
                        continue
                    path = os.path.join(d, f)
                    text = open(path, encoding="utf-8", errors="replace").read()
                    for m in re.finditer(r"sys\.path\.(insert|append|extend)|sys\.path\s*(\+=|=[^=])", text):
                        edits.append(f"{os.path.relpath(path, ROOT)}:{text[:m.start()].count(chr(10)) + 1}")
        check("no sys.path edits in loop/, validation/, tests/, post/, notebooks/, python/, cases/, scripts/, bench/", not edits,
              ", ".join(edits))
    print("passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
