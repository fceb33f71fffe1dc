"""addon.ui."""
