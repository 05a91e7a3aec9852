"""Two grains (and a grain on a wall or a substrate): impacts, restitution sweeps, the paper's figures, cold spray."""
