<?xml version="1.0" encoding="UTF-8" ?>
<!-- Beside the transport rmw_fastrtps sets up for discovery beyond localhost (SUBNET, static
     peers): every reliable writer announces what it holds every 10 ms while a reader has not
     acknowledged it, and a reader answers within 1 ms (Fast DDS's defaults: 3 s and 5 ms). A
     sample lost on the way between two hosts holds back every later one of its topic until the
     reader learns of the loss: with the defaults a 20 ms drop of the link stopped the command
     stream for over 0.1 s now and then, and the plant's watchdog applied 0 V. Loaded by
     ros.transport.use_own_transport. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="piezo_hosts_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="piezo_hosts_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>1000000</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
