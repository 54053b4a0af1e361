"""icecore: ice-shedding trajectories and footprint maps."""
