"""Many grains in LAMMPS under gravity or a piston: poured beds, compaction, the die, the rotating drum (what they share: many_grains)."""
