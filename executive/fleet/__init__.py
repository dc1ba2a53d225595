"""Several aircraft, one mission (issue 33): the fleet file, the allocation, the coordinator, the simulated fleet."""
