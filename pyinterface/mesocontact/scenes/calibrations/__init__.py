"""Parameters from a measured restitution curve: the fit, its data rules and CSV file."""
