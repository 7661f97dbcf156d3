<?xml version="1.0" encoding="UTF-8" ?>
<!-- Beside the transport rmw_fastrtps sets up for discovery beyond localhost (SUBNET, static
     peers): every reliable writer announces what it holds every 10 ms while a reader has not
     acknowledged it, and a reader answers within 1 ms (Fast DDS's defaults: 3 s and 5 ms). A
     sample lost on the way between two hosts reaches a reliable reader (a recorder) again
     within milliseconds, while the writer still holds it (the last 100 on the wall clock); with
     the defaults the repair waits for a heartbeat up to 3 s away, when the writer may hold the
     sample no longer. The loop's own inputs are best-effort (ros/messages.py,
     input_history): a loss holds none of them back. Loaded by ros.transport.use_own_transport. -->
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
