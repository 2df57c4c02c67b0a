"""Trial observers: the effect sensors (head camera, haptic estimator) and the frame and video recorder."""

SENSORS: tuple[str, ...] = ("camera", "haptic")
"""The effect sensors a cycle can learn from (`ExperimentConfig.sensor`)."""
