"""The private MAVLink 2 dialect of gcs-rv and its (en|de)coding helpers (sans-IO)."""
