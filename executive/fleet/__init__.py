"""Several aircraft, one mission: the fleet file, its allocation, and the coordinator that flies it."""
