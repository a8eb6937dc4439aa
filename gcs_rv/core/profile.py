"""The paper's numbers, in one place for the station and the companions (DESIGN sec. 5).

A profile is a handful of physical numbers -- the sensing range R_m and its RSSI, the
encounter distance epsilon and its RSSI, the top speed S_m, whether ranges are measured, the
topology update rate -- from which both ends derive their thresholds, so that they agree;
`core_config` is the station's core configuration for it.
The paper's neighbours sense each other within R_m - epsilon (Sec. 3.2): a neighbour comes up
at the RSSI of that distance on the log-distance line through the two calibration points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs_rv.core.control import ControlConfig
from gcs_rv.core.controller import EarlyDeparture, RendezvousConfig
from gcs_rv.core.encounter import EncounterConfig
from gcs_rv.core.faults import FaultConfig
from gcs_rv.core.topology import TopologyConfig


@dataclass(frozen=True, slots=True)
class Profile:
    name: str
    sensing_range_m: float  # R_m
    sensing_dbm: float  # RSSI at R_m
    encounter_m: float  # epsilon
    encounter_dbm: float  # RSSI at epsilon
    max_speed_m_s: float  # S_m
    with_range: bool
    topology_rate_hz: float

    def rssi_at(self, d_m: float) -> float:
        """Mean RSSI at d_m on the line through (epsilon, its RSSI) and (R_m, its RSSI)."""
        slope = (self.encounter_dbm - self.sensing_dbm) / math.log10(
            self.sensing_range_m / self.encounter_m
        )
        return self.encounter_dbm - slope * math.log10(max(d_m, 1e-3) / self.encounter_m)

    @property
    def neighbour_up_dbm(self) -> float:
        """A neighbour comes up here: the RSSI at R_m - epsilon."""
        return self.rssi_at(self.sensing_range_m - self.encounter_m)

    def early_departure(
        self, near_fraction: float = 0.8, speed_fraction: float = 0.5, hold_fraction: float = 0.25
    ) -> EarlyDeparture:
        """The variant of Algorithm 1 that lets a parent set off once its children are all
        within `near_fraction` of R_m (by range, else by the RSSI there), and stop again while
        one is within `hold_fraction` of R_m (0: never); see controller.py. The defaults are
        what bench/bench_efficiency.py measures."""
        near_m = near_fraction * self.sensing_range_m
        hold_m = hold_fraction * self.sensing_range_m
        hold_dbm = self.rssi_at(hold_m) if hold_m > 0 else math.inf
        return EarlyDeparture(
            True,
            near_m,
            self.rssi_at(near_m),
            speed_fraction,
            hold_range_m=hold_m,
            hold_rssi_dbm=hold_dbm,
        )

    def core_config(self, detect_faults: bool = True) -> RendezvousConfig:
        """The core's configuration for a station running with this profile."""
        period = 1.0 / self.topology_rate_hz
        # The companions list every rover they sense (within R_m); an edge of G, a pair of
        # neighbours, is one both ends sense within R_m - epsilon (Sec. 3.2), held a couple
        # of updates, and down again 4 dB below that.
        return RendezvousConfig(
            topology=TopologyConfig(
                sense_up_dbm=self.neighbour_up_dbm,
                sense_down_dbm=self.neighbour_up_dbm - 4.0,
                debounce_s=2.0 * period,
                # A neighbour left out of a list goes at once; these are for silence: lists
                # that stop coming (a lagging or dead companion).
                stale_s=max(5.0 * period, 1.0),
                lost_s=max(10.0 * period, 3.0),
            ),
            control=ControlConfig(
                max_speed_m_s=self.max_speed_m_s,
                min_speed_m_s=0.25 * self.max_speed_m_s,
                k_range_per_s=self.max_speed_m_s / (0.25 * self.sensing_range_m),
                rssi_far_dbm=self.sensing_dbm,
                rssi_near_dbm=self.encounter_dbm,
                safe_distance_m=1.0,
            ),
            encounter=EncounterConfig(
                encounter_range_m=self.encounter_m,
                release_range_m=1.5 * self.encounter_m,
                encounter_rssi_dbm=self.encounter_dbm,
                release_db=4.0,
            ),
            faults=FaultConfig(
                progress_window_s=30.0,
                min_rssi_gain_db=1.5,
                min_range_gain_m=max(0.3 * self.encounter_m, 0.05),
            ),
            detect_faults=detect_faults,
        )


FIELD = Profile("field", 40.0, -80.0, 2.0, -22.0, 0.2, with_range=False, topology_rate_hz=1.0)
SIM = Profile("sim", 5.0, -80.0, 0.1, -22.0, 0.5, with_range=True, topology_rate_hz=10.0)
PROFILES = {"field": FIELD, "sim": SIM}
