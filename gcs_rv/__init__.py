"""gcs-rv: coordinate-free rendezvous of ArduPilot rovers by hierarchical tracking of the
wireless network topology (ground station side)."""

__version__ = "0.1.0"
