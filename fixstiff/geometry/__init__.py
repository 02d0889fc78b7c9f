"""Where the part is touched: surfaces, analytic shapes, meshes and the contact set."""
