"""Several aircraft, one mission: the fleet file, the work allocated over the vehicles, and their coordinator."""
