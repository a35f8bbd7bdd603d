"""Planners: the shared interface, references, the OBCA MPC, safety layer and RC-MPC."""
