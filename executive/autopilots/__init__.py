"""What each autopilot does differently: its modes, and what it keeps of each mission item."""
