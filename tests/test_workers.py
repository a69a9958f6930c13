"""The second worker beside a continuation (solvers.workers): a forked child where that is
safe, else a thread; the same results either way. The checks of the child run in a new
interpreter: the test process may run other threads (a pool of an earlier test), in which
a worker is a thread."""

import json
import os
import sys
import threading

import numpy as np
import pytest

from solvers.workers import SideWorker
from tests.reference.interpreter import fresh_interpreter

needs_fork = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="the worker forks on Linux only"
)


def pid_and_sum(objects, offset):
    return os.getpid(), float(np.sum(objects["values"])) + offset


def double_in_place(objects):
    objects["values"] *= 2.0
    return float(np.sum(objects["values"]))


def fail(objects):
    raise ArithmeticError(f"no solution for {objects['name']}")


_TASKS = """
import json, os
import numpy as np
from solvers.workers import SideWorker
from tests.test_workers import double_in_place, fail, pid_and_sum

values = np.arange(4.0)
worker = SideWorker({"values": values, "name": "case A"}, KIND)
pid, total = worker.submit(pid_and_sum, 0.5).result()
doubled = worker.submit(double_in_place).result()
try:
    worker.submit(fail).result()
    error = None
except ArithmeticError as err:
    error = str(err)
worker.shutdown()
print(json.dumps({"kind": worker.kind, "child": pid != os.getpid(), "total": total,
                  "doubled": doubled, "values": values.tolist(), "error": error}))
"""


def _tasks(kind: str) -> dict:
    return json.loads(fresh_interpreter(_TASKS.replace("KIND", repr(kind))))


@needs_fork
def test_a_process_worker_runs_its_tasks_in_a_child_on_copies():
    """In a process with no other thread the worker is a forked child (another pid): a
    task receives the worker's objects and its own arguments, its changes to the objects
    stay in the child, and an exception reaches the caller."""
    out = _tasks("process")
    assert out["kind"] == "process" and out["child"]
    assert out["total"] == 6.5 and out["doubled"] == 12.0
    assert out["values"] == [0.0, 1.0, 2.0, 3.0]
    assert out["error"] == "no solution for case A"


def test_a_thread_worker_runs_its_tasks_on_the_objects_themselves():
    out = _tasks("thread")
    assert out["kind"] == "thread" and not out["child"]
    assert out["total"] == 6.5 and out["doubled"] == 12.0
    assert out["values"] == [0.0, 2.0, 4.0, 6.0]
    assert out["error"] == "no solution for case A"


def test_a_process_worker_is_a_thread_while_another_thread_runs():
    """A fork copies only the calling thread (a lock another one held would stay held in
    the child), so with a second thread running the worker is a thread."""
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        worker = SideWorker({"values": np.ones(2), "name": ""}, "process")
        pid, _ = worker.submit(pid_and_sum, 0.0).result()
        worker.shutdown()
    finally:
        stop.set()
        other.join()
    assert worker.kind == "thread" and pid == os.getpid()


def test_bad_kind_names_the_variable(monkeypatch):
    monkeypatch.setenv("BEAMCHECK_SIDE", "cluster")
    with pytest.raises(ValueError, match="BEAMCHECK_SIDE.*'process', 'thread'.*cluster"):
        SideWorker({})


_BRANCH = """
import json
from analysis.frc_hb import frequency_response_hb
from modal_model.model import ModalBeam
from physics.case import Case

frc = frequency_response_hb(ModalBeam(Case.paper(level=0.20), 2), n_harmonics=12)


def timeless(tree):
    if isinstance(tree, dict):
        return {k: timeless(v) for k, v in tree.items() if k not in ("wall_time", "provenance")}
    return [timeless(v) for v in tree] if isinstance(tree, list) else tree


print(json.dumps({"success": frc.success, "data": timeless(frc.to_json())}))
"""


@needs_fork
def test_frequency_response_hb_is_the_same_with_either_worker():
    """The modal (N = 2, H = 12) branch at 0.20 g with Hill, the maxima and the branch
    points on a forked child equals the one with them on a thread, bit for bit."""
    runs = {
        kind: json.loads(fresh_interpreter(_BRANCH, {**os.environ, "BEAMCHECK_SIDE": kind}))
        for kind in ("process", "thread")
    }
    assert runs["process"]["success"] and runs["process"]["data"]["branch"]
    assert runs["process"] == runs["thread"]
