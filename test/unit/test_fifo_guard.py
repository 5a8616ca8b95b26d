"""SCHED_FIFO only while the loop keeps up: the guard gives it up for every thread
of the process (to nice DEMOTED_NICE) when the loop thread stays busier than
FIFO_MAX_SHARE, and takes it again once the loop stays below REARM_SHARE."""
import os
import threading

import pytest

from lamost_mount.ros import scheduling
from lamost_mount.ros.scheduling import (DEMOTED_NICE, FIFO_MAX_SHARE, REARM_SHARE,
                                         REARM_WINDOWS, FifoGuard, demote_all_threads,
                                         promote_all_threads)


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


@pytest.fixture
def fifo_applied(monkeypatch):
    monkeypatch.setitem(scheduling.APPLIED, 'sched', 'fifo:10')


def guard_with(share_of_each_window, promote=None):
    clock, cpu = Clock(), Clock()
    demoted = []
    g = FifoGuard('servo', clock=clock, cpu=cpu, demote=lambda: demoted.append(clock.t),
                  promote=promote or (lambda prio: None))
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
    assert demoted == [pytest.approx(3.0, abs=0.06)] and results.count('demoted') == 1
    assert not g.active and 'promoted' not in results
    assert scheduling.APPLIED['sched'].startswith(
        f'other, nice {DEMOTED_NICE} (gave up fifo:10 1x: loop')
    assert 'SCHED_FIFO given up' in capsys.readouterr().err


def test_a_loop_that_keeps_up_again_takes_fifo_again(fifo_applied, capsys):
    promoted = []
    calm = REARM_SHARE - 0.05
    g, demoted, results = guard_with([1.0, 1.0, 0.9] + [calm] * REARM_WINDOWS + [1.0] * 3,
                                     promote=promoted.append)
    assert results.count('demoted') == 2 and results.count('promoted') == 1
    assert promoted == [10] and len(demoted) == 2
    assert not g.active and (g.given_up, g.taken_again) == (2, 1)
    assert scheduling.APPLIED['sched'].startswith(
        f'other, nice {DEMOTED_NICE} (gave up fifo:10 2x')
    assert 'SCHED_FIFO taken again' in capsys.readouterr().err


def test_a_busy_window_restarts_the_calm_count(fifo_applied):
    calm = REARM_SHARE - 0.05
    shares = [1.0, 1.0] + [calm] * (REARM_WINDOWS - 1) + [0.9] + [calm] * (REARM_WINDOWS - 1)
    g, _, results = guard_with(shares)
    assert 'promoted' not in results and not g.active


def test_fifo_refused_when_taken_again_stays_demoted(fifo_applied, capsys):
    def refuse(prio):
        raise PermissionError(1, 'Operation not permitted')
    g, demoted, results = guard_with([1.0, 1.0] + [0.1] * (REARM_WINDOWS + 3) + [1.0] * 3,
                                     promote=refuse)
    assert len(demoted) == 1 and 'promoted' not in results and not g.active
    assert 'SCHED_FIFO refused when taken again' in capsys.readouterr().err


def test_without_fifo_nothing_is_measured(monkeypatch):
    monkeypatch.setitem(scheduling.APPLIED, 'sched', 'other')
    _, demoted, results = guard_with([1.0] * 4)
    assert demoted == [] and not any(results)
    assert FIFO_MAX_SHARE < 1.0


def test_demote_and_promote_reach_every_thread_of_the_process():
    """Run on this test process's own threads: restored afterwards (its children
    would inherit a nice value)."""
    nice = os.getpriority(os.PRIO_PROCESS, 0)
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
        assert os.getpriority(os.PRIO_PROCESS, granted[0]) == DEMOTED_NICE
        promote_all_threads(1)
        assert os.sched_getscheduler(granted[0]) == os.SCHED_FIFO
        assert os.sched_getscheduler(0) == os.SCHED_FIFO
    finally:
        demote_all_threads(nice=nice)
        assert os.sched_getscheduler(0) == os.SCHED_OTHER
        assert os.getpriority(os.PRIO_PROCESS, 0) == nice
        done.set()
        t.join()
