"""The default scheduling of a run: SCHED_FIFO in realtime where it is permitted
(and the layout it picks), the launcher's --sched and its refusals."""
import pytest

from lamost_mount.core.config import Scenario
from lamost_mount.ros import scheduling
from lamost_mount.ros.scheduling import SCHED_ENV, parse_sched
from lamost_mount.tools.launch import layout
from lamost_mount.tools.launch.graph import GraphRun
from lamost_mount.tools.launch.layout import default_layout, default_sched
from lamost_mount.tools.launch.cli import build_parser

RT, LS = Scenario(mode='realtime'), Scenario(mode='lockstep')


@pytest.fixture(params=[True, False], ids=['fifo-permitted', 'fifo-refused'])
def permitted(request, monkeypatch):
    monkeypatch.setattr(layout, 'fifo_permitted', lambda: request.param)
    monkeypatch.setattr(layout, 'usable_cpus', lambda: 2)
    return request.param


def test_the_default_realtime_layout_is_the_container(permitted):
    assert default_layout(RT) == 'container'       # with SCHED_FIFO permitted or not
    assert default_layout(LS) == 'processes'
    assert default_layout(RT, faults=[('plant', 1.0)]) == 'processes'
    assert default_layout(RT, external={'controller': ['x']}) == 'processes'


def test_auto_asks_fifo_in_realtime_in_every_layout(permitted):
    fifo = layout.DEFAULT_FIFO if permitted else None
    assert default_sched(RT, 'paired') == fifo
    assert default_sched(RT, 'processes') == fifo
    assert default_sched(RT, 'container') == fifo
    assert default_sched(LS, 'paired') is None


def _sched_of(run):
    return {name: {**run.scheduling.get('*', {}), **run.scheduling.get(name, {})}
            .get(SCHED_ENV) for name in run.processes}


def test_a_realtime_run_by_default(permitted, tmp_path):
    run = GraphRun(RT, log_dir=str(tmp_path))
    assert run.layout == 'container'
    if permitted:                # real time, waiting on its messages
        assert run.busy_poll == () and _sched_of(run) == {'container': 'fifo:10'}
    else:                        # no real-time priority: it polls instead
        assert run.busy_poll == ('container',) and _sched_of(run) == {'container': None}
    ls = GraphRun(LS, log_dir=str(tmp_path))
    assert ls.layout == 'processes' and set(_sched_of(ls).values()) == {None}


def test_none_explicit_and_busy_polling_processes(permitted, tmp_path):
    run = GraphRun(RT, sched='none', log_dir=str(tmp_path))
    assert run.layout == 'container' and set(_sched_of(run).values()) == {None}
    run = GraphRun(RT, sched=None, layout='paired', log_dir=str(tmp_path))
    assert set(_sched_of(run).values()) == {None}
    run = GraphRun(RT, sched='fifo:20', log_dir=str(tmp_path))
    assert run.layout == 'container' and set(_sched_of(run).values()) == {'fifo:20'}
    assert run.busy_poll == ()
    # a process asked to busy-poll is left out of the automatic request
    run = GraphRun(RT, layout='paired', busy_poll=('paired',), log_dir=str(tmp_path))
    assert _sched_of(run) == {'plant': 'fifo:10' if permitted else None, 'paired': None}
    assert run.scheduling['paired'][scheduling.BUSY_POLL_ENV] == '1'
    # ... an explicit request for both is refused, as before
    with pytest.raises(ValueError, match='SCHED_FIFO'):
        GraphRun(RT, layout='paired', busy_poll=('paired',), sched='fifo:10',
                 log_dir=str(tmp_path))
    # a request per process already given stands alone
    run = GraphRun(RT, layout='paired', scheduling={'plant': {SCHED_ENV: 'fifo:5'}},
                   log_dir=str(tmp_path))
    assert _sched_of(run) == {'plant': 'fifo:5', 'paired': None}


@pytest.mark.parametrize('text, parsed', [('auto', 'auto'), ('none', 'none'),
                                          ('fifo', 'fifo:10'), ('fifo:1', 'fifo:1'),
                                          ('fifo:99', 'fifo:99')])
def test_parse_sched(text, parsed):
    assert parse_sched(text) == parsed


@pytest.mark.parametrize('text', ['fifo:0', 'fifo:100', 'fifo:x', 'rr:10', 'fifo:', ''])
def test_parse_sched_refuses_with_the_range(text):
    with pytest.raises(ValueError, match=r'sched must be auto, none or fifo:PRIO .*\[1, 99\]'):
        parse_sched(text)


def test_the_launcher_option(capsys):
    ap = build_parser()
    assert ap.parse_args([]).sched == 'auto'
    from lamost_mount.tools.launch.cli import main
    assert main(['--sched', 'fifo:200']) == 2
    assert "sched must be auto, none or fifo:PRIO" in capsys.readouterr().err


def test_the_probe_leaves_this_thread_as_it_was():
    import os
    before = os.sched_getscheduler(0)
    assert layout.fifo_permitted() in (True, False)
    assert os.sched_getscheduler(0) == before
