"""The embedded 2D closed-loop simulator: ground truth, sensing, V2V and records."""
