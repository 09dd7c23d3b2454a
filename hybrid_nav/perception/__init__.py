"""Colour-landmark perception (pure numpy + OpenCV): HSV threshold, morphology, Canny outline."""

from hybrid_nav.perception.colours import NAMED_COLOURS, resolve_colour, rgb_to_hsv_target
from hybrid_nav.perception.landmark import (
    DetectionStages,
    DetectorConfig,
    LandmarkDetector,
    LandmarkObservation,
)
from hybrid_nav.perception.panorama import PanoramaModel, PinholeModel, wrap_deg

__all__ = [
    "NAMED_COLOURS",
    "DetectionStages",
    "DetectorConfig",
    "LandmarkDetector",
    "LandmarkObservation",
    "PanoramaModel",
    "PinholeModel",
    "resolve_colour",
    "rgb_to_hsv_target",
    "wrap_deg",
]
