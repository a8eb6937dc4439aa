"""The ground-station loop that joins the link layer and the core (used by TUI and headless)."""
