"""What a camera sees from an altitude, and so how far apart the transects and the photos go (QGC's CameraCalc).

The ground sample distance is the sensor's size over its pixels, scaled by
altitude over focal length; the footprint is that times the image's pixels
across (side) and along (frontal) the track, landscape or portrait; the
transect spacing and the trigger distance are the footprint less the side and
front overlaps. Held to a QGroundControl CameraCalc (tests/executive/mission/test_survey.py).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Camera:
    sensor_width_mm: float
    sensor_height_mm: float
    image_width_px: int
    image_height_px: int
    focal_length_mm: float
    landscape: bool = True  # the image's long side across the track


@dataclass(frozen=True)
class Footprint:
    gsd_cm: float  # centimetres of ground per pixel (QGC's ImageDensity)
    side_m: float  # one image across the track
    frontal_m: float  # and along it
    spacing_m: float  # between transects (QGC's AdjustedFootprintSide)
    trigger_m: float  # between photos (QGC's AdjustedFootprintFrontal)


def footprint(camera: Camera, altitude_m: float, front_overlap_pct: float, side_overlap_pct: float) -> Footprint:
    if camera.landscape:
        gsd = camera.sensor_width_mm * altitude_m * 100.0 / (camera.image_width_px * camera.focal_length_mm)
        side, frontal = gsd * camera.image_width_px / 100.0, gsd * camera.image_height_px / 100.0
    else:
        gsd = camera.sensor_height_mm * altitude_m * 100.0 / (camera.image_height_px * camera.focal_length_mm)
        side, frontal = gsd * camera.image_height_px / 100.0, gsd * camera.image_width_px / 100.0
    return Footprint(gsd, side, frontal, side * (100.0 - side_overlap_pct) / 100.0,
                     frontal * (100.0 - front_overlap_pct) / 100.0)
