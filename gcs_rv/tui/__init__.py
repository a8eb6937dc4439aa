"""The Textual ground station."""
