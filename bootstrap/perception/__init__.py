"""Dirt-level perception from camera images (learn-to-wipe Sec. IV-C): pure image code, no simulator."""
