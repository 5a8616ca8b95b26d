"""The Fast DDS profile the launcher gives its processes: a well-formed Fast DDS
profile that shortens participant discovery, used unless the caller set one."""
import os
import xml.etree.ElementTree as ET

from lamost_mount.tools.cli import DDS_PROFILE_ENV, config_path, dds_environment

NS = {'d': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def _seconds(el):
    return int(el.find('d:sec', NS).text) + int(el.find('d:nanosec', NS).text) * 1e-9


def test_profile_is_the_default_participant_and_announces_quicker_than_fast_dds():
    path = config_path('fastdds_profile.xml')
    assert path is not None and os.path.isfile(path)
    root = ET.parse(path).getroot()
    part = root.find('d:profiles/d:participant', NS)
    assert part.get('is_default_profile') == 'true'
    disc = part.find('d:rtps/d:builtin/d:discovery_config', NS)
    # Fast DDS's defaults: 5 initial announcements 0.1 s apart, then every 3 s
    initial = disc.find('d:initialAnnouncements', NS)
    assert int(initial.find('d:count', NS).text) * _seconds(initial.find('d:period', NS)) >= 1.0
    assert _seconds(disc.find('d:leaseAnnouncement', NS)) < 3.0
    assert disc.find('d:leaseDuration', NS) is None        # the lease stays the default


def test_environment_sets_the_profile_and_localhost_unless_set_already():
    env = dds_environment({})
    assert env[DDS_PROFILE_ENV] == config_path('fastdds_profile.xml')
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    mine = {DDS_PROFILE_ENV: '/my/profile.xml', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    assert dds_environment(dict(mine)) == mine
