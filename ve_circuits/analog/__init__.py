"""Electrical analogues and SPICE decks."""
