"""Closed-loop simulation of a co-designed robot in an independent simulator (MuJoCo), to check the design's
predicted torques (Schmit & Okada 2012, (1), (11)-(13)) against a rigid-body engine that compiles the URDF itself."""
