"""A TCS's stream of a track as messages (core/track/stream.py): the opening and the
single points, their send times, and a follower fed them following the track."""
import math

import pytest

from lamost_mount.core.control.reference import SineReference
from lamost_mount.core.track.follower import TrackFollower, TrackRules
from lamost_mount.core.track.stream import feed, point_times, send_time, stream_messages

pytestmark = pytest.mark.unit
RULES = TrackRules(lo=-0.6, hi=0.6, v_max=0.017, a_max=0.034, j_max=0.137)
ZEROS = (2.5, 0.8)                  # the axes' absolute angles at encoder angle 0 [rad]


def refs():
    # slow sines: 10" at 0.05 Hz, both axes
    return [SineReference(4.8e-5, 0.0, 2 * math.pi * 0.05),
            SineReference(3.0e-5, 1e-5, 2 * math.pi * 0.05)]


def test_the_opening_then_one_point_per_message_sent_ahead():
    msgs = stream_messages(refs(), ZEROS, ('azimuth', 'altitude'), 2.0, 20.0, 0.3)
    assert len(msgs[0].tfs) == 6 and msgs[0].stamp_s == pytest.approx(0.05)
    assert all(len(m.tfs) == 1 for m in msgs[1:])
    assert send_time(msgs[0], 0.3) < 0.0
    assert send_time(msgs[1], 0.3) == pytest.approx(0.35 - 0.3)
    assert [m.stamp_s for m in msgs[1:]] == point_times(2.0, 20.0)[6:]
    # absolute angles: the zero plus the track
    k = refs()[0].derivatives(msgs[1].stamp_s)
    assert msgs[1].positions[0][0] == ZEROS[0] + k[0]
    assert msgs[1].velocities[0][0] == k[1] and msgs[1].accelerations == [[]]


def test_a_follower_fed_the_stream_follows_the_track():
    msgs = stream_messages(refs(), ZEROS, ('azimuth', 'altitude'), 4.0)
    followers = [TrackFollower(RULES, 0.0), TrackFollower(RULES, 0.0)]
    assert feed(followers, msgs, ('azimuth', 'altitude'), ZEROS) == 0
    for f, ref in zip(followers, refs()):
        for t in (0.5, 1.234, 3.9):
            # cubic Hermite between 50 ms points of a 0.05 Hz sine: ~1e-12 rad
            assert f.derivatives(t)[0] == pytest.approx(ref.derivatives(t)[0], abs=1e-11)
        assert f.state(3.9) == 'tracking'
