"""Generator-torque and blade-pitch controllers shared by every structural backend."""
