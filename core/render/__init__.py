"""Cameras and the silhouette rasteriser (what the virtual ring sees)."""
