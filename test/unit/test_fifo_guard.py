"""SCHED_FIFO only while the loop keeps up: the guard gives it up for every thread
of the process when the loop thread stays busier than FIFO_MAX_SHARE."""
import os
import threading

import pytest

from lamost_mount.ros import scheduling
from lamost_mount.ros.scheduling import FIFO_MAX_SHARE, FifoGuard, demote_all_threads


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


@pytest.fixture
def fifo_applied(monkeypatch):
    monkeypatch.setitem(scheduling.APPLIED, 'sched', 'fifo:10')


def guard_with(share_of_each_window, capsys=None):
    clock, cpu = Clock(), Clock()
    demoted = []
    g = FifoGuard('servo', clock=clock, cpu=cpu, demote=lambda: demoted.append(clock.t))
    results = []
    for share in share_of_each_window:
        for _ in range(20):                        # checked every 50 ms
            clock.t += 0.05
            cpu.t += 0.05 * share
            results.append(g.check())
    return g, demoted, results


def test_a_loop_that_keeps_up_keeps_fifo(fifo_applied):
    g, demoted, results = guard_with([0.9, 0.94, 0.5, 0.96, 0.3, 0.96])
    assert demoted == [] and not any(results) and g.active
    assert scheduling.APPLIED['sched'] == 'fifo:10'


def test_two_busy_windows_in_a_row_give_it_up_once(fifo_applied, capsys):
    g, demoted, results = guard_with([0.5, 1.0, 0.99, 1.0, 1.0])
    assert demoted == [pytest.approx(3.0, abs=0.06)] and results.count(True) == 1
    assert not g.active
    assert scheduling.APPLIED['sched'].startswith('other (gave up fifo:10: loop')
    assert 'SCHED_FIFO given up' in capsys.readouterr().err


def test_without_fifo_nothing_is_measured(monkeypatch):
    monkeypatch.setitem(scheduling.APPLIED, 'sched', 'other')
    _, demoted, results = guard_with([1.0] * 4)
    assert demoted == [] and not any(results)
    assert FIFO_MAX_SHARE < 1.0


def test_demote_reaches_every_thread_of_the_process():
    ready, done = threading.Event(), threading.Event()
    granted = []

    def worker():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            granted.append(threading.get_native_id())
        except OSError:
            pass
        ready.set()
        done.wait(10)
    t = threading.Thread(target=worker)
    t.start()
    ready.wait(10)
    try:
        if not granted:
            pytest.skip('SCHED_FIFO not permitted here')
        assert os.sched_getscheduler(granted[0]) == os.SCHED_FIFO
        demote_all_threads()
        assert os.sched_getscheduler(granted[0]) == os.SCHED_OTHER
    finally:
        done.set()
        t.join()
