"""autoflight_common.dds: the Fast DDS participant profile of autoflight's processes."""
import xml.etree.ElementTree as ET

from autoflight_common import dds

NS = {'d': 'http://www.eprosima.com'}


def test_the_profile_is_the_default_one_and_announces_every_quarter_second():
    root = ET.parse(dds.PROFILE_FILE).getroot()
    parts = root.findall('d:profiles/d:participant', NS)
    assert len(parts) == 1 and parts[0].get('is_default_profile') == 'true'
    lease = parts[0].find('d:rtps/d:builtin/d:discovery_config/d:leaseAnnouncement', NS)
    assert int(lease.find('d:sec', NS).text) == 0
    assert int(lease.find('d:nanosec', NS).text) == 250_000_000


def test_configure_sets_both_variables_and_keeps_a_users_profile():
    env = {}
    assert dds.configure(env) == dds.PROFILE_FILE
    assert all(env[k] == dds.PROFILE_FILE for k in dds.PROFILE_ENV)
    for k in dds.PROFILE_ENV:
        mine = {k: '/home/me/fastdds.xml'}
        assert dds.configure(mine) is None and mine == {k: '/home/me/fastdds.xml'}
