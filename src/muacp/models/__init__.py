"""Vehicle, footprint and road models shared by the MPC (CasADi) and the simulator (NumPy)."""
