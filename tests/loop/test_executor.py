#!/usr/bin/python3
"""The executor (loop/ldemloop/executor.py): the same results, in task order, from local processes and from a
Dask cluster that this test starts (reached by its TCP address, as `--scheduler ADDRESS` reaches one), whatever
order the tasks finish in; the first failing task in task order raises on both; the loop's Runner gives the same
curve through either.

    /usr/bin/python3 tests/loop/test_executor.py LDEM

Task 0 sleeps 0.5 s and tasks 1..3 none, so with two at once a later task finishes before task 0 (their finish
times are checked to be so, or the test would not show that the order of the results does not come from the order
of completion).
"""

import atexit
import logging
import os
import shutil
import sys
import tempfile

from distributed import LocalCluster

from ldemloop import executor
from ldemloop.kinds import get as builder_for
from ldemloop.simulate import Runner, material_toml

failed = 0


def check(name, ok, detail=""):
    global failed
    print(("ok    " if ok else "FAIL  ") + name + ("" if ok else f": {detail}"))
    failed += not ok


def sleepers():
    # each prints its index and the time it ended (ns since the epoch)
    return [executor.Command(("/bin/sh", "-c", f"sleep {0.5 if i == 0 else 0}; echo {i}; date +%s%N"))
            for i in range(4)]


def failing():
    # task 1 fails late, task 2 at once: the error raised is task 1's
    return [executor.Command(("/bin/true",)),
            executor.Command(("/bin/sh", "-c", "sleep 0.3; exec /nonexistent/task_one")),
            executor.Command(("/nonexistent/task_two",))]


def exercise(name, ex):
    r = ex.map(sleepers())
    indices = [int(x.stdout.split()[0]) for x in r]
    ended = [int(x.stdout.split()[1]) for x in r]
    check(f"{name}: results in task order", indices == [0, 1, 2, 3], indices)
    check(f"{name}: a later task ended before task 0 (completion order is not task order)",
          ended[0] > min(ended[1:]), ended)
    check(f"{name}: exit status and CPU time of each command", all(x.returncode == 0 and x.cpu_s >= 0 for x in r))
    # the same failure on every executor: that of task 1 (exec of a missing file in a shell: status 127),
    # and a task that cannot start raises where it runs: the first in task order
    r = ex.map(failing()[:2])
    check(f"{name}: a failing command returns its status", [x.returncode for x in r] == [0, 127],
          [x.returncode for x in r])
    try:
        ex.map([failing()[0], executor.Command(("/nonexistent/task_one",)), failing()[2]])
        check(f"{name}: a task that cannot start raises", False, "no exception")
    except FileNotFoundError as e:
        check(f"{name}: the first failing task in task order raises", "task_one" in str(e), e)
    return indices


def loop_curve(ldem, ex, work):
    """One quasi-static run of the loop's notched beam (test lattice) through a Runner on executor ex."""
    b = builder_for("three_point_bending")
    g = b.geometry({"span": 0.4, "length": 0.425, "depth": 0.1, "thickness": 0.05, "notch_depth": 0.05},
                   {"control": "cmod"}, "test")
    text = b.case_toml(g, "executor_beam", material_toml(0.3, {}, g, 2400.0), 4e-4, 40)
    curve = Runner(ldem, work, jobs=2, executor=ex).run_many([(text, lambda d: b.read(d, g))])[0]
    return curve


def main() -> int:
    ldem = sys.argv[1]
    work = tempfile.mkdtemp(prefix="ldem_executor_")
    atexit.register(shutil.rmtree, work, ignore_errors=True)  # (its runs are not needed once checked)
    local = executor.LocalProcesses(2)
    exercise("local processes", local)
    # a cluster of two single-thread workers over TCP, reached by its address like a remote one (tasks and
    # results are serialised to and from the scheduler)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        dask = executor.create(jobs=2, scheduler=cluster.scheduler_address)
        check("the Dask executor sees the cluster's 2 worker threads", dask.workers == 2, dask.workers)
        exercise("Dask cluster", dask)
        a = loop_curve(ldem, local, os.path.join(work, "local"))
        d = loop_curve(ldem, dask, os.path.join(work, "dask"))
        check("the loop's Runner: the same curve through local processes and Dask",
              a.load.tobytes() == d.load.tobytes() and all(a.channels[k].tobytes() == d.channels[k].tobytes()
                                                           for k in a.channels), (a.load[-3:], d.load[-3:]))
        check("the loop's Runner: a curve with a peak (the run did simulate fracture)",
              0 < int(a.load.argmax()) < len(a.load) - 1, a.load)
        dask.close()
    finally:
        cluster.close()
        local.close()
    try:
        executor.Dask("tcp://127.0.0.1:9", timeout=1.0).close()
        check("an unreachable scheduler is an OSError naming it", False, "connected")
    except OSError as e:
        check("an unreachable scheduler is an OSError naming it", "tcp://127.0.0.1:9" in str(e), e)
    try:
        executor.create(scheduler="nonsense", jobs=2).close()
        check("a malformed scheduler address is an OSError naming it", False, "connected")
    except OSError as e:
        check("a malformed scheduler address is an OSError naming it", "nonsense" in str(e), e)
    print("all passed" if not failed else f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
