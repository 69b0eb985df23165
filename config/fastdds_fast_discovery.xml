<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile for fast discovery on one machine: the node tests
  (test/conftest.py) and bench/bench_node.py point FASTRTPS_DEFAULT_PROFILES_FILE here unless
  it is already set. Usable by anyone: FASTRTPS_DEFAULT_PROFILES_FILE=config/fastdds_fast_discovery.xml

  With the defaults about a third of the cross-process matches on loopback wait for the
  3 s periodic participant announcement. Announcing 20 times every 50 ms at start, then
  every 0.5 s, brings discovery down to well under a second; a 5 s lease lets the
  participants of stopped test processes disappear quickly.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="cpg_gait_fast_discovery" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>20</count>
            <period>
              <sec>0</sec>
              <nanosec>50000000</nanosec>
            </period>
          </initialAnnouncements>
          <leaseDuration>
            <sec>5</sec>
            <nanosec>0</nanosec>
          </leaseDuration>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
