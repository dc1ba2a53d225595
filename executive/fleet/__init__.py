"""A fleet: several aircraft, one mission, the work split over them (issue 33)."""
