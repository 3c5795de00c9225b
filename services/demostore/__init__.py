"""The demostore: versioned demonstrations in SQLite, served over Zenoh queryables."""
