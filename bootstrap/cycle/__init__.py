"""The learning-cycle engine: stages explore -> experiment -> ground -> model (-> execution, the learning curve) on a run log."""
