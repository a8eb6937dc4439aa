"""The paper's profiles as the station uses them (defined in gcs_rv.core.profile, shared with
the companions, so that both ends agree on thresholds: DESIGN sec. 5)."""

from __future__ import annotations

from gcs_rv.core.profile import FIELD, PROFILES, SIM, Profile

__all__ = ["FIELD", "PROFILES", "SIM", "Profile"]
