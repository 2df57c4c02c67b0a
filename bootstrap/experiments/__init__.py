"""Applications over the skills and sensors: one wiping experiment, the haptic scenarios, the shared trial runner."""
