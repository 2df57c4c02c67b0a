"""The learned policy for wiping 3D objects (paper 3): CAE + MTRNN in PyTorch, the only room that imports torch."""
