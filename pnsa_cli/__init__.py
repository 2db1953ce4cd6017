"""pnsa: a design pipeline for positive-negative stiffness actuators and nonlinear robot springs."""

__version__ = "0.1.0"
