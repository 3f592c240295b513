<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS participant profile of the hardware graph with discovery:=localhost (the default).

     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone only stops the graph from looking for peers
     beyond this machine: its participants still announce and listen on every interface, so a
     machine that names this host as a static peer joins the graph (measured, see the README's
     threat model).  This profile binds the participants' only transport, UDPv4, to the loopback
     interface: nothing from another machine reaches the graph.  Local processes on the default
     transports still talk to it over loopback.  (No shared-memory transport: the README's fault
     tolerance section recommends UDP when nodes may be killed and restarted.) -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="tvc_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>loopback_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
