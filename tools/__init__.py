"""Developer tools for a source checkout (not shipped in the extension)."""
