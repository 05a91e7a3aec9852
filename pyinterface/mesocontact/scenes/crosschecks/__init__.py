"""Checks of the engines: LAMMPS against the reference engine step by step (pairs, plane walls, mesh walls) and accuracy against the time step."""
