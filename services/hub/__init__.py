"""The hub: a Zenoh router in Python that every service connects to (``python -m services.hub``)."""
