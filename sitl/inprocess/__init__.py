"""The simulator in one process: no sockets, no wall clock (`rv-sitl sweep`, bench/).

The engine's world (sitl.engine) is stepped by an explicit dt; each rover's companion is the
companion's own pure core (companion.core); the station side is the core's
`RendezvousController`, built from the station's profile, whose velocity commands go to each
simulated autopilot as SET_POSITION_TARGET_LOCAL_NED through `Simulation.deliver`. Ground
truth is read for the metrics only (metrics.py). `run.run_scenario` is the entry point.
"""
