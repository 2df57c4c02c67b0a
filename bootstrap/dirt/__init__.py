"""The ground-truth dirt on the table (pure numpy): never shown to the robot, only judges."""
