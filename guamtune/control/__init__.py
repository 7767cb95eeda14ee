"""Controllers: the outer loop shared by all, the gain-scheduled RSLQR baseline and the adaptive MPC; the registry
of controller kinds (``registry``) declares each one's parameters once."""
