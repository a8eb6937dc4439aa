"""rv-sitl: simulated ArduPilot rover peers in a radio and obstacle world."""
