"""Controllers: the outer loop shared by all, the gain-scheduled RSLQR baseline and the adaptive MPC."""
