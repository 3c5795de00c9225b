"""Bundled example files (JSON) and the script that generates them, :mod:`.make_examples`."""
