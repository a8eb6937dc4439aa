"""rv-companion: the rover-side service (antenna scans, DOA, neighbour lists, Algorithm 2)."""
