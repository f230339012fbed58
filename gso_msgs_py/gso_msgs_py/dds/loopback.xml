<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile of the GSO stack: every participant talks over loopback only.
     UDP bound to 127.0.0.1, shared memory between processes, discovery to 127.0.0.1,
     no multicast (stricter than ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, where rmw adds a
     UDP transport of its own bound to every interface). Used by every entry point unless FASTDDS_DEFAULT_PROFILES_FILE is
     already set or GSO_DDS_NETWORK=1 (see docs/reliability.md, "Network"). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>gso_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <!-- participants per host found through the initial peer (rmw's LOCALHOST uses 32) -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>gso_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="gso_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>gso_shm</transport_id>
        <transport_id>gso_udp_loopback</transport_id>
      </userTransports>
      <builtin>
        <!-- A participant that joins is answered only by the others' periodic announcement
             (Fast DDS 2.14, measured here: a new participant then waits 0-3 s for the
             nodes already running, the default period being 3 s). 0.25 s makes a CLI call
             or a node start see the graph within ~0.3 s; the lease (20 s) is unchanged. -->
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
  <!-- Endpoints allocate sample memory per sample and free it (DYNAMIC): a burst of huge
       messages must not leave the process larger for good. Needs
       RMW_FASTRTPS_USE_QOS_FROM_XML=1 (set with this profile), or rmw imposes
       PREALLOCATED_WITH_REALLOC and data sharing; the QoS set in code (reliability,
       durability, depth) still applies. -->
  <data_writer profile_name="gso_writer" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
    <!-- A reliable writer's readers acknowledge what they have on its heartbeat: the
         default period, 3 s, made wait_for_all_acked (bag play with wait-for-all-acked,
         a node flushing before it ends) take up to 3 s for messages already delivered;
         and a lost sample waited as long to be sent again. -->
    <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="gso_reader" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_reader>
</profiles>
