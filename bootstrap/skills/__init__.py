"""Robot skills over the simulated world: wiping with force adaptation, the softness probe, the stroke controller."""
