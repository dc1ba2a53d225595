"""A survey: a polygon flown as a lawn-mower grid, photographed by distance or at each point.

The mission says it under ``pois: {survey: {...}}`` (:data:`SURVEY_PORTS`,
:data:`CAMERA_PORTS`); the grid's points become the mission's PoIs, in the
grid's order (the route is not re-planned): a turnaround, the transect's
entry, its exit and a turnaround again, transect after transect. Photos by
distance start the camera (MAV_CMD_DO_SET_CAM_TRIGG_DIST) at the first
point and stop it after the last, or, without ``trigger_in_turnaround``, at
each entry and exit; ``each_point`` stops at every trigger distance along each
transect and takes one photo there (QGC's hover and capture).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from executive.mission.survey.area import Area
from executive.mission.survey.camera import Camera, Footprint, footprint
from executive.mission.survey.grid import Entry, Kind, lay
from executive.mission.types import Poi
from executive.schema.ports import Port

PHOTOS = ("distance", "each_point", "none")
HOVER_HOLD_S = 2.0  # each_point: how long the vehicle stops to photograph
NOTCH_MIN_M = 1.0  # a transect outside the area for less than this only grazes a vertex
MAX_TRANSECTS = 2500  # laid out across the area before any is cut: more is no survey a multicopter flies

SURVEY_PORTS = (
    Port("altitude_m", float, None, "above home; the camera's footprint is taken from it "
         "(default: a .plan's DistanceToSurface)", minimum=1.0, maximum=10000.0),
    Port("spacing_m", float, None, "between transects, without a camera (QGC's AdjustedFootprintSide)",
         minimum=1.0, maximum=10000.0),
    Port("trigger_distance_m", float, None, "between photos, without a camera (QGC's AdjustedFootprintFrontal)",
         minimum=0.5, maximum=10000.0),
    Port("front_overlap_pct", float, 70.0, "with a camera: overlap of consecutive photos", minimum=0.0,
         maximum=95.0),
    Port("side_overlap_pct", float, 70.0, "with a camera: overlap of neighbouring transects", minimum=0.0,
         maximum=95.0),
    Port("angle_deg", float, 0.0, "the transects' bearing from north", minimum=-360.0, maximum=360.0),
    Port("turnaround_m", float, 10.0, "flown beyond each end of a transect, to turn", minimum=0.0, maximum=1000.0),
    Port("entry", str, str(Entry.TOP_LEFT), "the corner the grid starts from", choices=tuple(str(e) for e in Entry)),
    Port("photos", str, "distance", "distance: DO_SET_CAM_TRIGG_DIST; each_point: stop and photograph; none",
         choices=PHOTOS),
    Port("trigger_in_turnaround", bool, True, "photos by distance: on from the first point to the last "
         "(false: on each transect only)"),
    Port("offset_m", float, None, "a transect this far across from the area's first vertex, the others every "
         "spacing_m from it (a fleet's band, on the whole area's transects); default: QGC's, from the area's "
         "bounding box", minimum=-100000.0, maximum=100000.0),
)
CAMERA_PORTS = (
    Port("sensor_width_mm", float, doc="sensor width", minimum=0.1, maximum=100.0),
    Port("sensor_height_mm", float, doc="sensor height", minimum=0.1, maximum=100.0),
    Port("image_width_px", int, doc="image width", minimum=1, maximum=100000),
    Port("image_height_px", int, doc="image height", minimum=1, maximum=100000),
    Port("focal_length_mm", float, doc="focal length", minimum=0.1, maximum=2000.0),
    Port("landscape", bool, True, "the image's long side across the track"),
)


@dataclass(frozen=True)
class Survey:
    area: Area
    altitude_m: float
    spacing_m: float
    trigger_m: float | None  # None: no photos
    angle_deg: float = 0.0
    turnaround_m: float = 10.0
    entry: Entry = Entry.TOP_LEFT
    photos: str = "distance"
    trigger_in_turnaround: bool = True
    footprint: Footprint | None = None  # with a camera
    offset_m: float | None = None  # the transects laid through this offset (grid.lay), not QGC's
    altitude_where: str = field(default="", compare=False)  # file:line of altitude_m (the mission's, or a .plan's)

    @classmethod
    def from_settings(cls, area: Area, values: dict[str, Any], camera: dict[str, Any] | None) -> Survey:
        """From checked survey keys (raises ValueError for a survey that cannot be laid out)."""
        altitude = values.get("altitude_m")
        if altitude is None:
            raise ValueError("survey needs altitude_m (metres above home)")
        calc = None
        if camera is not None:
            calc = footprint(Camera(**camera), altitude, values["front_overlap_pct"], values["side_overlap_pct"])
        spacing = values.get("spacing_m") or (calc.spacing_m if calc else None)
        trigger = values.get("trigger_distance_m") or (calc.trigger_m if calc else None)
        if spacing is None:
            raise ValueError("survey needs a camera (its footprint gives the spacing) or spacing_m")
        if values["photos"] != "none" and trigger is None:
            raise ValueError(f"photos {values['photos']} needs a camera or trigger_distance_m")
        return cls(area, altitude, spacing, None if values["photos"] == "none" else trigger, values["angle_deg"],
                   values["turnaround_m"], Entry(values["entry"]), values["photos"],
                   values["trigger_in_turnaround"], calc, values.get("offset_m"))

    def pois(self) -> list[Poi]:
        """The grid's points as PoIs, in flight order (raises ValueError for a grid too fine to fly)."""
        return self.grid()[0]

    def grid(self) -> tuple[list[Poi], list[str]]:
        """:meth:`pois`, and a warning for each transect that spans a concave notch of the area (it flies, and
        photographs, the ground outside the area between its two farthest crossings)."""
        from executive.mission.survey.grid import sphere_distance_m
        lats, lons = [p[0] for p in self.area.polygon], [p[1] for p in self.area.polygon]
        width = max(sphere_distance_m((min(lats), min(lons)), (min(lats), max(lons))),
                    sphere_distance_m((min(lats), min(lons)), (max(lats), min(lons))))
        if (width + 2000.0) / self.spacing_m > MAX_TRANSECTS:
            raise ValueError(f"a spacing of {self.spacing_m:g} m over an area {width:.0f} m wide is more than "
                             f"{MAX_TRANSECTS} transects: make the spacing wider")
        hover = self.trigger_m if self.photos == "each_point" else None
        grid, outside = lay(list(self.area.polygon), self.spacing_m, self.angle_deg, self.entry, self.turnaround_m,
                            hover, self.offset_m)
        flat = [p for t in grid for p in t]
        out = []
        for n, p in enumerate(flat):
            trigger = None
            if self.photos == "distance" and self.trigger_m:
                if self.trigger_in_turnaround:
                    trigger = self.trigger_m if n == 0 else 0.0 if n == len(flat) - 1 else None
                else:
                    trigger = self.trigger_m if p.kind is Kind.ENTRY else 0.0 if p.kind is Kind.EXIT else None
            stop = self.photos == "each_point" and p.kind is not Kind.TURNAROUND
            name = f"transect {p.transect} {p.kind}"
            out.append(Poi(p.lat, p.lon, stop or None, self.altitude_m, HOVER_HOLD_S if stop else 0.0, name,
                           where=f"{self.area.where}: {name}", trigger_m=trigger, in_run=n > 0))
        notched = [(n, m) for n, m in enumerate(outside, start=1) if m >= NOTCH_MIN_M]
        warnings = [f"survey of {self.area.where}: {len(notched)} of {len(grid)} transects cross a concave notch "
                    f"of the area and fly over ground outside it (" + ", ".join(
                        f"transect {n}: {m:.0f} m" for n, m in notched[:5]) + (", ..." if len(notched) > 5 else "")
                    + "); split the area into convex parts, or turn the transects (angle_deg) along the notch"
                    ] if notched else []
        return out, warnings

    def describe(self, pois: list[Poi]) -> str:
        transects_n = len({p.name.split()[1] for p in pois if p.name})
        camera = (f"GSD {self.footprint.gsd_cm:.2f} cm/px, footprint {self.footprint.side_m:.1f} x "
                  f"{self.footprint.frontal_m:.1f} m; " if self.footprint else "")
        shots = f"a photo every {self.trigger_m:.1f} m ({self.photos})" if self.trigger_m else "no photos"
        return (f"survey of {self.area.where}: {transects_n} transects at {self.angle_deg:g} deg, "
                f"{self.spacing_m:.1f} m apart at {self.altitude_m:g} m; {camera}{shots}; {len(pois)} points")

