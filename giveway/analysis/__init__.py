"""Post-hoc analysis of recorded episodes: behaviour detectors and figures."""
