"""Which node processes busy-poll, and how a process reads the request."""
import pytest

from lamost_mount.core.config import ConfigError, Scenario
from lamost_mount.ros import scheduling
from lamost_mount.tools.launch import layout
from lamost_mount.tools.launch.graph import GraphRun
from lamost_mount.tools.launch.layout import default_busy_poll
from lamost_mount.tools.launch.cli import build_parser, parse_busy_poll


def test_by_default_only_the_realtime_container_busy_polls_and_only_with_a_spare_cpu():
    rt, ls = Scenario(mode='realtime'), Scenario(mode='lockstep')
    assert default_busy_poll(rt, 'container', cpus=2) == ('container',)
    assert default_busy_poll(rt, 'container', cpus=1) == ()
    assert default_busy_poll(rt, 'paired', cpus=2) == ()
    assert default_busy_poll(rt, 'processes', cpus=8) == ()
    assert default_busy_poll(ls, 'container', cpus=8) == ()


def test_launcher_option_none_processes_and_refusals():
    ap = build_parser()
    assert parse_busy_poll(ap.parse_args([]).busy_poll) is None
    assert parse_busy_poll(ap.parse_args(['--busy-poll', 'none']).busy_poll) == ()
    args = ap.parse_args(['--busy-poll', 'plant', '--busy-poll', 'paired'])
    assert parse_busy_poll(args.busy_poll) == ('plant', 'paired')
    with pytest.raises(ConfigError, match='none'):
        parse_busy_poll(['none', 'plant'])


@pytest.fixture
def two_cpus(monkeypatch):
    monkeypatch.setattr(layout, 'usable_cpus', lambda: 2)


def test_the_request_reaches_the_process_environment_and_unknown_processes_are_refused(
        tmp_path, two_cpus):
    sc = Scenario(mode='realtime')
    run = GraphRun(sc, layout='paired', busy_poll=('plant', 'paired'), log_dir=str(tmp_path))
    assert run.scheduling['plant'][scheduling.BUSY_POLL_ENV] == '1'
    assert run.scheduling['paired'][scheduling.BUSY_POLL_ENV] == '1'
    env = GraphRun(sc, layout='container', log_dir=str(tmp_path)).scheduling
    fifo = env.get('container', {}).get(scheduling.SCHED_ENV)    # where it is permitted
    assert env.get('container', {}).get(scheduling.BUSY_POLL_ENV) == (
        '1' if default_busy_poll(sc, 'container') and not fifo else None)
    no_poll = GraphRun(sc, layout='container', busy_poll=(), log_dir=str(tmp_path)).scheduling
    assert scheduling.BUSY_POLL_ENV not in no_poll.get('container', {})
    with pytest.raises(ValueError, match="unknown process 'observer'"):
        GraphRun(sc, layout='paired', busy_poll=('observer',), log_dir=str(tmp_path))


def test_more_polling_processes_than_cpus_are_refused(tmp_path, two_cpus):
    sc = Scenario(mode='lockstep')
    run = GraphRun(sc, layout='processes', busy_poll=('plant', 'observer'),
                   log_dir=str(tmp_path))
    assert run.busy_poll == ('plant', 'observer')
    with pytest.raises(ValueError, match=r'3 processes \(controller, observer, plant\).*of the 2'):
        GraphRun(sc, layout='processes', busy_poll=('*',), log_dir=str(tmp_path))
    with pytest.raises(ValueError, match='at most 2'):
        GraphRun(sc, layout='processes', busy_poll=('plant', 'observer', 'controller'),
                 log_dir=str(tmp_path))
    assert GraphRun(sc, layout='paired', busy_poll=('*',), log_dir=str(tmp_path)).busy_poll \
        == ('*',)


def test_the_default_counts_the_cpus_this_process_may_use():
    assert layout.usable_cpus() >= 1
    rt = Scenario(mode='realtime')
    assert default_busy_poll(rt, 'container') == (
        ('container',) if layout.usable_cpus() >= 2 else ())


def test_never_with_sched_fifo(tmp_path, two_cpus):
    sc = Scenario(mode='realtime')
    fifo = {'*': {scheduling.SCHED_ENV: 'fifo:10'}}
    run = GraphRun(sc, layout='container', scheduling=fifo, log_dir=str(tmp_path))
    assert run.busy_poll == () and scheduling.BUSY_POLL_ENV not in run.scheduling['*']
    with pytest.raises(ValueError, match='SCHED_FIFO'):
        GraphRun(sc, layout='container', scheduling=fifo, busy_poll=('container',),
                 log_dir=str(tmp_path))
    paired = {'plant': {scheduling.SCHED_ENV: 'fifo:10'}}
    run = GraphRun(sc, layout='paired', scheduling=paired, busy_poll=('paired',),
                   log_dir=str(tmp_path))
    assert run.scheduling['paired'] == {scheduling.BUSY_POLL_ENV: '1'}
    with pytest.raises(ValueError, match='SCHED_FIFO'):
        GraphRun(sc, layout='paired', scheduling=paired, busy_poll=('*',), log_dir=str(tmp_path))


@pytest.mark.parametrize('value, applied', [('1', 'on'), ('0', 'off'), ('', 'off'),
                                            ('yes', 'off')])
def test_a_process_reports_what_it_was_asked(value, applied, capsys):
    saved = dict(scheduling.APPLIED)
    try:
        got = scheduling.apply('test', {scheduling.BUSY_POLL_ENV: value})
        assert got['busy_poll'] == applied
        assert ('not understood' in capsys.readouterr().err) == (value == 'yes')
    finally:
        scheduling.APPLIED.clear()
        scheduling.APPLIED.update(saved)
