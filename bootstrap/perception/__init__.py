"""Dirt-level perception from camera images, learn-to-wipe Sec. IV-C: pure image code, no simulator.

The head camera hands over an RGB frame and the homography ``H_image_from_table``
(3, 3) from table-plane metres to pixels.  The pipeline, one module per step:

1. `segmentation`: HSV thresholding of the pink sand (`colours.DirtColour`, derived per
   table colour in `thresholds`) and the largest blob, its box B_i (`boxes.PixelBox`).
2. `homography`: the blob's outline through the table plane to the world box B_w
   (`boxes.WorldBox`), once; B_w back into every later frame as the quad B_i^t.
3. `counting`: eq. (20), dirt pixels inside B_i^t over its pixels.
4. `surface_memory` and `survival`: what the box pixels hidden by the robot count.
5. `monitor`: `DirtLevelMonitor`, d_i(t) per frame (skipping the `frames` it cannot
   read), d_max,i per period (eq. 21), and `convergence`: the stopping rule, eq. (1).
"""

from bootstrap.perception.arrays import FrameBuffers
from bootstrap.perception.boxes import PixelBox, WorldBox
from bootstrap.perception.colours import ALPHA_THRESHOLD, GLASS_TABLE_RGB, PINK_SAND_RGB, WOOD_TABLE_RGB, DirtColour
from bootstrap.perception.convergence import levels_converged
from bootstrap.perception.counting import dirt_level, dirt_pixels_in_quad
from bootstrap.perception.frames import FrameProblem, frame_problem
from bootstrap.perception.homography import outline_to_world, world_box_to_image
from bootstrap.perception.monitor import DirtLevelMonitor, FrameReading, NoDirtFound
from bootstrap.perception.segmentation import MIN_BLOB_AREA_PX, largest_blob_box, largest_blob_outline, segment_dirt
from bootstrap.perception.survival import SurvivalCurve
from bootstrap.perception.thresholds import AlphaTransition, alpha_transition, blend_path, derive_dirt_colour

__all__ = [
    "ALPHA_THRESHOLD",
    "GLASS_TABLE_RGB",
    "MIN_BLOB_AREA_PX",
    "PINK_SAND_RGB",
    "WOOD_TABLE_RGB",
    "AlphaTransition",
    "DirtColour",
    "DirtLevelMonitor",
    "FrameBuffers",
    "FrameProblem",
    "FrameReading",
    "NoDirtFound",
    "PixelBox",
    "SurvivalCurve",
    "WorldBox",
    "alpha_transition",
    "blend_path",
    "derive_dirt_colour",
    "dirt_level",
    "dirt_pixels_in_quad",
    "frame_problem",
    "largest_blob_box",
    "largest_blob_outline",
    "levels_converged",
    "outline_to_world",
    "segment_dirt",
    "world_box_to_image",
]
