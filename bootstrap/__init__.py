"""wipe-bootstrap: structural bootstrapping of robotic wiping in PyBullet simulation."""

__version__ = "0.3.0"
