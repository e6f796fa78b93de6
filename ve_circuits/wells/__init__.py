"""Dynamometer cards and wells: card files, fits to cards and their plots."""
