"""The simulated world: the only room that imports PyBullet (arm, table, held object, head camera, soft-body probe, chippings)."""
