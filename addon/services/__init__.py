"""addon.services."""
