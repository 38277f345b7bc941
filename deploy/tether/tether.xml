<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 profiles for the vehicle/topside split over a lossy tether
  (docs/architecture.md sections 1 and 4; measured here: with 10 % loss and
  20 ms delay a 320 KB sample never arrived with the defaults, and arrived in
  ~0.3 s median with 1400-byte messages, 4 MiB buffers and a 50 ms heartbeat).

  A TEMPLATE: VEHICLE_TETHER_IP and TOPSIDE_TETHER_IP stand for the two ends
  of the tether (IPv4). Make this tether's file with
    deploy/tether/fill_addresses.sh VEHICLE_IP TOPSIDE_IP > /etc/undertow/tether.xml
  (or replace them by hand); a service given a file that still holds a
  placeholder refuses to start (exit 2, naming the file). The tests use
  the netns test bench's addresses (`deploy/netns/netns.sh profile <id>`).

  - One UDPv4 transport, no shared memory, no builtin transports: shared memory
    does not cross namespaces and the builtin UDP binds every interface.
    Each side's transport is restricted to its tether address (whitelist).
  - No multicast anywhere: metatraffic unicast on the side's own address (port 0
    = the well-known port of the participant id) and initial peers listing both
    addresses (the other side, and the own side for other services there);
    maxInitialPeersRange 16 covers up to 16 participants per address.
  - maxMessageSize 1400: below the veth MTU, so one lost packet costs one
    1400-byte fragment and not a 64 KB datagram.
  - Reliable writers: 50 ms heartbeat (default 3 s), synchronous publishing.
  - tether_secure_vehicle / tether_secure_topside: the same with maxMessageSize
    8192, for DDS-Security (deploy/security/README.md): the authentication
    handshake (certificate + signed permissions, ~5 KB) travels in one RTPS
    message that Fast DDS 2.9 does not fragment, and a secure service refuses a
    smaller maxMessageSize at start-up. On a lossy tether the price is IP
    fragmentation (one lost 1400-byte packet loses the 8 KB datagram).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>tether_udp_vehicle</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxMessageSize>1400</maxMessageSize>
        <maxInitialPeersRange>16</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>VEHICLE_TETHER_IP</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tether_udp_topside</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxMessageSize>1400</maxMessageSize>
        <maxInitialPeersRange>16</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>TOPSIDE_TETHER_IP</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tether_udp_secure_vehicle</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxMessageSize>8192</maxMessageSize>
        <maxInitialPeersRange>16</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>VEHICLE_TETHER_IP</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tether_udp_secure_topside</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxMessageSize>8192</maxMessageSize>
        <maxInitialPeersRange>16</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>TOPSIDE_TETHER_IP</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="tether_vehicle">
      <rtps>
        <name>undertow_vehicle</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>tether_udp_vehicle</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="tether_topside">
      <rtps>
        <name>undertow_topside</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>tether_udp_topside</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="tether_secure_vehicle">
      <rtps>
        <name>undertow_vehicle</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>tether_udp_secure_vehicle</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="tether_secure_topside">
      <rtps>
        <name>undertow_topside</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>tether_udp_secure_topside</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>VEHICLE_TETHER_IP</address></udpv4></locator>
            <locator><udpv4><address>TOPSIDE_TETHER_IP</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <data_writer profile_name="tether_reliable_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
      </times>
    </data_writer>

    <data_reader profile_name="tether_reliable_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
