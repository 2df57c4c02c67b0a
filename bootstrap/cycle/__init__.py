"""The learning-cycle engine: stages explore -> experiment -> ground -> model on a run log."""
