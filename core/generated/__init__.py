"""Generated data: procedural stick-figure footage with known ground truth."""
