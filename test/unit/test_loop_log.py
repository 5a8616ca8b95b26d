"""ros/diagnostics.LoopLog: the sample path's log messages go out behind the critical
output, at most one of a kind per interval, and the newest held one is sent later."""
import sys

from lamost_mount.ros.diagnostics import LoopLog


class FakeNode:
    """Its logger, like rclpy's, refuses a call site that changes its severity."""

    def __init__(self):
        self.later, self.lines, self.sites = [], [], {}

    def get_logger(self):
        node = self

        class Logger:
            def __getattr__(self, level):
                def log(text):
                    f = sys._getframe(1)
                    site = (f.f_code.co_filename, f.f_lineno)
                    if node.sites.setdefault(site, level) != level:
                        raise ValueError('Logger severity cannot be changed between calls.')
                    node.lines.append((level, text))
                return log
        return Logger()

    def run_later(self):
        while self.later:
            self.later.pop(0)()


def test_messages_wait_for_the_deferred_work_and_are_rate_limited():
    node, now = FakeNode(), [100.0]
    log = LoopLog(node, every_s=1.0, clock=lambda: now[0])
    log('watch', 'warning', 'stale at 1')
    assert node.lines == [] and len(node.later) == 1      # not on the critical path
    node.run_later()
    assert node.lines == [('warning', 'stale at 1')]
    now[0] += 0.2
    log('watch', 'info', 'fresh at 2')
    now[0] += 0.2
    log('watch', 'warning', 'stale at 3')
    log('other', 'info', 'another kind')                   # its own interval
    log.flush()                                            # too early for 'watch'
    node.run_later()
    assert node.lines[1:] == [('info', 'another kind')]
    now[0] += 0.7
    log.flush()
    node.run_later()
    assert node.lines[2:] == [('warning', 'stale at 3 (the newest of 2 held back)')]
    log.flush()
    node.run_later()
    assert len(node.lines) == 3                            # nothing held any more
    now[0] += 1.0
    log('watch', 'info', 'fresh at 9')
    node.run_later()
    assert node.lines[3:] == [('info', 'fresh at 9')]
