"""Model identification from landing bags: which parameters the robot's own landings say are wrong, and how sure."""
