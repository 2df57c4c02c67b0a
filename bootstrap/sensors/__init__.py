"""Trial observers: the effect sensors (head camera, haptic estimator) and the frame and video recorder."""
