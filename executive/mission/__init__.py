"""The mission's data: PoIs, PoI and mission files, route planning, the items built to upload."""
