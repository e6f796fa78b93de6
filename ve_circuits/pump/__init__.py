"""The pump: annular-gap (plunger leakage) physics, field leakage, valves and predicted cards."""
