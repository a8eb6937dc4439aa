<?xml version="1.0"?>
<!--
  gcs-rv private MAVLink 2 dialect: coordinate-free rendezvous of ArduPilot rovers.

  Message ids 45000-45099 are reserved for this dialect (unused by every published dialect).
  These messages travel companion <-> ground station directly over UDP, never through the
  flight controller: ArduPilot drops message ids it has no CRC entry for.

  Conventions for every message below:
  - rover_id / *_id fields are MAVLink system ids (1-250); 0 means "none".
  - Bearings are relative to the reporting rover's own forward axis, clockwise positive,
    in (-18000, 18000] cdeg, the sense of MAVLink's body frame (x forward, y right).
  - time_boot_ms is the sender's monotonic clock in ms (wraps after 2^32 ms); it tells the
    receiver when the measurement was taken, in the sender's time base.
  - Paged messages carry page (0-based), page_count (>= 1) and count (valid entries on this
    page); array slots past count are zero and must be ignored. A receiver delivers a list
    only when all page_count pages of one sequence number have arrived.
-->
<mavlink>
  <include>ardupilotmega.xml</include>
  <version>1</version>
  <dialect>0</dialect>
  <enums>
    <enum name="GCSRV_RENDEZVOUS_STATE">
      <description>Role and progress of one rover in the hierarchical rendezvous (Algorithm 1).</description>
      <entry value="0" name="GCSRV_RENDEZVOUS_STATE_IDLE">
        <description>Not taking part: no rendezvous running, or the rover is not in the tree.</description>
      </entry>
      <entry value="1" name="GCSRV_RENDEZVOUS_STATE_LEADER">
        <description>The leader (root of the tree): holds still, or drives to the operator's goal after gathering.</description>
      </entry>
      <entry value="2" name="GCSRV_RENDEZVOUS_STATE_TRACKING">
        <description>Driving toward its target along the bearing it senses.</description>
      </entry>
      <entry value="3" name="GCSRV_RENDEZVOUS_STATE_WAITING">
        <description>Holding still (zero velocity in GUIDED) until its children have met it.</description>
      </entry>
      <entry value="4" name="GCSRV_RENDEZVOUS_STATE_MET">
        <description>Has met its target (encounter) and now keeps tracking it.</description>
      </entry>
      <entry value="5" name="GCSRV_RENDEZVOUS_STATE_FAULTY">
        <description>Marked faulty (moves while it should wait, or makes no progress) and excluded from the tree.</description>
      </entry>
      <entry value="6" name="GCSRV_RENDEZVOUS_STATE_LOST">
        <description>No heartbeat or neighbour list for the loss timeout: left the graph.</description>
      </entry>
      <entry value="7" name="GCSRV_RENDEZVOUS_STATE_ARRIVED">
        <description>Has met the leader: holds still beside it.</description>
      </entry>
      <entry value="8" name="GCSRV_RENDEZVOUS_STATE_FOLLOWING">
        <description>Tracks a rover that drives on without waiting for it (the leader on its way to a goal, or the rover it met while it cannot sense that one's target yet).</description>
      </entry>
      <entry value="9" name="GCSRV_RENDEZVOUS_STATE_UNREACHABLE">
        <description>Not connected to the leader in the graph: held, never driven.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="45000" name="GCSRV_NEIGHBOUR_LIST">
      <description>One page of a rover's neighbour list: every neighbour it currently senses, with the bearing (direction of arrival), signal strength, range where known and a quality. A list of any length is split into pages of at most 30 neighbours; all pages of one list share list_seq and time_boot_ms. An empty list is one page with count 0.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Sender's monotonic time when the scan that produced this list finished.</field>
      <field type="uint16_t" name="list_seq">Sequence number of this list, incremented by 1 for every new list of this rover (wraps at 65536).</field>
      <field type="uint8_t" name="rover_id">System id of the rover whose neighbours these are (1-250).</field>
      <field type="uint8_t" name="page">Index of this page, 0 to page_count - 1.</field>
      <field type="uint8_t" name="page_count">Number of pages of this list (at least 1).</field>
      <field type="uint8_t" name="count">Number of valid neighbour entries on this page (0-30).</field>
      <field type="uint8_t[30]" name="neighbour_id">System id of each neighbour (1-250).</field>
      <field type="int16_t[30]" name="bearing" units="cdeg">Bearing of each neighbour relative to this rover's forward axis, clockwise positive, in (-18000, 18000].</field>
      <field type="int16_t[30]" name="rssi" units="dBm" multiplier="1E-2">Received signal strength of each neighbour, in 0.01 dBm (-8000 is -80 dBm).</field>
      <field type="uint16_t[30]" name="distance" units="cm" invalid="UINT16_MAX">Range to each neighbour in cm (0-65534); UINT16_MAX when the range is unknown (bearing and RSSI only).</field>
      <field type="uint8_t[30]" name="quality" units="%">Confidence in each entry, 0 (none) to 100 (certain): sharpness of the direction-of-arrival peak and how stable the neighbour is.</field>
      <extensions/>
      <field type="int16_t" name="yaw" units="cdeg" invalid="INT16_MAX">The reporting rover's own heading (ATTITUDE yaw, clockwise from north) when the scan was taken, in (-18000, 18000], so that a receiver can correct the bearings for the turn the rover made since (the paper's R(theta_i) in eq. 1); INT16_MAX when unknown. Orientation, not position.</field>
    </message>
    <message id="45001" name="GCSRV_OBSTACLE_STATE">
      <description>The rover's obstacle sensing (eqs. 8-9): whether the way ahead is free and, if not, the nearest safe direction to drive.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Sender's monotonic time of the obstacle reading.</field>
      <field type="uint8_t" name="rover_id">System id of the reporting rover (1-250).</field>
      <field type="uint8_t" name="safe">1 if the direction toward the rover's target is free of obstacles, 0 if it is blocked and safe_bearing must be used instead.</field>
      <field type="int16_t" name="safe_bearing" units="cdeg">Safe direction to drive, relative to the rover's forward axis, clockwise positive, in (-18000, 18000].</field>
      <field type="uint16_t" name="nearest_distance" units="cm" invalid="UINT16_MAX">Distance to the nearest sensed obstacle in cm (0-65534); UINT16_MAX when nothing is sensed.</field>
      <field type="int16_t" name="nearest_bearing" units="cdeg">Bearing of the nearest sensed obstacle relative to the rover's forward axis, clockwise positive, in (-18000, 18000]; 0 when nothing is sensed.</field>
    </message>
    <message id="45002" name="GCSRV_LINK_STATE">
      <description>One page of a link-state advertisement (Algorithm 2 as link-state flooding): the edges of one origin rover, flooded rover to rover. A newer seq from the same origin replaces the older list; an advertisement whose age reaches the expiry is removed. At most 49 edges per page; all pages of one advertisement share origin and seq.</description>
      <field type="uint32_t" name="seq">Sequence number of the origin's advertisement, incremented for every change (serial-number arithmetic, wraps at 2^32).</field>
      <field type="uint16_t" name="age" units="ds">Age of the advertisement in 0.1 s: time since the origin issued it, increased by each forwarder; saturates at 65535.</field>
      <field type="uint8_t" name="origin">System id of the rover whose edges these are (1-250).</field>
      <field type="uint8_t" name="page">Index of this page, 0 to page_count - 1.</field>
      <field type="uint8_t" name="page_count">Number of pages of this advertisement (at least 1).</field>
      <field type="uint8_t" name="count">Number of valid edges on this page (0-49).</field>
      <field type="uint8_t[49]" name="neighbour_id">System id at the far end of each edge (1-250).</field>
      <field type="float[49]" name="weight">Weight (cost) of each edge, finite and non-negative: the estimated range in m for range-weighted (Dijkstra) trees, 1.0 for hop-count (BFS) trees.</field>
    </message>
    <message id="45003" name="GCSRV_RENDEZVOUS_STATUS">
      <description>A rover's role in the rendezvous: its state, the rover it tracks (target), its parent in the shortest-path tree and the leader.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Sender's monotonic time when this status was decided.</field>
      <field type="uint8_t" name="rover_id">System id of the rover this status is about (1-250).</field>
      <field type="uint8_t" name="state" enum="GCSRV_RENDEZVOUS_STATE">Rendezvous state of the rover.</field>
      <field type="uint8_t" name="target_id">System id of the rover it drives toward; 0 when it has none.</field>
      <field type="uint8_t" name="parent_id">System id of its parent in the tree; 0 for the leader or when not in the tree.</field>
      <field type="uint8_t" name="leader_id">System id of the leader (root of the tree); 0 when none is chosen.</field>
      <field type="uint8_t" name="depth" invalid="UINT8_MAX">Hops from this rover to the leader in the tree (0 for the leader); UINT8_MAX when unknown.</field>
    </message>
  </messages>
</mavlink>
