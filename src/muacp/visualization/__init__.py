"""Figures of episodes: trajectories on the road (paper Fig. 3) and profiles (Fig. 4)."""
