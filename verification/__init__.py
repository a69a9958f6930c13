"""Side-by-side verification of the modal and finite-element models."""
